"""Which data a figure shows: runs joined with their events, the runs of one intruder in one
target, the drag stage's curve of a group, and curves averaged over runs.

Every table a figure reads goes through ``runs_table`` (``io.runs.read_runs``) or
``stage_table`` (``io.tables.read_table``): run ids and targets stay the text typed ('007'
names ``007.csv``, not ``7.csv``), and a missing file or column stops with a message naming the
file."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.io.runs import group_label, read_runs
from granular_impact.io.tables import read_table

#: What ``group_runs`` reads of runs.csv besides ``run``.
RUN_COLUMNS = ("target", "slope", "width_cm", "release_height_cm")
#: What the figures read of the kinematics summary (``events``).
EVENT_COLUMNS = ("t_impact_s", "K_i_J", "t_stop_s", "z_stop_cm", "stopped")
#: What the figures draw of a drag stage's table (``drag_curve``).
CURVE_COLUMNS = ("z_cm", "int_h_kg", "int_h_band_kg")


def runs_table(raw_dir: str | Path, columns: tuple[str, ...] = ()) -> pd.DataFrame:
    """``runs.csv`` of ``raw_dir`` with ``RUN_COLUMNS`` and ``columns``, checked as every stage
    checks it (``io.runs.read_runs``, ``RunsError``)."""
    return read_runs(Path(raw_dir) / "runs.csv", (*RUN_COLUMNS, *columns))


def stage_table(path: str | Path, columns: tuple[str, ...], what: str) -> pd.DataFrame:
    """The stage output at ``path`` with ``columns`` (``io.tables.read_table``: names as
    text); a missing or unreadable file or column raises ValueError calling it ``what``."""
    return read_table(path, columns, ValueError, what)


def mean_and_std(
    tables: list[pd.DataFrame], x: str, columns: list[str], step: float
) -> pd.DataFrame:
    """Mean and standard deviation of ``columns`` over runs, on a common grid of ``x``."""
    lo = max(table[x].iloc[0] for table in tables)
    hi = min(table[x].iloc[-1] for table in tables)
    grid = np.arange(lo, hi, step)
    out = {x: grid}
    for column in columns:
        values = np.array([np.interp(grid, t[x], t[column]) for t in tables])
        out[column] = values.mean(axis=0)
        out[f"{column}_std"] = values.std(axis=0, ddof=1) if len(tables) > 1 else 0.0 * grid
    return pd.DataFrame(out)


def events(raw_dir: str | Path, kin_dir: str | Path, columns: tuple[str, ...] = ()) -> pd.DataFrame:
    """runs.csv (with ``columns``, see ``runs_table``) joined with the kinematics summary: one
    row per run with K_i, t_stop, z_stop."""
    runs = runs_table(raw_dir, columns)
    summary = Path(kin_dir) / "summary.csv"
    return runs.merge(stage_table(summary, ("run", *EVENT_COLUMNS), "kinematics summary"), on="run")


def group_runs(
    table: pd.DataFrame,
    target: str | None = None,
    slope: float | None = None,
    width_cm: float | None = None,
) -> pd.DataFrame:
    """The rows matching the given target, slope and width (None: any), sorted by slope, width
    and release height; an empty selection is refused with what was asked for."""
    keep = np.ones(len(table), dtype=bool)
    if target is not None:
        keep &= (table["target"] == target).to_numpy()
    if slope is not None:
        keep &= np.isclose(table["slope"], slope)
    if width_cm is not None:
        keep &= np.isclose(table["width_cm"], width_cm)
    if not keep.any():
        asked = ", ".join(
            f"{name} = {value:g}" if isinstance(value, float) else f"{name} = {value}"
            for name, value in (("target", target), ("s", slope), ("w (cm)", width_cm))
            if value is not None
        )
        raise ValueError(f"no runs with {asked} in runs.csv")
    return table[keep].sort_values(["target", "slope", "width_cm", "release_height_cm", "run"])


def drag_curve(
    drag_dir: str | Path, target: str, slope: float, width_cm: float, pairs: bool = False
) -> Path:
    """The drag stage's table of one intruder in one target (``pairs``: its pair table);
    refused if the stage wrote none."""
    folder = Path(drag_dir) / "pairs" if pairs else Path(drag_dir)
    path = folder / f"{group_label(target, slope, width_cm)}.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path}: the drag stage wrote no table for this intruder")
    return path


def repeated_runs(runs: pd.DataFrame) -> pd.DataFrame:
    """The runs of the repeatability series (one intruder, one height, several drops)."""
    chosen = runs[runs["series"].str.split("+").apply(lambda s: "repeatability" in s)]
    if len(chosen) < 2:
        raise ValueError("the repeatability series is needed: fewer than two runs in runs.csv")
    return chosen


def group_scatter(table: pd.DataFrame, columns: list[str]) -> dict[str, dict[str, float]]:
    """Each group's own relative scatter of ``columns`` (the error bar of one run's value as a
    fraction of it), keyed by group label: the root mean square, over the heights from which the
    group's intruder was dropped more than once, of the relative standard deviation there. A
    group without repeated drops gets NaN (no bar), never another group's scatter."""
    out = {}
    for (target, slope, width), rows in table.groupby(["target", "slope", "width_cm"]):
        repeated = rows.groupby("release_height_cm").filter(lambda h: len(h) > 1)
        by_height = repeated.groupby("release_height_cm")[columns]
        relative = by_height.std(ddof=1) / by_height.mean()
        out[group_label(target, slope, width)] = {
            c: float(np.sqrt(np.mean(relative[c] ** 2))) if len(relative) else float("nan")
            for c in columns
        }
    return out
