"""What the high-speed camera records of one run: the rod and its marker band, seen from the side.

The scene is backlit: a bright background, the dark rod, a bright band painted on the rod.
Rows grow downward like z; pixel (row r, column c) has its centre at coordinates (r, c).
Each frame integrates the moving band over the exposure (motion blur), is blurred by the optics
(Gaussian PSF), and carries shot noise and read noise before quantisation.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from granular_impact.experiment.config import CameraConfig, IntruderConfig
from granular_impact.schema import MAX_FRAME_PIXELS

#: Frames rendered per block, and an upper estimate of the bytes each pixel of a block needs
#: (the float64 band and rod tables, the float32 signal and noise).
RENDER_CHUNK = 256
RENDER_BYTES_PER_PIXEL = 32
#: Horizontal positions of the tilted rod are drawn from a table at this spacing (px); only the
#: vertical position is measured, so this quantisation does not touch the tracked coordinate.
_SHIFT_STEP_PX = 1.0 / 32.0


@dataclass(frozen=True)
class Scene:
    """Where things are in one run's region of interest."""

    height_px: int
    width_px: int
    marker_row_at_impact: float  # row of the band centre when the tip touches the bed
    rod_col: float  # column of the rod axis at the band centre
    tilt_rad: float
    marker_height_px: float
    rod_width_px: float

    def marker_row(self, z_m: np.ndarray, cm_per_px: float) -> np.ndarray:
        """Row of the band centre for tip depths ``z_m``."""
        return self.marker_row_at_impact + np.asarray(z_m) * 100.0 / cm_per_px


def frame_count(cam: CameraConfig, t_stop: float) -> tuple[int, int]:
    """(frames before impact, total frames) of a record that also holds the stop.

    The operator records ``record_after_impact_s``, longer when the intruder is still moving
    then (a slow, narrow cone), so that ``rest_after_stop_s`` of rest follows the stop; never
    more than ``max_record_after_impact_s``.
    """
    before = int(round(cam.pretrigger_s * cam.frame_rate_hz))
    after_s = max(cam.record_after_impact_s, t_stop + cam.rest_after_stop_s)
    after_s = min(after_s, cam.max_record_after_impact_s)
    return before, before + int(round(after_s * cam.frame_rate_hz))


def plan_scene(
    cam: CameraConfig,
    rod: IntruderConfig,
    z_first_m: float,
    z_deepest_m: float,
    tilt_rad: float,
    col_offset_px: float,
) -> Scene:
    """A region of interest that just holds the band's travel and the leaning rod; refused if
    larger than any sensor (``schema.MAX_FRAME_PIXELS``)."""
    band = rod.marker_height_cm / cam.cm_per_px
    rod_w = rod.rod_width_cm / cam.cm_per_px
    travel = (z_deepest_m - z_first_m) * 100.0 / cam.cm_per_px
    height = int(np.ceil(travel + band + 2 * cam.roi_margin_px)) + 1
    lean = abs(np.tan(tilt_rad)) * height
    width = int(np.ceil(rod_w + lean + 2 * cam.roi_side_px))
    width += width % 2  # 12-bit packing stores pixel pairs
    if height * width > MAX_FRAME_PIXELS:
        raise ValueError(
            f"camera.cm_per_px = {cam.cm_per_px:g}: the region of interest would be {height} x "
            f"{width} px, more than the {MAX_FRAME_PIXELS} px of any high-speed sensor"
        )
    row0 = cam.roi_margin_px + band / 2.0 - z_first_m * 100.0 / cam.cm_per_px
    return Scene(height, width, row0, (width - 1) / 2.0 + col_offset_px, tilt_rad, band, rod_w)


def _edge_mean(rows: np.ndarray, start: np.ndarray, stop: np.ndarray, sigma: float) -> np.ndarray:
    """Fraction of the exposure a pixel row spends below an edge moving from start to stop.

    The blurred edge is Phi((r - e) / sigma); its mean over a uniform sweep of e uses the
    antiderivative G(u) = u Phi(u) + phi(u), exact for constant velocity within the exposure.
    """
    lo = (rows[None, :] - start[:, None]) / sigma
    hi = (rows[None, :] - stop[:, None]) / sigma
    sweep = (stop - start)[:, None] / sigma
    still = np.abs(sweep) < 1e-6
    safe = np.where(still, 1.0, sweep)

    def antiderivative(u: np.ndarray) -> np.ndarray:
        return u * ndtr(u) + np.exp(-0.5 * u * u) / np.sqrt(2.0 * np.pi)

    moving = (antiderivative(lo) - antiderivative(hi)) / safe
    return np.where(still, ndtr(0.5 * (lo + hi)), moving)


def _band_profile(
    height: int, start: np.ndarray, stop: np.ndarray, half_band: float, reach: float, sigma: float
) -> np.ndarray:
    """Exposure-averaged band occupancy (n, height), computed only in a window around the band.

    Beyond ``reach`` rows from the band edges the occupancy is 0 to double precision.
    """
    first = np.floor(np.minimum(start, stop) - reach).astype(np.intp)
    span = int(np.ceil(np.max(np.abs(stop - start)) + 2.0 * reach)) + 2
    window = first[:, None] + np.arange(span)[None, :]
    local = np.arange(span, dtype=float)
    offset = first.astype(float)
    occupancy = _edge_mean(
        local, start - half_band - offset, stop - half_band - offset, sigma
    ) - _edge_mean(local, start + half_band - offset, stop + half_band - offset, sigma)
    band = np.zeros((start.size, height))
    inside = (window >= 0) & (window < height)
    rows = np.broadcast_to(np.arange(start.size)[:, None], window.shape)
    band[rows[inside], window[inside]] = occupancy[inside]
    return band


def _rod_table(scene: Scene, sigma: float, max_shift: float) -> tuple[np.ndarray, float]:
    """Rod occupancy of every column for each tabulated horizontal shift, and the first shift."""
    shifts = np.arange(-max_shift - 1.0, max_shift + 1.0 + _SHIFT_STEP_PX, _SHIFT_STEP_PX)
    cols = np.arange(scene.width_px)
    d = cols[None, :] - (scene.rod_col + shifts[:, None])
    half = scene.rod_width_px / 2.0
    occupancy = ndtr((d + half) / sigma) - ndtr((d - half) / sigma)
    return occupancy.astype(np.float32), float(shifts[0])


def expected_signal(
    scene: Scene,
    cam: CameraConfig,
    start: np.ndarray,
    stop: np.ndarray,
    table: tuple[np.ndarray, float] | None = None,
) -> np.ndarray:
    """Noise-free image (n, height, width) in units of full scale, for band-centre rows moving
    from ``start`` to ``stop`` during each frame's exposure."""
    sigma = cam.psf_sigma_px
    rows = np.arange(scene.height_px, dtype=float)
    tan = np.tan(scene.tilt_rad)
    occupancy_table, first_shift = table or _rod_table(scene, sigma, abs(tan) * scene.height_px)
    half_band = scene.marker_height_px / 2.0
    band = _band_profile(scene.height_px, start, stop, half_band, half_band + 6.0 * sigma, sigma)
    contrast = cam.marker_level - cam.rod_level
    rod_level = (cam.rod_level + contrast * band).astype(np.float32)
    shift = (rows[None, :] - 0.5 * (start + stop)[:, None]) * tan
    index = np.rint((shift - first_shift) / _SHIFT_STEP_PX).astype(np.intp)
    occupancy = occupancy_table[index]  # (n, rows, cols)
    return cam.background_level - (cam.background_level - rod_level[:, :, None]) * occupancy


def render(
    scene: Scene,
    cam: CameraConfig,
    band_rows: Callable[[np.ndarray], tuple],
    n_frames: int,
    rng: np.random.Generator,
    chunk: int = RENDER_CHUNK,
) -> Iterator[np.ndarray]:
    """Frames as (n, height, width) uint16 blocks of at most ``chunk`` frames.

    ``band_rows(frames)`` gives the band-centre row at the start and at the end of each frame's
    exposure.
    """
    full = float(2**cam.bit_depth - 1)
    table = _rod_table(scene, cam.psf_sigma_px, abs(np.tan(scene.tilt_rad)) * scene.height_px)
    for begin in range(0, n_frames, chunk):
        start, stop = band_rows(np.arange(begin, min(begin + chunk, n_frames)))
        yield _expose(expected_signal(scene, cam, start, stop, table), cam, full, rng)


def noise_variance(signal: np.ndarray, cam: CameraConfig) -> np.ndarray:
    """Per-pixel noise variance in levels^2 for a signal in units of full scale."""
    full = float(2**cam.bit_depth - 1)
    return signal * (full * full / cam.electrons_per_level) + (cam.read_noise_levels * full) ** 2


def _expose(
    signal: np.ndarray, cam: CameraConfig, full: float, rng: np.random.Generator
) -> np.ndarray:
    """Shot and read noise on a signal in units of full scale, then quantisation to levels."""
    noise = rng.standard_normal(signal.shape, dtype=np.float32)
    variance = noise_variance(signal, cam).astype(np.float32, copy=False)
    np.sqrt(variance, out=variance)
    noise *= variance
    signal *= np.float32(full)
    signal += noise
    # Adding 0.5 before the clip and the truncating cast rounds to the nearest level.
    signal += np.float32(0.5)
    np.clip(signal, 0.0, full + 0.49, out=signal)
    return signal.astype(np.uint16)
