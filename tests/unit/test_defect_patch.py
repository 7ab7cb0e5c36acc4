"""Defective pixels patched from their neighbours, against images whose value is known there."""

from __future__ import annotations

import numpy as np
from scipy.special import ndtr

from granular_impact.analysis.tracking import patch_defects

#: The rod's and band's levels over a bright backlight (full scale), the optics' blur (px).
BACKLIGHT, ROD, BAND, PSF_PX = 0.8, 0.1, 0.6, 1.0


def _band_on_rod(band_top: float) -> np.ndarray:
    """A 40 x 16 image of a 5 px rod (columns) carrying a 6 px bright band from ``band_top``:
    the backlight less the rod's occupancy of each column times its contrast in each row."""
    rows, cols = np.arange(40.0), np.arange(16.0)
    occupancy = ndtr((cols - 5.5) / PSF_PX) - ndtr((cols - 10.5) / PSF_PX)
    level = ROD + (BAND - ROD) * (
        ndtr((rows - band_top) / PSF_PX) - ndtr((rows - band_top - 6) / PSF_PX)
    )
    return BACKLIGHT - (BACKLIGHT - level)[:, None] * occupancy[None, :]


def test_patch_is_exact_for_a_row_profile_times_a_column_profile() -> None:
    """Where the row profile is straight over the three rows, any column profile is restored
    (the row neighbours' mean alone misses by the column profile's curvature)."""
    rng = np.random.default_rng(3)
    image = np.outer(2.0 + 0.3 * np.arange(9.0), rng.uniform(0.0, 1.0, 7)) + 0.25
    rows, cols = np.array([4, 1, 7]), np.array([3, 5, 1])
    truth = image[rows, cols].copy()
    image[rows, cols] = 4095.0  # hot
    patch_defects(image, rows, cols)
    np.testing.assert_allclose(image[rows, cols], truth, rtol=1e-12)


def test_hot_pixel_on_the_rods_flank_takes_the_flank_value() -> None:
    """The band's edges sweeping over a pixel on the rod's blurred side, in steps of 1/4 px.

    Measured: within 0.66 % of the rod's contrast (the row neighbours' mean: 9.1 %, which put
    a tracked band 0.02 px off as its edges crossed such a pixel).
    """
    worst = 0.0
    for band_top in np.arange(15.0, 25.0, 0.25):
        image = _band_on_rod(band_top)
        for col in (4, 5, 10, 11):  # both flanks, on the slope and at its foot
            patched = image.copy()
            patched[20, col] = 1.0
            patch_defects(patched, np.array([20]), np.array([col]))
            worst = max(worst, abs(patched[20, col] - image[20, col]) / (BACKLIGHT - ROD))
    assert worst < 0.01
