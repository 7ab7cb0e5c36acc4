"""The virtual experiment: perform every run of a campaign and write what the instruments saw.

Outputs, under ``raw/``: ``runs.csv``, ``videos/<run>.cih + .mraw``, ``accel/<run>.csv`` and
``calibration/<target>_<intruder>.cih + .mraw`` (the still of the intruder resting on the bed,
one per camera framing); under
``truth/`` (for validation only): ``runs.csv`` (true impact, stop and scatter of each run),
``runs/<run>.csv`` (true z, v, a at every frame) and ``models/<target>_<intruder>.csv`` (the
mean h(z), f(z) and the integral of h that the analysis must recover).
"""

from __future__ import annotations

import warnings
import zlib
from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.integrate import cumulative_trapezoid

from granular_impact.experiment import accelerometer, camera
from granular_impact.experiment import scene as lab
from granular_impact.experiment.campaign import Run, plan, runs_table
from granular_impact.experiment.config import CameraConfig, Experiment
from granular_impact.experiment.forces import (
    Bed,
    DepthProfile,
    Floor,
    ForceLaw,
    Trajectory,
    integrate,
    lognormal_field,
)
from granular_impact.geometry import Intruder
from granular_impact.io import memory, photron
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.schema import MAX_FRAME_PIXELS
from granular_impact.workers import map_runs

#: Depth step of the tabulated force law; well below the smallest correlation length (3 mm).
DEPTH_STEP_M = 1.0e-4
#: Depth step of the published true models.
MODEL_STEP_CM = 0.05


@dataclass(frozen=True)
class Realisation:
    """What differs between two drops of the same intruder into the same target."""

    density_factor: float
    release_height_cm: float
    tilt_rad: float
    col_offset_px: float
    impact_phase: float  # fraction of a frame between the trigger and the next frame's mid-exposure
    surface_cm: float  # the bed's level against the nominal one (down is positive)


def bed(params: Experiment, name: str) -> Bed:
    """The exponents of bed ``name`` (of ``beds``), at the reference of ``physics``."""
    exponents, ph = params.beds[name], params.physics
    return Bed(
        exponents.width_exponent,
        exponents.shape_exponent,
        exponents.density_exponent,
        ph.reference_width_cm / 100.0,
        ph.reference_density_g_cm3 * 1000.0,
    )


def force_law(params: Experiment, intruder: Intruder, target: str) -> ForceLaw:
    """The mean force law of an intruder in a target, from ``physics``, ``targets`` and the bed
    ``synthesize.bed`` names."""
    ph, bed_target = params.physics, params.targets[target]
    rho = bed_target.grain_density_g_cm3 * 1000.0
    return ForceLaw(
        intruder,
        rho,
        ph.drag_coefficient,
        ph.tip_coefficient,
        ph.tip_min_slope,
        bed_target.bearing_factor,
        ph.static_saturation_cm / 100.0,
        ph.cone_friction,
        params.constants.g_m_s2,
        bed(params, params.synthesize.bed),
    )


def container_floor(params: Experiment) -> Floor:
    ph = params.physics
    return Floor(ph.container_depth_cm / 100.0, ph.floor_stiffness_n_m, ph.floor_damping_n_s_m)


def run_streams(seed: int, run_id: str) -> list[np.random.Generator]:
    """Independent generators for scatter, drag field, camera and accelerometer of one run.

    Seeded by the run id, so a run's data do not change when other runs are added or removed.
    """
    sequence = np.random.SeedSequence([seed, zlib.crc32(run_id.encode())])
    return [np.random.default_rng(s) for s in sequence.spawn(4)]


def realise(run: Run, params: Experiment, rng: np.random.Generator) -> Realisation:
    phase = float(rng.uniform())
    if not params.synthesize.scatter:
        return Realisation(1.0, run.release_height_cm, 0.0, 0.0, phase, 0.0)
    sc = params.scatter
    return Realisation(
        density_factor=float(1.0 + sc.packing_rel * rng.standard_normal()),
        release_height_cm=float(
            max(run.release_height_cm + sc.height_cm * rng.standard_normal(), 0.0)
        ),
        tilt_rad=float(np.radians(sc.tilt_deg * rng.standard_normal())),
        col_offset_px=float(rng.uniform(-0.5, 0.5)),
        impact_phase=phase,
        surface_cm=float(sc.surface_cm * rng.standard_normal()),
    )


def run_profile(
    params: Experiment, run: Run, real: Realisation, rng: np.random.Generator
) -> DepthProfile:
    """The force law this drop meets: the mean law at its packing, with collision fluctuations."""
    depth = params.physics.container_depth_cm / 100.0 + 0.01
    mean = DepthProfile.tabulate(force_law(params, run.intruder, run.target), depth, DEPTH_STEP_M)
    field = 1.0
    if params.synthesize.fluctuations:
        grain_m = params.targets[run.target].grain_diameter_mm / 1000.0
        field = lognormal_field(
            mean.drag.size,
            DEPTH_STEP_M,
            params.physics.correlation_grains * grain_m,
            params.physics.fluctuation_amplitude,
            rng,
        )
    return mean.scaled(real.density_factor * field, real.density_factor)


def simulate(params: Experiment, run: Run, real: Realisation, profile: DepthProfile) -> Trajectory:
    """Integrate the drop from impact for as long as any record lasts."""
    cam = params.camera
    g = params.constants.g_m_s2
    v_impact = float(np.sqrt(2.0 * g * real.release_height_cm / 100.0))
    horizon = cam.max_record_s + 2.0 / cam.frame_rate_hz + cam.shutter_s
    return integrate(
        profile,
        run.intruder.mass_kg,
        g,
        v_impact,
        horizon,
        container_floor(params),
        params.physics.rtol,
        params.physics.atol_m,
        method=params.physics.integrator,
    )


def trigger_time(params: Experiment, trajectory: Trajectory) -> float:
    """When the tip crosses the light gate (s after impact: negative)."""
    return camera.gate_time(
        trajectory.v_impact, params.constants.g_m_s2, params.camera.trigger_gate_cm / 100.0
    )


def frame_times(
    params: Experiment, real: Realisation, trajectory: Trajectory, record_s: float
) -> np.ndarray:
    """True mid-exposure time (s after impact) of every frame of a record of ``record_s`` after
    the trigger; the frame clock runs free of the gate (``real.impact_phase``)."""
    cam = params.camera
    before = int(round(cam.pretrigger_s * cam.frame_rate_hz))
    total = before + int(round(record_s * cam.frame_rate_hz))
    return (
        trigger_time(params, trajectory)
        + (np.arange(total) - before + real.impact_phase) / cam.frame_rate_hz
    )


@dataclass(frozen=True)
class Extent:
    """How far one drop's band travels in view, and how long it lasts: what the framing and its
    record length must hold."""

    run: str
    above_px: float  # band rows above its contact position in the first frame's exposure
    deepest_cm: float  # deepest tip position
    stop_after_trigger_s: float  # the stop, counted from the trigger (inf: still moving)


def integrated(params: Experiment, run: Run) -> tuple[Realisation, Trajectory]:
    """The run's scatter and its integrated drop; the same at every call."""
    rng_scatter, rng_field, _, _ = run_streams(params.synthesize.seed, run.run_id)
    real = realise(run, params, rng_scatter)
    return real, simulate(params, run, real, run_profile(params, run, real, rng_field))


def drop(
    params: Experiment, run: Run, record_s: float
) -> tuple[Realisation, Trajectory, np.ndarray]:
    """The run's scatter, its integrated drop and the frame times of a ``record_s`` record."""
    real, trajectory = integrated(params, run)
    return real, trajectory, frame_times(params, real, trajectory, record_s)


def extent(run: Run, params: Experiment) -> Extent:
    """The band's travel in one drop and its stop after the trigger, from its simulation."""
    return drop_extent(run, params, *integrated(params, run))


def drop_extent(run: Run, params: Experiment, real: Realisation, trajectory: Trajectory) -> Extent:
    """``extent`` of a drop already integrated (``integrated``)."""
    cam = params.camera
    first = frame_times(params, real, trajectory, 0.0)[:1]
    z_open = trajectory.position(first - 0.5 * cam.shutter_s)[0]
    t_trigger = trigger_time(params, trajectory)
    return Extent(
        run.run_id,
        -z_open * 100.0 / cam.cm_per_px,
        trajectory.z_stop * 100.0,  # the tip moves down until it stops (or the record ends)
        trajectory.t_stop - t_trigger,
    )


def plan_framings(
    params: Experiment, extents: list[Extent], runs: list[Run]
) -> dict[str, lab.Framing]:
    """One framing per intruder and target; the band is painted on the rod above the intruder's
    body, high enough to stay above the bed at its deepest stop in any target, as a lab would
    mount it."""
    cam, rod = params.camera, params.intruder
    band_px = rod.marker_height_cm / cam.cm_per_px
    by_run = {e.run: e for e in extents}
    # Per intruder, over every target: how far above its tip the band must clear, the top of
    # the body or the bed at the deepest stop, whichever is higher.
    clear: dict[str, float] = {}
    above: dict[str, float] = {}  # per framing
    latest: dict[str, float] = {}  # per framing: its slowest stop after the trigger
    intruder: dict[str, str] = {}
    for run in runs:
        extent = by_run[run.run_id]
        label = run.intruder.label
        body_top_cm = run.intruder.tip_length_cm + rod.body_height_cm
        clear[label] = max(clear.get(label, body_top_cm), extent.deepest_cm)
        above[run.framing] = max(above.get(run.framing, 0.0), extent.above_px)
        latest[run.framing] = max(latest.get(run.framing, 0.0), extent.stop_after_trigger_s)
        intruder[run.framing] = label
    framings = {}
    for name, label in intruder.items():
        height_cm = clear[label] + rod.band_clearance_cm + band_px * cam.cm_per_px
        framings[name] = lab.plan_framing(
            cam,
            height_cm / cam.cm_per_px,
            above[name],
            band_px,
            camera.record_length(cam, latest[name]),
        )
    for name, framing in sorted(framings.items()):
        _check_framing(cam, name, framing)
    return framings


def _check_framing(cam: CameraConfig, name: str, framing: lab.Framing) -> None:
    """Refuse a region of interest larger than any sensor, or one whose frames cannot be
    rendered in the memory available."""
    pixels = framing.height_px * framing.width_px
    where = f"framing {name}: the region of interest of {framing.height_px} x {framing.width_px} px"
    if pixels > MAX_FRAME_PIXELS:
        raise ValueError(
            f"{where} (camera.cm_per_px = {cam.cm_per_px:g}) is more than the "
            f"{MAX_FRAME_PIXELS} px of any high-speed sensor"
        )
    memory.check(
        camera.RENDER_BYTES_PER_PIXEL * camera.RENDER_CHUNK * pixels,
        f"{where}: rendering",
        ValueError,
    )


def _shot(
    params: Experiment, run: Run, framing: lab.Framing, real: Realisation, rng: np.random.Generator
) -> camera.Shot:
    """Everything fixed in one recording: where the rod, the bed and the grains are."""
    cam, rod, set_cfg = params.camera, params.intruder, params.scene
    grain_px = params.targets[run.target].grain_diameter_mm / 10.0 / cam.cm_per_px
    surface_row = framing.contact_row + framing.band_above_tip_px + real.surface_cm / cam.cm_per_px
    scene = camera.Scene(
        framing.height_px,
        framing.width_px,
        surface_row - framing.band_above_tip_px,
        (framing.width_px - 1) / 2.0 + real.col_offset_px,
        real.tilt_rad,
        rod.marker_height_cm / cam.cm_per_px,
        rod.rod_width_cm / cam.cm_per_px,
    )
    shape = (framing.height_px, framing.width_px)
    backdrop = lab.build_backdrop(framing, cam, set_cfg, surface_row, grain_px, rng)
    v_impact = float(np.sqrt(2.0 * params.constants.g_m_s2 * real.release_height_cm / 100.0))
    # The sensor and the lens belong to the framing: every run filmed in it and its still share
    # the same pixel gains, hot pixels and vignetting.
    sensor = run_streams(params.synthesize.seed, f"sensor {run.framing}")[0]
    hot = (
        sensor.integers(0, framing.height_px, cam.hot_pixels),
        sensor.integers(0, framing.width_px, cam.hot_pixels),
    )
    return camera.Shot(
        scene=scene,
        backdrop=backdrop,
        band_above_tip_px=framing.band_above_tip_px,
        slope=run.intruder.slope,
        width_px=run.intruder.width_cm / cam.cm_per_px,
        body_px=rod.body_height_cm / cam.cm_per_px,
        ejecta=lab.launch_ejecta(set_cfg, cam, framing.width_px, v_impact, grain_px, rng),
        gain=camera.sensor_gain(shape, cam, sensor),
        hot=hot,
        flicker_phase=float(rng.uniform(0.0, 2.0 * np.pi)),
        shake_phase=float(rng.uniform(0.0, 2.0 * np.pi)),
    )


def _write(params: Experiment, path: Path, frames, trigger_frame: int, comment: str) -> None:
    cam = params.camera
    path.parent.mkdir(parents=True, exist_ok=True)
    photron.write_video(
        path,
        frames,
        color_bit=cam.bit_depth,
        frame_rate=cam.frame_rate_hz,
        shutter_s=cam.shutter_s,
        comment=comment,
        trigger_frame=trigger_frame,
    )


def synthesize_run(
    run: Run, params: Experiment, framings: dict[str, lab.Framing], raw_dir: Path, truth_dir: Path
) -> dict:
    """Perform one drop, write its video (and accelerometer record) and its truth."""
    _, _, rng_camera, rng_accel = run_streams(params.synthesize.seed, run.run_id)
    real, trajectory, times = drop(params, run, framings[run.framing].record_s)
    cam = params.camera
    half_exposure = 0.5 * cam.shutter_s
    z, v, a = trajectory.state(times)
    z_open = trajectory.position(times - half_exposure)
    z_close = trajectory.position(times + half_exposure)
    shot = _shot(params, run, framings[run.framing], real, rng_camera)
    scene = shot.scene

    def band_rows(frames: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return (
            scene.marker_row(z_open[frames], cam.cm_per_px),
            scene.marker_row(z_close[frames], cam.cm_per_px),
        )

    before = int(round(cam.pretrigger_s * cam.frame_rate_hz))
    frames = camera.render(
        shot, cam, params.scene, band_rows, times, params.constants.g_m_s2, rng_camera
    )
    _write(params, raw_dir / run.video_path, frames, before, f"run {run.run_id}")
    if run.accelerometer:
        # the accelerometer shares the camera's clock: zero at the trigger frame
        offset = trigger_time(params, trajectory) + real.impact_phase / cam.frame_rate_hz
        record = accelerometer.record(
            lambda t: trajectory.state(t + offset)[2],
            float(times[0] - offset),
            float(times[-1] - offset),
            params.accelerometer,
            params.constants.g_m_s2,
            rng_accel,
        )
        write_csv(record, raw_dir / run.accel_path)
    write_csv(
        pd.DataFrame(
            {
                "frame": np.arange(times.size),
                "t_s": times,
                "z_cm": z * 100.0,
                "v_m_s": v,
                "a_m_s2": a,
                "marker_row_px": scene.marker_row(z, cam.cm_per_px)
                + shot.shake(times, params.scene),
            }
        ),
        truth_dir / "runs" / f"{run.run_id}.csv",
    )
    if trajectory.outcome != "stopped":
        warnings.warn(
            f"run {run.run_id}: the intruder did not stop in the bed "
            f"(outcome {trajectory.outcome!r}, depth {trajectory.z_stop * 100:.2f} cm)",
            stacklevel=1,
        )
    return {
        "run": run.run_id,
        "framing": run.framing,
        "release_height_cm": real.release_height_cm,
        "v_impact_m_s": trajectory.v_impact,
        "K_i_J": 0.5 * run.intruder.mass_kg * trajectory.v_impact**2,
        "t_stop_s": trajectory.t_stop,
        "z_stop_cm": trajectory.z_stop * 100.0,
        "outcome": trajectory.outcome,
        "density_factor": real.density_factor,
        "tilt_deg": np.degrees(real.tilt_rad),
        "impact_phase_frames": real.impact_phase,
        "surface_cm": real.surface_cm,
        "roi_height_px": scene.height_px,
        "roi_width_px": scene.width_px,
        "marker_row_at_impact_px": scene.marker_row_at_impact,
        "rod_col_px": scene.rod_col,
    }


def synthesize_still(run: Run, params: Experiment, framing: lab.Framing, raw_dir: Path) -> dict:
    """The contact still of a framing: the intruder resting with its tip on a freshly levelled
    bed (its own level scatter), nothing moving, nothing thrown up."""
    name = f"contact {run.framing}"
    rng_scatter, _, rng_camera, _ = run_streams(params.synthesize.seed, name)
    real = realise(run, params, rng_scatter)
    cam = params.camera
    shot = _shot(params, run, framing, real, rng_camera)
    still = np.full(cam.calibration_frames, shot.scene.marker_row_at_impact)
    times = -1.0 - np.arange(still.size)[::-1] / cam.frame_rate_hz  # long before any impact
    frames = camera.render(
        shot, cam, params.scene, lambda f: (still[f], still[f]), times, 0.0, rng_camera
    )
    _write(params, raw_dir / run.contact_path, frames, 0, name)
    return {"framing": run.framing, "contact_row_px": shot.scene.marker_row_at_impact}


def model_table(law: ForceLaw, depth_cm: float) -> pd.DataFrame:
    """True mean h(z), f(z) and the integral of h dz on a fine depth grid."""
    fine = np.linspace(0.0, depth_cm / 100.0, int(round(depth_cm / MODEL_STEP_CM)) * 50 + 1)
    integral = cumulative_trapezoid(law.drag(fine), fine, initial=0.0)
    coarse = slice(None, None, 50)
    return pd.DataFrame(
        {
            "z_cm": fine[coarse] * 100.0,
            "h_kg_m": law.drag(fine[coarse]),
            "f_N": law.static(fine[coarse]),
            "int_h_kg": integral[coarse],
        }
    )


def synthesize_campaign(
    params: Experiment, raw_dir: str | Path, truth_dir: str | Path
) -> pd.DataFrame:
    """Perform the selected campaign; both directories appear complete or not at all.

    The drops are simulated twice: once to frame the camera for each intruder and target (the
    region must hold the fastest drop's first frame and the deepest stop), once to film them.
    Each folder must be a new one, or one this function wrote before (``staged_directory``), and
    neither may hold the other; all of it is checked before any work.
    """
    runs = plan(params)
    workers = params.synthesize.workers
    with (
        staged_directory(raw_dir, inputs=(truth_dir,)) as raw,
        staged_directory(truth_dir) as truth,
    ):
        models = {(run.target, run.intruder.label): (run.target, run.intruder) for run in runs}
        for (target, label), (_, intruder) in sorted(models.items()):
            write_csv(
                model_table(force_law(params, intruder, target), params.physics.container_depth_cm),
                truth / "models" / f"{target}_{label}.csv",
            )
        extents = map_runs(partial(extent, params=params), runs, workers=workers, desc="frame")
        framings = plan_framings(params, extents, runs)
        first = {run.framing: run for run in reversed(runs)}
        stills = [
            synthesize_still(run, params, framings[key], raw) for key, run in sorted(first.items())
        ]
        work = partial(
            synthesize_run, params=params, framings=framings, raw_dir=raw, truth_dir=truth
        )
        rows = map_runs(work, runs, workers=workers, desc="synthesize")
        summary = pd.DataFrame(rows)
        write_csv(runs_table(runs, params), raw / "runs.csv")
        write_csv(summary, truth / "runs.csv")
        write_csv(pd.DataFrame(stills), truth / "contact.csv")
    return summary
