"""The sections of params.yaml that the analysis reads: tracking, smoothing, drag, collapse; and
the gravity the analysis accepts.

They live apart from the algorithms that use them so that loading params.yaml imports no
numerical library: every notebook stage loads it, and scipy.optimize alone would add half a
second to each.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from granular_impact.schema import GRAVITY_M_S2, bounded


def check_gravity(g: float, key: str, error: type[Exception]) -> float:
    """``g`` if it lies in GRAVITY_M_S2; otherwise ``error`` naming ``key`` (the option or the
    params key it came from)."""
    low, high = GRAVITY_M_S2
    if not low <= g <= high:  # NaN fails too
        raise error(
            f"{key} = {g!r} is out of range; it must be the Earth's surface gravity, {low:g} to "
            f"{high:g} m/s^2 (another unit, e.g. 981 cm/s^2 or 32.2 ft/s^2, or a typo?)"
        )
    return g


@dataclass(frozen=True)
class TrackerConfig:
    """Knobs of the tracker (``tracking.method`` in params.yaml); the defaults suit most videos."""

    chunk_frames: int = bounded(512, ge=1, le=65536)  # frames read per block
    lost_correlation: float = bounded(0.6, gt=0.0, lt=1.0)  # match below this: marker lost
    template_step_px: float = bounded(1.0 / 16.0, gt=0.0, le=0.5)
    cutoff_cycles_per_px: float = bounded(0.75, gt=0.0, le=10.0)  # template band limit
    rounds: int = bounded(1, ge=1, le=10)  # template rebuild + refine passes
    max_step_px: int = bounded(12, ge=1, le=1000)  # fastest the marker moves between frames
    max_residual_ratio: float = bounded(2.5, gt=1.0, le=1000.0)  # residual / running median: lost
    # Frames resuming after a gap farther than this (px) from where the motion leads stay lost.
    resume_tolerance_px: float = bounded(3.0, gt=0.0, le=1000.0)


@dataclass(frozen=True)
class TrackingConfig:
    """The ``tracking`` section: where the videos are tracked, and the tracker's knobs."""

    workers: int = bounded(ge=1, le=64)
    scheduler_address: str = field(default="", metadata={})  # running Dask scheduler, "" = local
    method: TrackerConfig = field(default_factory=TrackerConfig)


@dataclass(frozen=True)
class SmoothingConfig:
    """The ``smoothing`` section of params.yaml."""

    width_fraction: float = bounded(0.025, gt=0.0, lt=1.0)  # Gaussian window / record length
    fit_frames: int = bounded(24, ge=4, le=10000)  # frames each side in impact and stop fits
    max_gap_frames: int = bounded(40, ge=0, le=100_000)  # lost frames interpolated (0: refuse)
    # A bridged gap after which the track resumes farther than this (cm) from where its motion
    # leads is a splice onto another feature: refused.
    resume_tolerance_cm: float = bounded(0.12, gt=0.0, le=100.0)
    stop_fit_s: float = bounded(0.01, gt=0.0, le=10.0)  # approach to rest used by the stop fit
    workers: int = bounded(1, ge=1, le=64)  # processes over the runs of a campaign


@dataclass(frozen=True)
class DragConfig:
    """The ``drag`` section of params.yaml."""

    # A step below 10 um (a fortieth of a typical 0.04 cm pixel) resolves nothing more and makes
    # the grid, and the runs x runs x depths arrays of its jackknife, grow without use.
    dz_cm: float = bounded(0.02, ge=1.0e-3, le=1.0)  # step of the common depth grid
    kp_cutoff: float = bounded(0.05, gt=0.0, lt=1.0)  # K_p below this is not used
    min_relative_dk: float = bounded(0.2, ge=0.0, lt=2.0)  # |dK_i| / mean K_i to keep a pair
    h_smoothing_cm: float = bounded(0.3, gt=0.0, le=10.0)  # Gaussian sigma of dh/dz giving h
    taper_cm: float = bounded(0.5, ge=0.0, le=10.0)  # a run's weight fades to 0 over this
    min_runs: int = bounded(4, ge=2, le=1000)  # the curves end where fewer runs than this remain
    max_band_fraction: float = bounded(0.5, gt=0.0, le=100.0)  # ... or the 2-sigma band passes this


#: The scalings of the collisional model (eq. 8) that the families test, as exponents:
#: h grows as w^2 (width), falls as 1 / (1 + s^q) with q = 2 (shape), grows as rho_g (density).
HYPOTHESES = {"width": 2.0, "shape": 2.0, "density": 1.0}


@dataclass(frozen=True)
class CollapseConfig:
    """The ``collapse`` section of params.yaml: which runs form each family."""

    shape_target: str = "sand"
    shape_width_cm: float = bounded(3.8, gt=0.0, le=20.0)
    width_target: str = "sand"
    width_slope: float = bounded(1.0, ge=0.0, le=20.0)
    density_slope: float = bounded(0.0, ge=0.0, le=20.0)
    density_width_cm: float = bounded(3.8, gt=0.0, le=20.0)
    plateau_energy_j: float = bounded(0.5, ge=0.0, le=1.0e4)  # t_stop is compared above this K_i
    tip_slope: float = bounded(1.0, ge=0.0, le=20.0)  # cones sharper than this carry a tip term
    min_energy_ratio: float = bounded(2.0, ge=1.0, le=1.0e6)  # stop laws need K_i spanning this
