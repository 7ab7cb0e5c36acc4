"""The sections of params.yaml that only the virtual experiment reads: the campaign plan, the
intruder and the beds, the force law, the run-to-run scatter, the camera and the accelerometer.

A lab with its own recordings has none of these: its runs table says what was dropped and how
it was filmed.
"""

from __future__ import annotations

from dataclasses import dataclass

from granular_impact.schema import bounded, choice


@dataclass(frozen=True)
class SynthesizeConfig:
    campaign: str
    seed: int = bounded(ge=0)
    fluctuations: bool
    scatter: bool
    workers: int = bounded(ge=1, le=64)


@dataclass(frozen=True)
class SeriesConfig:
    targets: list[str]
    widths_cm: list[float] = bounded(gt=0.0, le=20.0)
    slopes: list[float] = bounded(ge=0.0, le=20.0)
    heights_cm: list[float] = bounded(gt=0.0, le=5000.0)
    repeats: int = bounded(ge=1, le=1000, default=1)
    accelerometer: bool = False


@dataclass(frozen=True)
class IntruderConfig:
    mass_kg: float = bounded(gt=0.0)
    rod_width_cm: float = bounded(gt=0.0)
    marker_height_cm: float = bounded(gt=0.0)
    body_height_cm: float = bounded(ge=0.0, le=100.0)  # 0: the body is not drawn
    band_clearance_cm: float = bounded(gt=0.0, le=100.0)


@dataclass(frozen=True)
class TargetConfig:
    grain_density_g_cm3: float = bounded(gt=0.0, le=25.0)
    grain_diameter_mm: float = bounded(gt=0.0, le=100.0)


@dataclass(frozen=True)
class PhysicsConfig:
    drag_coefficient: float = bounded(ge=0.0)
    tip_coefficient: float = bounded(ge=0.0)
    tip_min_slope: float = bounded(ge=0.0)
    bearing_factor: float = bounded(ge=0.0, le=1000.0)
    static_saturation_cm: float = bounded(gt=0.0, le=1000.0)
    cone_friction: float = bounded(ge=0.0, le=10.0)
    fluctuation_amplitude: float = bounded(ge=0.0, le=3.0)
    correlation_grains: float = bounded(gt=0.0)
    container_depth_cm: float = bounded(gt=0.0)
    floor_stiffness_n_m: float = bounded(gt=0.0)
    floor_damping_n_s_m: float = bounded(ge=0.0)
    integrator: str = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    rtol: float = bounded(gt=0.0, lt=1.0)
    atol_m: float = bounded(gt=0.0)


@dataclass(frozen=True)
class ScatterConfig:
    packing_rel: float = bounded(ge=0.0, lt=0.5)
    height_cm: float = bounded(ge=0.0)
    tilt_deg: float = bounded(ge=0.0, le=30.0)
    surface_cm: float = bounded(ge=0.0, le=1.0)


@dataclass(frozen=True)
class CameraConfig:
    frame_rate_hz: float = bounded(gt=0.0, le=1.0e7)  # the fastest cameras reach 10 Mfps
    cm_per_px: float = bounded(gt=0.0)
    shutter_s: float = bounded(gt=0.0)
    bit_depth: int = choice(8, 12)
    pretrigger_s: float = bounded(ge=0.0)
    record_after_impact_s: float = bounded(gt=0.0)
    rest_after_stop_s: float = bounded(ge=0.0)
    max_record_after_impact_s: float = bounded(gt=0.0, le=10.0)
    roi_width_px: int = bounded(ge=64, le=4096)
    roi_margin_px: int = bounded(ge=0, le=4096)
    bed_rows_px: int = bounded(ge=1, le=4096)
    calibration_frames: int = bounded(ge=2, le=100000)
    psf_sigma_px: float = bounded(gt=0.0, le=50.0)
    background_level: float = bounded(gt=0.0, le=1.0)
    rod_level: float = bounded(ge=0.0, le=1.0)
    marker_level: float = bounded(ge=0.0, le=1.0)
    electrons_per_level: float = bounded(gt=0.0)
    read_noise_levels: float = bounded(ge=0.0, lt=1.0)
    flicker_rel: float = bounded(ge=0.0, lt=0.5)
    flicker_hz: float = bounded(gt=0.0)
    vignetting: float = bounded(ge=0.0, lt=1.0)
    prnu_rel: float = bounded(ge=0.0, lt=0.5)
    hot_pixels: int = bounded(ge=0, le=10000)


@dataclass(frozen=True)
class SceneConfig:
    """What surrounds the rod in view: the bed, the container wall, the body, ejecta, shake."""

    bed_level: float = bounded(ge=0.0, le=1.0)
    bed_texture_rel: float = bounded(ge=0.0, le=1.0)
    wall_width_px: int = bounded(ge=0, le=4096)
    wall_level: float = bounded(ge=0.0, le=1.0)
    rim_height_px: float = bounded(ge=0.0, le=4096.0)
    body_level: float = bounded(ge=0.0, le=1.0)
    ejecta_count: int = bounded(ge=0, le=100000)
    ejecta_speed_rel: float = bounded(ge=0.0, le=2.0)
    ejecta_spread_s: float = bounded(gt=0.0, le=1.0)
    shake_px: float = bounded(ge=0.0, le=10.0)
    shake_hz: float = bounded(gt=0.0)
    shake_decay_s: float = bounded(gt=0.0)


@dataclass(frozen=True)
class AccelerometerConfig:
    full_scale_g: float = bounded(gt=0.0)
    bandwidth_hz: float = bounded(gt=0.0)
    sample_rate_hz: float = bounded(gt=0.0)
    noise_density_g_rthz: float = bounded(ge=0.0)
    adc_bits: int = bounded(ge=4, le=24)
