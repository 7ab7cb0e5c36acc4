"""The analysis replayed on simulated drops, without rendering or tracking video.

A campaign's drops are integrated as the synthesis integrates them (same seed, same runs: the
same trajectories), and each track is what the tracker reports of a video: the band's true
position, with the camera's shake, plus the tracker's error, white noise per frame and an offset
between a run and its contact still (the bed's level from drop to drop is in the trajectory's
realisation already). Kinematics, drag and collapse then run as in the pipeline. This is what
makes ensembles of campaigns and alternative beds affordable; the tests show on the small
campaign that it gives the full chain's numbers within their errors.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import pandas as pd

from granular_impact.analysis.config import CollapseConfig, DragConfig, SmoothingConfig
from granular_impact.analysis.drag import DragError, group_drag
from granular_impact.analysis.kinematics import track_kinematics
from granular_impact.experiment import scene as lab
from granular_impact.experiment.campaign import Run, plan, runs_table
from granular_impact.experiment.config import Experiment
from granular_impact.experiment.forces import Trajectory
from granular_impact.experiment.synthesis import (
    Realisation,
    drop_extent,
    frame_times,
    integrated,
    plan_framings,
    run_streams,
)
from granular_impact.stages.collapse import campaign_collapse

#: One run's scatter and integrated drop, as ``synthesis.integrated`` gives them.
Drop = tuple[Realisation, Trajectory]


@dataclass(frozen=True)
class TrackerError:
    """What the tracker adds to the band's position (px): white noise in every frame, and one
    offset per run between its track and the contact still that fixes z = 0."""

    noise_px: float
    offset_px: float


@dataclass(frozen=True)
class Analysis:
    """The lab's sections the replay runs the analysis with."""

    smoothing: SmoothingConfig
    drag: DragConfig
    collapse: CollapseConfig
    g: float


@dataclass(frozen=True)
class Replay:
    """One replayed campaign: its runs table, every run's events, the drag curves and the
    collapse stage's metrics, fits and tip tables."""

    runs: pd.DataFrame
    events: pd.DataFrame
    curves: dict[tuple[str, float, float], pd.DataFrame]
    metrics: dict
    fits: pd.DataFrame
    tips: pd.DataFrame


def replay_track(
    params: Experiment, run: Run, record_s: float, error: TrackerError, drop: Drop
) -> tuple[np.ndarray, np.ndarray, float]:
    """The track the tracker would give of ``run``'s video, recorded ``record_s`` after its
    trigger: frame times after the trigger (s), the band's position (m, down positive, z = 0 at
    the contact still) and the still's measured contact (cm). ``drop``: the run's
    ``integrated`` drop."""
    cam = params.camera
    real, trajectory = drop
    times = frame_times(params, real, trajectory, record_s)
    # Streams of their own: the run's camera stream draws the video's noise.
    rng = run_streams(params.synthesize.seed, f"replay {run.run_id}")[0]
    shake_phase = float(rng.uniform(0.0, 2.0 * np.pi))
    band_px = (
        (trajectory.position(times) * 100.0 + real.surface_cm) / cam.cm_per_px
        + lab.shake_px(times, params.scene, shake_phase)
        + error.offset_px * rng.standard_normal()
        + error.noise_px * rng.standard_normal(times.size)
    )
    before = int(round(cam.pretrigger_s * cam.frame_rate_hz))
    t_track = (np.arange(times.size) - before) / cam.frame_rate_hz
    return t_track, band_px * cam.cm_per_px / 100.0, 0.0


def replay_run(
    run: Run,
    params: Experiment,
    record_s: float,
    error: TrackerError,
    analysis: Analysis,
    drop: Drop,
) -> tuple:
    """Kinematics of one replayed run (its ``integrated`` drop): (run id, kinematics table,
    events)."""
    t, z, contact_cm = replay_track(params, run, record_s, error, drop)
    frame, summary = track_kinematics(
        t,
        z,
        np.zeros(t.size, dtype=bool),
        run.intruder.mass_kg,
        run.intruder.slope,
        analysis.smoothing,
        analysis.g,
        contact_cm,
        f"replayed run {run.run_id}",
    )
    return run.run_id, frame, summary


def replay_campaign(params: Experiment, error: TrackerError, analysis: Analysis) -> Replay:
    """The selected campaign of ``params`` (its seed and bed) replayed through the analysis, in
    this process (an ensemble spreads its campaigns over processes)."""
    runs = plan(params)
    table = runs_table(runs, params)
    # Each drop is integrated once: for the operator's record lengths, one per framing, as the
    # synthesis plans them, and for its track.
    drops = [integrated(params, run) for run in runs]
    extents = [drop_extent(run, params, *d) for run, d in zip(runs, drops, strict=True)]
    framings = plan_framings(params, extents, runs)
    done = [
        replay_run(run, params, framings[run.framing].record_s, error, analysis, d)
        for run, d in zip(runs, drops, strict=True)
    ]
    kinematics = {run_id: frame for run_id, frame, _ in done}
    events = pd.DataFrame([{"run": run_id, **summary} for run_id, _, summary in done])
    curves = {}
    indexed = events.set_index("run")
    for (target, slope, width), group in table.groupby(["target", "slope", "width_cm"]):
        if len(group) < 2:
            continue
        try:
            curve, _ = group_drag(
                [kinematics[r] for r in group["run"]],
                indexed.loc[group["run"]],
                float(group["mass_kg"].iloc[0]),
                analysis.drag,
            )
        except DragError:  # e.g. repeats at one height only: no pair, as in the drag stage
            continue
        curves[target, slope, width] = curve
    metrics, fits, tips = campaign_collapse(table, events, curves, analysis.collapse, analysis.g)
    return Replay(table, events, curves, metrics, fits, tips)


def with_seed_and_bed(params: Experiment, seed: int, bed: str) -> Experiment:
    """``params`` whose synthesis uses another master seed and bed (one campaign of an
    ensemble)."""
    synthesize = dataclasses.replace(params.synthesize, seed=seed, bed=bed)
    return dataclasses.replace(params, synthesize=synthesize)
