"""What the high-speed camera records of one run: the rod and its band over the lab's scene.

The scene is backlit: a bright background, the dark rod, a bright band painted on the rod, the
intruder's dark body, the grain bed and the container wall (``scene``). Rows grow downward like
z; pixel (row r, column c) has its centre at coordinates (r, c). Each frame integrates the
moving band over the exposure (motion blur), is blurred by the optics (Gaussian PSF), shifted by
the camera's ringing after impact, lit by flickering lamps through a vignetting lens onto
pixels of slightly unequal gain, and carries shot and read noise before quantisation; a few hot
pixels sit near full scale.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
from scipy.special import ndtr

from granular_impact.experiment import scene as lab
from granular_impact.experiment.config import CameraConfig, SceneConfig

#: Frames rendered per block, and an upper estimate of the bytes each pixel of a block needs
#: (the rod, body, ejecta, static picture and signal layers, the noise).
RENDER_CHUNK = 256
RENDER_BYTES_PER_PIXEL = 64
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


def gate_time(v_impact: float, g: float, gate_m: float) -> float:
    """When (s, before impact: negative) the falling tip crosses a light gate ``gate_m`` above
    the bed: the root nearest impact of z(t) = v_i t + g t^2 / 2 = -gate_m."""
    speed_at_gate = np.sqrt(max(v_impact**2 - 2.0 * g * gate_m, 0.0))
    return float((speed_at_gate - v_impact) / g) if g > 0.0 else -gate_m / v_impact


def record_length(cam: CameraConfig, latest_stop_after_trigger_s: float) -> float:
    """The record (s after the trigger) an operator sets for a framing whose slowest trial drop
    stops ``latest_stop_after_trigger_s`` after its trigger: ``rest_after_stop_s`` more, rounded
    up to whole ``record_step_s``, at least ``min_record_s``, never more than ``max_record_s``."""
    wanted = latest_stop_after_trigger_s + cam.rest_after_stop_s
    steps = np.ceil(wanted / cam.record_step_s - 1e-9) if np.isfinite(wanted) else np.inf
    return float(min(max(steps * cam.record_step_s, cam.min_record_s), cam.max_record_s))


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


def rod_layer(
    scene: Scene,
    cam: CameraConfig,
    start: np.ndarray,
    stop: np.ndarray,
    table: tuple[np.ndarray, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Rod occupancy (n, height, width) and the rod's level along it (n, height, 1), for
    band-centre rows moving from ``start`` to ``stop`` during each frame's exposure."""
    sigma = cam.psf_sigma_px
    rows = np.arange(scene.height_px, dtype=float)
    tan = np.tan(scene.tilt_rad)
    occupancy_table, first_shift = table or _rod_table(scene, sigma, abs(tan) * scene.height_px)
    half_band = scene.marker_height_px / 2.0
    band = _band_profile(scene.height_px, start, stop, half_band, half_band + 6.0 * sigma, sigma)
    contrast = cam.marker_level - cam.rod_level
    level = (cam.rod_level + contrast * band).astype(np.float32)
    shift = (rows[None, :] - 0.5 * (start + stop)[:, None]) * tan
    index = np.rint((shift - first_shift) / _SHIFT_STEP_PX).astype(np.intp)
    return occupancy_table[index], level[:, :, None]


def expected_signal(
    scene: Scene,
    cam: CameraConfig,
    start: np.ndarray,
    stop: np.ndarray,
    table: tuple[np.ndarray, float] | None = None,
) -> np.ndarray:
    """Noise-free image (n, height, width) of the rod and band over a plain backlight, in units
    of full scale: what the band's position is read from (the Cramer-Rao bound uses it)."""
    occupancy, level = rod_layer(scene, cam, start, stop, table)
    return cam.background_level - (cam.background_level - level) * occupancy


@dataclass(frozen=True)
class Shot:
    """Everything drawn in one recording that is fixed before its first frame."""

    scene: Scene  # the rod and its band
    backdrop: lab.Backdrop  # the static picture: backlight, wall, bed
    band_above_tip_px: float
    slope: float
    width_px: float
    body_px: float
    ejecta: lab.Ejecta
    gain: np.ndarray  # (rows, cols) vignetting times the pixels' gains
    hot: tuple[np.ndarray, np.ndarray]  # rows and columns of the hot pixels
    flicker_phase: float
    shake_phase: float

    def shake(self, times: np.ndarray, scene_cfg: SceneConfig) -> np.ndarray:
        """The image's vertical shift (px) at frame times ``times`` after impact."""
        return lab.shake_px(times, scene_cfg, self.shake_phase)


def sensor_gain(shape: tuple[int, int], cam: CameraConfig, rng: np.random.Generator) -> np.ndarray:
    """Vignetting about an optical axis somewhere in the region, times each pixel's own gain."""
    rows = np.arange(shape[0], dtype=float)[:, None]
    cols = np.arange(shape[1], dtype=float)[None, :]
    axis_r, axis_c = rng.uniform(0, shape[0]), rng.uniform(0, shape[1])
    r2 = (rows - axis_r) ** 2 + (cols - axis_c) ** 2
    vignette = 1.0 - cam.vignetting * r2 / r2.max()
    prnu = 1.0 + cam.prnu_rel * rng.standard_normal(shape)
    return (vignette * prnu).astype(np.float32)


def _frame_signal(
    shot: Shot,
    cam: CameraConfig,
    scene_cfg: SceneConfig,
    start: np.ndarray,
    stop: np.ndarray,
    times: np.ndarray,
    table: tuple[np.ndarray, float],
    g_px_s2: float,
) -> np.ndarray:
    """Noise-free frames (n, rows, cols), full scale: the static picture, the rod, band and
    body hidden below the surface, the ejecta, then the light and the sensor's gains."""
    scene, backdrop = shot.scene, shot.backdrop
    dy = shot.shake(times, scene_cfg)
    start, stop = start + dy, stop + dy
    image = lab.shifted(backdrop.static, dy)
    rows = np.arange(scene.height_px, dtype=np.float32)[None, :]
    surface = (backdrop.surface_row + dy)[:, None]
    visible = (1.0 - ndtr((rows - surface) / cam.psf_sigma_px)).astype(np.float32)[:, :, None]
    tip = 0.5 * (start + stop) + shot.band_above_tip_px
    body_top = tip - (shot.slope * shot.width_px / 2.0 + shot.body_px)
    rod_end = ndtr((body_top[:, None] - rows) / cam.psf_sigma_px).astype(np.float32)[:, :, None]
    occupancy, level = rod_layer(scene, cam, start, stop, table)
    image -= (image - level) * (occupancy * visible * rod_end)
    if shot.body_px > 0:
        axis = scene.rod_col + shot.band_above_tip_px * np.tan(scene.tilt_rad)
        body = lab.body_occupancy(
            tip, axis, shot.width_px, shot.slope, shot.body_px, image.shape[1:], cam.psf_sigma_px
        )
        image -= (image - scene_cfg.body_level) * (body * visible)
    blocked = lab.ejecta_occlusion(
        shot.ejecta, times, backdrop.surface_row, g_px_s2, image.shape[1:], cam.psf_sigma_px
    )
    image *= 1.0 - blocked
    light = 1.0 + cam.flicker_rel * np.sin(
        2.0 * np.pi * cam.flicker_hz * times + shot.flicker_phase
    )
    image *= light.astype(np.float32)[:, None, None] * shot.gain[None]
    return image


def render(
    shot: Shot,
    cam: CameraConfig,
    scene_cfg: SceneConfig,
    band_rows: Callable[[np.ndarray], tuple],
    times: np.ndarray,
    g_m_s2: float,
    rng: np.random.Generator,
    chunk: int = RENDER_CHUNK,
) -> Iterator[np.ndarray]:
    """Frames as (n, height, width) uint16 blocks of at most ``chunk`` frames.

    ``band_rows(frames)`` gives the band-centre row at the start and at the end of each frame's
    exposure (without the camera's shake); ``times`` are the frames' times after impact (s).
    """
    full = float(2**cam.bit_depth - 1)
    scene = shot.scene
    table = _rod_table(scene, cam.psf_sigma_px, abs(np.tan(scene.tilt_rad)) * scene.height_px)
    g_px_s2 = g_m_s2 * 100.0 / cam.cm_per_px
    hot_level = np.uint16(round(0.97 * full))
    for begin in range(0, times.size, chunk):
        frames = np.arange(begin, min(begin + chunk, times.size))
        start, stop = band_rows(frames)
        signal = _frame_signal(shot, cam, scene_cfg, start, stop, times[frames], table, g_px_s2)
        block = _expose(signal, cam, full, rng)
        block[:, shot.hot[0], shot.hot[1]] = hot_level
        yield block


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
