"""What else a lab's camera sees around the rod: the bed, the container wall, the intruder's body
and the grains thrown up at impact.

Rows grow downward like z, in the region of interest of one framing (one intruder in one
target: the camera is set up once for them, and the contact still is recorded in the same
framing). Everything is in units of full scale before the sensor's gains and noise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage
from scipy.special import ndtr

from granular_impact.experiment.config import CameraConfig, SceneConfig

#: Half-size (px) of the patch an ejected grain is drawn on; its blurred image fits in it.
_GRAIN_PATCH_PX = 5


@dataclass(frozen=True)
class Framing:
    """The region of interest an operator sets for one intruder in one target."""

    height_px: int
    width_px: int
    contact_row: float  # band-centre row with the tip on a nominal bed surface
    band_above_tip_px: float  # the band's height above the intruder's tip
    record_s: float  # recorded after the trigger


@dataclass(frozen=True)
class Backdrop:
    """The static picture of one run (backlight, wall, bed) and where its bed surface is."""

    static: np.ndarray  # (rows, cols) backlit background, wall and bed, blurred by the optics
    surface_row: float  # this run's bed surface (the bed is levelled anew for every drop)


@dataclass(frozen=True)
class Ejecta:
    """Grains thrown up at impact: launch time (s), column, upward and sideways speed (px/s)."""

    t0: np.ndarray
    col: np.ndarray
    up: np.ndarray
    side: np.ndarray
    diameter_px: float


def plan_framing(
    cam: CameraConfig,
    band_above_tip_px: float,
    travel_before_px: float,
    band_px: float,
    record_s: float,
) -> Framing:
    """Rows from just above the band's highest position down to a few rows into the bed, and the
    record's length after the trigger."""
    contact = cam.roi_margin_px + band_px / 2.0 + travel_before_px
    height = int(np.ceil(contact + band_above_tip_px + cam.bed_rows_px))
    width = cam.roi_width_px + cam.roi_width_px % 2  # 12-bit packing stores pixel pairs
    return Framing(height, width, contact, band_above_tip_px, record_s)


def build_backdrop(
    framing: Framing,
    cam: CameraConfig,
    set_cfg: SceneConfig,
    surface_row: float,
    grain_px: float,
    rng: np.random.Generator,
) -> Backdrop:
    """Background, container wall and grain-textured bed for one run, blurred by the optics."""
    rows = np.arange(framing.height_px, dtype=float)[:, None]
    cols = np.arange(framing.width_px, dtype=float)[None, :]
    sigma = cam.psf_sigma_px
    texture = rng.standard_normal((framing.height_px, framing.width_px))
    texture = ndimage.gaussian_filter(texture, max(grain_px / 2.0, 0.5))
    texture *= set_cfg.bed_texture_rel / max(float(texture.std()), 1e-12)
    bed = set_cfg.bed_level * (1.0 + texture)
    in_bed = ndtr((rows - surface_row) / sigma)
    image = cam.background_level * (1.0 - in_bed) + bed * in_bed
    if set_cfg.wall_width_px > 0:
        wall = ndtr((set_cfg.wall_width_px - 0.5 - cols) / sigma) * ndtr(
            (rows - (surface_row - set_cfg.rim_height_px)) / sigma
        )
        image = image * (1.0 - wall) + set_cfg.wall_level * wall
    image = ndimage.gaussian_filter(image, sigma, mode="nearest")
    return Backdrop(image.astype(np.float32), surface_row)


def body_occupancy(
    tip_rows: np.ndarray,
    axis_col: float,
    width_px: float,
    slope: float,
    body_px: float,
    shape: tuple[int, int],
    sigma: float,
) -> np.ndarray:
    """Fraction (n, rows, cols) of each pixel covered by the intruder's side view: a cone of
    slope s under a cylinder, tip at ``tip_rows``, blurred by the optics (edges as erf)."""
    rows = np.arange(shape[0], dtype=np.float32)[None, :, None]
    cols = np.arange(shape[1], dtype=np.float32)[None, None, :]
    tip = tip_rows.astype(np.float32)[:, None, None]
    height = tip - rows  # above the tip
    half = width_px / 2.0
    cone = slope * half
    half_width = np.clip(height / slope, 0.0, half) if slope > 0 else np.full_like(height, half)
    across = ndtr((half_width - np.abs(cols - axis_col)) / sigma)
    along = ndtr(height / sigma) * ndtr((cone + body_px - height) / sigma)
    return (across * along).astype(np.float32)


def launch_ejecta(
    set_cfg: SceneConfig,
    cam: CameraConfig,
    width_px: int,
    v_impact_m_s: float,
    grain_px: float,
    rng: np.random.Generator,
) -> Ejecta:
    """Grains thrown up from the crater within a few ms of impact, at a fraction of its speed."""
    n = set_cfg.ejecta_count
    speed = v_impact_m_s * 100.0 / cam.cm_per_px  # px/s
    return Ejecta(
        t0=rng.uniform(0.0, set_cfg.ejecta_spread_s, n),
        col=rng.uniform(0.0, width_px, n),
        up=speed * set_cfg.ejecta_speed_rel * rng.uniform(0.3, 1.0, n),
        # Thrown outward from the crater rim: in side view a grain always drifts sideways.
        side=speed
        * set_cfg.ejecta_speed_rel
        * rng.choice([-1.0, 1.0], n)
        * rng.uniform(0.5, 1.0, n),
        diameter_px=grain_px,
    )


def ejecta_occlusion(
    ejecta: Ejecta,
    times: np.ndarray,
    surface_row: float,
    g_px_s2: float,
    shape: tuple[int, int],
    sigma: float,
) -> np.ndarray:
    """Fraction (n, rows, cols) of the light blocked by flying grains at times ``times`` after
    impact: ballistic flights from the surface, each grain a blurred opaque disc."""
    out = np.zeros((times.size, *shape), dtype=np.float32)
    if ejecta.t0.size == 0:
        return out
    tau = times[:, None] - ejecta.t0[None, :]
    row = surface_row - ejecta.up * tau + 0.5 * g_px_s2 * tau**2
    col = ejecta.col + ejecta.side * tau
    flying = (tau > 0) & (row < surface_row) & (col > -_GRAIN_PATCH_PX)
    flying &= col < shape[1] + _GRAIN_PATCH_PX
    frame, grain = np.nonzero(flying)
    if frame.size == 0:
        return out
    spread = sigma**2 + ejecta.diameter_px**2 / 16.0
    area = np.pi * ejecta.diameter_px**2 / 4.0
    offsets = np.arange(-_GRAIN_PATCH_PX, _GRAIN_PATCH_PX + 1)
    r0 = np.rint(row[frame, grain]).astype(np.intp)
    c0 = np.rint(col[frame, grain]).astype(np.intp)
    rr = r0[:, None, None] + offsets[None, :, None]
    cc = c0[:, None, None] + offsets[None, None, :]
    d2 = (rr - row[frame, grain][:, None, None]) ** 2 + (cc - col[frame, grain][:, None, None]) ** 2
    spot = np.minimum(area / (2.0 * np.pi * spread) * np.exp(-0.5 * d2 / spread), 1.0)
    inside = (rr >= 0) & (rr < shape[0]) & (cc >= 0) & (cc < shape[1])
    rr, cc = np.broadcast_arrays(rr, cc)
    ff = np.broadcast_to(frame[:, None, None], rr.shape)
    np.add.at(out, (ff[inside], rr[inside], cc[inside]), spot[inside].astype(np.float32))
    return np.minimum(out, 1.0)


def shake_px(times: np.ndarray, set_cfg: SceneConfig, phase: float) -> np.ndarray:
    """Vertical image shift (px) of the camera shaken by the impact: a decaying ring after t = 0."""
    after = np.clip(times, 0.0, None)
    ring = np.sin(2.0 * np.pi * set_cfg.shake_hz * after + phase) - np.sin(phase)
    return np.where(
        times > 0, set_cfg.shake_px * np.exp(-after / set_cfg.shake_decay_s) * ring, 0.0
    )


def shifted(static: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """The static picture moved down by ``dy`` px in each frame (n, rows, cols), linearly."""
    rows = np.arange(static.shape[0], dtype=float)[None, :] - dy[:, None]
    low = np.floor(rows)
    frac = (rows - low)[:, :, None].astype(np.float32)
    i = np.clip(low.astype(np.intp), 0, static.shape[0] - 1)
    j = np.clip(i + 1, 0, static.shape[0] - 1)
    return static[i] * (1.0 - frac) + static[j] * frac
