"""Error of the analysis chain against the truth as its knobs vary (a reader of ``truth/``).

The recorded tracks of a few intruder-target groups go through the project's own kinematics
and pair analysis again with (a) other Gaussian widths, (b) every n-th frame only (a slower
camera) and (c) fewer runs per group; each time the recovered int h dz, t_stop and a(t) are
scored against what the synthesis kept.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.config import DragConfig, SmoothingConfig
from granular_impact.analysis.drag import DragError, group_drag
from granular_impact.analysis.kinematics import read_track, track_kinematics
from granular_impact.checks.validation import (
    CURVE_COLUMNS,
    FROM_CM,
    TRUE_STOP_COLUMNS,
    drag_errors,
    read_input,
    stop_errors,
)
from granular_impact.io.runs import read_runs
from granular_impact.stages.kinematics import read_contacts


@dataclass(frozen=True)
class Group:
    """The runs of one intruder in one target: their tracks and their truth."""

    label: str
    runs: pd.DataFrame  # rows of raw/runs.csv
    tracks: list[tuple[np.ndarray, np.ndarray, np.ndarray]]  # t (s), z (m), bridged
    truth_runs: pd.DataFrame  # rows of truth/runs.csv
    truth_frames: list[pd.DataFrame]  # truth/runs/<run>.csv
    model: pd.DataFrame  # truth/models/<label>.csv


@dataclass(frozen=True)
class ChainResult:
    """One pass of the chain over a group: per-run kinematics, events and the errors."""

    kinematics: list[pd.DataFrame]
    events: pd.DataFrame
    a_errors: list[float]  # per run, relative RMS of a(t)
    errors: dict[str, float]


#: What the chain reads of runs.csv besides ``run``.
RUN_COLUMNS = ("target", "slope", "width_cm", "mass_kg", "cm_per_px", "frame_rate_hz")


def load_group(
    raw_dir: Path, tracks_dir: Path, truth_dir: Path, label: str, smoothing: SmoothingConfig
) -> Group:
    """Read what the chain and its scoring need for group ``label`` (``<target>_s<s>_w<w>``),
    its tracks as ``smoothing`` lets the kinematics read them (gaps bridged, continuity)."""
    runs = read_runs(raw_dir / "runs.csv", RUN_COLUMNS)
    labels = runs.apply(lambda r: f"{r.target}_s{r.slope:g}_w{r.width_cm:g}", axis=1)
    rows = runs[labels == label]
    if len(rows) < 2:
        raise ValueError(
            f"numerics.groups: {label!r} has {len(rows)} run(s) in {raw_dir / 'runs.csv'}; "
            f"at least 2 are needed (groups: {', '.join(sorted(set(labels)))})"
        )
    truth = read_input(truth_dir / "runs.csv", TRUE_STOP_COLUMNS, "true runs table")
    truth = truth.set_index("run")
    contacts = read_contacts(tracks_dir / "summary.csv", rows["run"])
    rows = rows.assign(contact_row_px=rows["run"].map(contacts))
    tracks = [
        read_track(
            tracks_dir / f"{run}.csv", smoothing.max_gap_frames, smoothing.resume_tolerance_cm
        )
        for run in rows["run"]
    ]
    return Group(
        label,
        rows.reset_index(drop=True),
        tracks,
        truth.loc[rows["run"]].reset_index(),
        [
            _truth_at(truth_dir / "runs" / f"{run}.csv", tracks_dir / f"{run}.csv", track[0])
            for run, track in zip(rows["run"], tracks, strict=True)
        ],
        read_input(truth_dir / "models" / f"{label}.csv", CURVE_COLUMNS, "model"),
    )


def _truth_at(truth_path: Path, track_path: Path, t: np.ndarray) -> pd.DataFrame:
    """The true frames the chain kept (a track's flagged ends are cut off), row for row."""
    track = read_input(track_path, ("frame", "t_s"), "track")[["frame", "t_s"]]
    rate = 1.0 / float(np.median(np.diff(track["t_s"])))
    frames = track["frame"].iloc[0] + np.rint((t - track["t_s"].iloc[0]) * rate).astype(int)
    truth = read_input(truth_path, ("frame", "t_s", "a_m_s2"), "true track")
    return truth.set_index("frame").loc[frames].reset_index()


def acceleration_error(recovered: pd.DataFrame, truth: pd.DataFrame, t_stop: float) -> float:
    """RMS of a_recovered - a_true over the penetration, relative to the RMS of a_true.

    The frames are the same rows in both tables (the chain keeps every frame it reads).
    """
    moving = ((truth["t_s"] > 0.0) & (truth["t_s"] < t_stop)).to_numpy()
    a_true = truth["a_m_s2"].to_numpy()[moving]
    diff = recovered["a_m_s2"].to_numpy()[moving] - a_true
    return float(np.sqrt(np.mean(diff**2) / np.mean(a_true**2)))


def analyse(
    group: Group,
    smoothing: SmoothingConfig,
    drag: DragConfig,
    g: float,
    step: int = 1,
) -> ChainResult:
    """Kinematics and pair analysis of the group's runs (every ``step``-th frame), scored."""
    kinematics, rows, a_errors = [], [], []
    for i, row in enumerate(group.runs.itertuples()):
        t, z, bridged = (x[::step] for x in group.tracks[i])
        contact = row.contact_row_px * row.cm_per_px if np.isfinite(row.contact_row_px) else None
        frame, summary = track_kinematics(
            t, z, bridged, row.mass_kg, row.slope, smoothing, g, contact, row.run
        )
        truth = group.truth_frames[i].iloc[::step]
        a_errors.append(acceleration_error(frame, truth, group.truth_runs["t_stop_s"].iloc[i]))
        kinematics.append(frame)
        rows.append({"run": row.run, **summary})
    events = pd.DataFrame(rows)
    return ChainResult(
        kinematics, events, a_errors, score(group, kinematics, events, drag, a_errors)
    )


def score(
    group: Group,
    kinematics: list[pd.DataFrame],
    events: pd.DataFrame,
    drag: DragConfig,
    a_errors: list[float],
    subset: np.ndarray | None = None,
) -> dict[str, float]:
    """Errors of int h dz (largest relative, from FROM_CM), t_stop (RMS, camera frames) and
    a(t) (RMS relative) of the runs in ``subset`` (all by default)."""
    pick = np.arange(len(kinematics)) if subset is None else np.sort(subset)
    mass = float(group.runs["mass_kg"].iloc[0])
    chosen = events.iloc[pick].reset_index(drop=True)
    try:
        table, stats = group_drag([kinematics[i] for i in pick], chosen, mass, drag)
        int_h = drag_errors(table, group.model, FROM_CM)["max_rel_error"]
    except DragError:
        int_h, stats = float("nan"), {"pairs_used": 0}
    stops = stop_errors(chosen, group.truth_runs, float(group.runs["frame_rate_hz"].iloc[0]))
    return {
        "int_h_max_rel_error": float(int_h),
        "t_stop_rms_frames": float(np.sqrt(np.mean(stops["t_stop_error_frames"] ** 2))),
        "a_rms_rel_error": float(np.sqrt(np.mean(np.square(np.asarray(a_errors)[pick])))),
        "pairs_used": int(stats["pairs_used"]),
    }


def width_sweep(
    groups: list[Group],
    widths: list[float],
    smoothing: SmoothingConfig,
    drag: DragConfig,
    g: float,
) -> pd.DataFrame:
    """(a) the errors of every group at every smoothing.width_fraction of ``widths``."""
    rows = []
    for group in groups:
        for width in widths:
            config = dataclasses.replace(smoothing, width_fraction=width)
            errors = analyse(group, config, drag, g).errors
            rows.append({"group": group.label, "width_fraction": width, **errors})
    return pd.DataFrame(rows)


def optimum(sweep: pd.DataFrame, column: str) -> float:
    """The width that minimises the mean over groups of ``column``."""
    mean = sweep.groupby("width_fraction")[column].mean()
    return float(mean.idxmin())


def decimation_sweep(
    groups: list[Group],
    steps: list[int],
    smoothing: SmoothingConfig,
    drag: DragConfig,
    g: float,
) -> pd.DataFrame:
    """(b) the errors when only every n-th frame is kept (frame rate / n).

    ``smoothing.width_fraction`` is a fraction of the record, so the Gaussian spans the same
    time at every frame rate; ``fit_frames`` counts frames and so spans n times longer.
    """
    rows = []
    for group in groups:
        rate = float(group.runs["frame_rate_hz"].iloc[0])
        for step in steps:
            errors = analyse(group, smoothing, drag, g, step=step).errors
            rows.append({"group": group.label, "frame_rate_hz": rate / step, **errors})
    return pd.DataFrame(rows)


def runs_sweep(
    groups: list[Group],
    smoothing: SmoothingConfig,
    drag: DragConfig,
    g: float,
    subsets: int,
    seed: int,
) -> pd.DataFrame:
    """(c) the errors with n = 2 ... all runs per group, ``subsets`` random draws of each n."""
    rng = np.random.default_rng(seed)
    rows = []
    for group in groups:
        full = analyse(group, smoothing, drag, g)
        total = len(full.kinematics)
        for n in range(2, total + 1):
            draws = 1 if n == total else subsets
            for draw in range(draws):
                subset = rng.choice(total, size=n, replace=False)
                errors = score(group, full.kinematics, full.events, drag, full.a_errors, subset)
                rows.append({"group": group.label, "runs": n, "draw": draw, **errors})
    return pd.DataFrame(rows)
