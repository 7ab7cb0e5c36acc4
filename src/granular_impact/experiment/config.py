"""The virtual experiment's params (``virtual/params.yaml``): the campaign plan, the intruder
and the beds, the force law, the run-to-run scatter, the camera, the scene and the accelerometer;
and ``load``, which reads them with the lab's ``constants``.

A lab with its own recordings has none of these: its runs table says what was dropped and how
it was filmed.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granular_impact import params
from granular_impact.params import ConstantsConfig, ParamsError
from granular_impact.schema import (
    MAX_CM_PER_PX,
    MAX_FRAME_RATE,
    MAX_FRAMES,
    MAX_MASS_KG,
    MAX_NAME,
    MAX_SAMPLE_RATE,
    MAX_SEED,
    MIN_FRAME_RATE,
    NAME_RULE,
    bounded,
    choice,
    group_label,
    is_safe_name,
    run_label,
)

#: Where the virtual experiment's params live, and the lab's (for ``constants``), from the
#: repository's root.
VIRTUAL_PARAMS = Path("virtual/params.yaml")
LAB_PARAMS = Path("params.yaml")


@dataclass(frozen=True)
class SynthesizeConfig:
    campaign: str
    bed: str
    seed: int = bounded(ge=0, le=MAX_SEED)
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
    mass_kg: float = bounded(gt=0.0, le=MAX_MASS_KG)
    rod_width_cm: float = bounded(gt=0.0, le=100.0)
    marker_height_cm: float = bounded(gt=0.0, le=100.0)
    body_height_cm: float = bounded(ge=0.0, le=100.0)  # 0: the body is not drawn
    band_clearance_cm: float = bounded(gt=0.0, le=100.0)


@dataclass(frozen=True)
class TargetConfig:
    grain_density_g_cm3: float = bounded(gt=0.0, le=25.0)
    grain_diameter_mm: float = bounded(gt=0.0, le=100.0)
    bearing_factor: float = bounded(ge=0.0, le=1000.0)  # N of f: grows with the friction angle


@dataclass(frozen=True)
class PhysicsConfig:
    # Dimensionless coefficients of order 1 (the defaults: 0.8, 0.045); slopes as the series'.
    drag_coefficient: float = bounded(ge=0.0, le=100.0)
    tip_coefficient: float = bounded(ge=0.0, le=100.0)
    tip_min_slope: float = bounded(ge=0.0, le=20.0)
    static_saturation_cm: float = bounded(gt=0.0, le=1000.0)
    cone_friction: float = bounded(ge=0.0, le=10.0)
    fluctuation_amplitude: float = bounded(ge=0.0, le=3.0)
    correlation_grains: float = bounded(gt=0.0, le=1.0e4)
    container_depth_cm: float = bounded(gt=0.0, le=1000.0)
    floor_stiffness_n_m: float = bounded(gt=0.0, le=1.0e12)
    floor_damping_n_s_m: float = bounded(ge=0.0, le=1.0e9)
    reference_width_cm: float = bounded(gt=0.0, le=20.0)
    reference_density_g_cm3: float = bounded(gt=0.0, le=25.0)
    integrator: str = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    rtol: float = bounded(gt=0.0, lt=1.0)
    atol_m: float = bounded(gt=0.0, lt=1.0)


@dataclass(frozen=True)
class BedConfig:
    """The exponents of one bed's force law: h as w^b / (1 + s^q), h and f as rho_g^a."""

    width_exponent: float = bounded(ge=0.0, le=4.0)
    shape_exponent: float = bounded(gt=0.0, le=4.0)
    density_exponent: float = bounded(ge=0.0, le=4.0)


@dataclass(frozen=True)
class ScatterConfig:
    packing_rel: float = bounded(ge=0.0, lt=0.5)
    height_cm: float = bounded(ge=0.0, le=100.0)
    tilt_deg: float = bounded(ge=0.0, le=30.0)
    surface_cm: float = bounded(ge=0.0, le=1.0)


@dataclass(frozen=True)
class CameraConfig:
    # The bounds the Photron reader and the runs table apply.
    frame_rate_hz: float = bounded(ge=MIN_FRAME_RATE, le=MAX_FRAME_RATE)
    cm_per_px: float = bounded(gt=0.0, le=MAX_CM_PER_PX)
    shutter_s: float = bounded(gt=0.0, le=10.0)
    bit_depth: int = choice(8, 12)
    trigger_gate_cm: float = bounded(gt=0.0, le=100.0)  # light gate's beam above the bed
    pretrigger_s: float = bounded(ge=0.0, le=10.0)  # recorded before the trigger
    min_record_s: float = bounded(gt=0.0, le=10.0)  # after the trigger, at least...
    rest_after_stop_s: float = bounded(ge=0.0, le=10.0)  # ...and this long after the latest stop
    record_step_s: float = bounded(gt=0.0, le=10.0)  # ...rounded up to whole steps...
    max_record_s: float = bounded(gt=0.0, le=10.0)  # ...but never longer than this
    roi_width_px: int = bounded(ge=64, le=4096)
    roi_margin_px: int = bounded(ge=0, le=4096)
    bed_rows_px: int = bounded(ge=1, le=4096)
    calibration_frames: int = bounded(ge=2, le=100000)
    psf_sigma_px: float = bounded(gt=0.0, le=50.0)
    background_level: float = bounded(gt=0.0, le=1.0)
    rod_level: float = bounded(ge=0.0, le=1.0)
    marker_level: float = bounded(ge=0.0, le=1.0)
    electrons_per_level: float = bounded(gt=0.0, le=1.0e9)
    read_noise_levels: float = bounded(ge=0.0, lt=1.0)
    flicker_rel: float = bounded(ge=0.0, lt=0.5)
    flicker_hz: float = bounded(gt=0.0, le=1.0e6)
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
    shake_hz: float = bounded(gt=0.0, le=1.0e6)
    shake_decay_s: float = bounded(gt=0.0, le=100.0)


@dataclass(frozen=True)
class AccelerometerConfig:
    full_scale_g: float = bounded(gt=0.0, le=1.0e6)
    bandwidth_hz: float = bounded(gt=0.0, le=MAX_SAMPLE_RATE)
    sample_rate_hz: float = bounded(ge=1.0, le=MAX_SAMPLE_RATE)
    noise_density_g_rthz: float = bounded(ge=0.0, le=1.0e3)
    adc_bits: int = bounded(ge=4, le=24)


@dataclass(frozen=True)
class Experiment:
    """Every section the virtual experiment reads, checked against each other on load."""

    constants: ConstantsConfig
    synthesize: SynthesizeConfig
    campaigns: dict[str, dict[str, SeriesConfig]]
    intruder: IntruderConfig
    targets: dict[str, TargetConfig]
    physics: PhysicsConfig
    beds: dict[str, BedConfig]
    scatter: ScatterConfig
    camera: CameraConfig
    scene: SceneConfig
    accelerometer: AccelerometerConfig

    def check(self) -> None:
        """Names are safe; the campaign chosen and the series' targets exist; a record fits a
        camera."""
        _check_names(self)
        _check_campaigns(self)
        _check_bed(self.synthesize.bed, self.beds, "synthesize.bed")
        _check_record(self.camera)
        _check_samples(self.camera, self.accelerometer)
        _check_gate(self)

    def campaign(self) -> dict[str, SeriesConfig]:
        """The series of the campaign selected by ``synthesize.campaign``."""
        return self.campaigns[self.synthesize.campaign]


def load(
    virtual_path: str | Path = VIRTUAL_PARAMS, lab_path: str | Path = LAB_PARAMS
) -> Experiment:
    """The virtual experiment's sections from ``virtual_path``, ``constants`` from ``lab_path``."""
    return params.load(Experiment, virtual_path, lab_path)


def _check_names(experiment: Experiment) -> None:
    """Targets, beds, campaigns and series are named safely (``schema.is_safe_name``): a target
    names run ids, group labels and the truth's files, and every name lands in table cells."""
    named = {
        "targets": experiment.targets,
        "beds": experiment.beds,
        "campaigns": experiment.campaigns,
        **{f"campaigns.{name}": series for name, series in experiment.campaigns.items()},
    }
    for key, names in named.items():
        for name in names:
            if not is_safe_name(name):
                raise ParamsError(
                    f"{key}: {name[:60]!r} is not usable as a name (at most {MAX_NAME} {NAME_RULE})"
                )


def _check_campaigns(experiment: Experiment) -> None:
    if experiment.synthesize.campaign not in experiment.campaigns:
        raise ParamsError(
            f"synthesize.campaign = {experiment.synthesize.campaign!r} is not one of the "
            f"campaigns ({', '.join(sorted(experiment.campaigns))})"
        )
    for name, series in experiment.campaigns.items():
        if not series:
            raise ParamsError(f"campaigns.{name} has no series")
        for sname, cfg in series.items():
            for target in cfg.targets:
                if target not in experiment.targets:
                    raise ParamsError(
                        f"campaigns.{name}.{sname}.targets: {target!r} is not defined under "
                        f"targets ({', '.join(sorted(experiment.targets))})"
                    )


def _check_bed(name: str, beds: dict[str, BedConfig], key: str) -> None:
    if name not in beds:
        raise ParamsError(f"{key} = {name!r} is not one of the beds ({', '.join(sorted(beds))})")


def _check_gate(experiment: Experiment) -> None:
    """Every drop starts above the light gate, or nothing would trigger the camera."""
    gate = experiment.camera.trigger_gate_cm
    for name, series in experiment.campaigns.items():
        for sname, cfg in series.items():
            if min(cfg.heights_cm) <= gate:
                raise ParamsError(
                    f"campaigns.{name}.{sname}.heights_cm: a drop from {min(cfg.heights_cm):g} cm "
                    f"starts below the light gate (camera.trigger_gate_cm = {gate:g})"
                )


def _check_record(cam: CameraConfig) -> None:
    """A synthesised record must fit the frame bound a real camera's memory sets."""
    frames = cam.frame_rate_hz * (cam.pretrigger_s + cam.max_record_s)
    if frames > MAX_FRAMES:
        raise ParamsError(
            f"camera.frame_rate_hz x (camera.pretrigger_s + camera.max_record_s) = "
            f"{frames:.3g} frames per record, more than the {MAX_FRAMES} a camera holds"
        )


#: Accelerometer samples in one record at most: 0.5 s at 200 kHz, far above the bandwidth of any
#: accelerometer mounted in an intruder; the synthesis filters 200 substeps per sample, so this
#: bounds its arrays to about 160 MB.
MAX_SAMPLES = 100_000


def _check_samples(cam: CameraConfig, acc: AccelerometerConfig) -> None:
    """An accelerometer record, sampled over the longest camera record, must stay renderable."""
    samples = acc.sample_rate_hz * (cam.pretrigger_s + cam.max_record_s)
    if samples > MAX_SAMPLES:
        raise ParamsError(
            f"accelerometer.sample_rate_hz x (camera.pretrigger_s + camera.max_record_s) = "
            f"{samples:.3g} samples per record, more than {MAX_SAMPLES}"
        )


#: A planned drop: target, slope, width (cm), release height (cm), repeat.
Drop = tuple[str, float, float, float, int]


def drops(campaign: dict[str, SeriesConfig]) -> list[Drop]:
    """Every drop the series of ``campaign`` plan (a drop asked by two series twice)."""
    return [
        (target, slope, width, height, repeat)
        for s in campaign.values()
        for target in s.targets
        for width in s.widths_cm
        for slope in s.slopes
        for height in s.heights_cm
        for repeat in range(1, s.repeats + 1)
    ]


def planned_names(campaign: dict[str, SeriesConfig]) -> dict[str, set[str]]:
    """The run ids and the group labels that ``campaign`` plans."""
    planned = drops(campaign)
    return {
        "runs": {run_label(*drop) for drop in planned},
        "groups": {group_label(*drop[:3]) for drop in planned},
    }
