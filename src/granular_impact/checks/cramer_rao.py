"""Cramer-Rao bounds for the band position in a virtual-experiment video (validation only).

No unbiased estimator of the band's row from a frame can beat sqrt(1 / F), F the Fisher
information of the pixels it reads: F = sum over pixels of (d mu / d y)^2 / var, with mu the
noise-free image and var its shot-plus-read noise variance. Both are known exactly for the
synthetic camera, so the tracker's error can be set against the best possible. The pixels'
unequal gains (fixed-pattern noise) are counted as noise too: the band moves over them, and no
tracker without a flat field of the sensor can tell them from the band's own shading.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from granular_impact.experiment.camera import Scene, expected_signal, noise_variance
from granular_impact.experiment.config import CameraConfig

#: Band displacement (px) for the numerical derivative of the image; the image is smooth on
#: this scale (blur >= 0.5 px), so the central difference is exact to ~1e-8.
_STEP_PX = 1e-3


def band_bound_px(
    scene: Scene, cam: CameraConfig, start: np.ndarray, stop: np.ndarray, cols: slice = slice(None)
) -> np.ndarray:
    """Per-frame bound (px) on the band-centre row from the pixels of columns ``cols``.

    The rod is drawn upright: the rendering tabulates a leaning rod's horizontal position on a
    1/32-px grid, which would turn the tiny displacement of the derivative into a false jump of
    the rod's edges. The rod's lean itself carries ~1 % of the information (its edges move by
    dy tan(tilt)), which the bound thereby leaves out.
    """
    full = float(2**cam.bit_depth - 1)
    scene = dataclasses.replace(scene, tilt_rad=0.0)
    low = expected_signal(scene, cam, start - _STEP_PX, stop - _STEP_PX).astype(float)
    high = expected_signal(scene, cam, start + _STEP_PX, stop + _STEP_PX).astype(float)
    mid = 0.5 * (low + high)
    slope = (high - low) * (full / (2.0 * _STEP_PX))
    signal = mid[:, :, cols]
    variance = noise_variance(signal, cam) + (cam.prnu_rel * full * signal) ** 2
    fisher = (slope[:, :, cols] ** 2 / variance).sum(axis=(1, 2))
    return 1.0 / np.sqrt(fisher)
