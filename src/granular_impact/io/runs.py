"""``runs.csv``, the table of drops in a raw folder, read and checked for what a stage needs.

A lab writes this table by hand, so every stage reads it through here: a missing column, a
duplicate or unsafe run id, an unsafe name (a target names files; a spreadsheet would run a cell
starting with '=' as a formula), a bad number or a path outside the raw folder stops with one
message naming the file, the run and the column, before any work.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path, PurePosixPath

import numpy as np
import pandas as pd

from granular_impact.io.tables import check_numbers, obeys, read_table, wanted
from granular_impact.schema import MAX_FRAME_RATE, MAX_NAME, NAME_RULE, is_safe_name
from granular_impact.schema import group_label as group_label  # named here for the lab's code

#: Numeric columns that must be > 0, and those that must be >= 0.
POSITIVE = ("cm_per_px", "mass_kg", "width_cm", "grain_density_g_cm3", "frame_rate_hz")
NON_NEGATIVE = ("slope",)
#: Upper bounds: a pixel of a metre films no drop, no camera exceeds 10 million frames/s (the
#: fastest, e.g. Shimadzu's HPV-X2), and a tonne is beyond any laboratory drop; larger values
#: are typing errors.
MAXIMUM = {"cm_per_px": 100.0, "frame_rate_hz": MAX_FRAME_RATE, "mass_kg": 1000.0}
#: Columns holding a path relative to the raw folder (the last two may be left empty).
PATHS = ("video", "contact_video", "accelerometer")
#: Run ids name output files: safe names (``schema.is_safe_name``; read as text, so '007' and
#: '1e3' are ids like any other), short enough that a pair of them still makes a column name.
MAX_RUN_ID = 100
#: Columns of names, with the separator of a cell that holds several (a run's series).
NAME_COLUMNS = {"target": None, "series": "+"}


class RunsError(ValueError):
    """A runs table that cannot be used; the message names the file, the run and the column."""


def read_runs(path: str | Path, columns: Sequence[str]) -> pd.DataFrame:
    """The runs table of a raw folder, checked for what a stage needs.

    Parameters
    ----------
    path
        ``runs.csv``: one row per drop (the README lists its columns).
    columns
        The columns the caller reads besides ``run``; those with a sign rule (``cm_per_px`` > 0,
        ``slope`` >= 0, ...) or an upper bound are checked, the names (``target``, ``series``)
        must be safe names, and the paths (``video``, ``contact_video``, ``accelerometer``) must
        stay inside the raw folder.

    Returns
    -------
    pandas.DataFrame
        The table as read (``run``, ``target`` and ``series`` as text).

    Raises
    ------
    RunsError
        A missing file or column, no rows, a repeated or unsafe run id, an unsafe name, a bad
        number or a path leaving the raw folder; the message names the file, the run and the
        column.
    """
    path = Path(path)
    runs = read_table(path, ("run", *columns), RunsError, "runs table")
    if runs.empty:
        raise RunsError(f"{path}: no runs (the table has a header but no rows)")
    _check_ids(path, runs["run"])
    for column in columns:
        if column in NAME_COLUMNS:
            _check_names(path, runs, column)
        elif column in POSITIVE or column in NON_NEGATIVE:
            rule = ">" if column in POSITIVE else ">="
            check_numbers(path, runs, column, rule, RunsError, MAXIMUM.get(column))
    for column in PATHS:
        if column in runs.columns:
            _check_paths(path, runs, column)
    return runs


def _check_ids(path: Path, ids: pd.Series) -> None:
    for row, run in enumerate(ids, start=1):
        if not run:
            raise RunsError(f"{path}: row {row} has no run id")
        if not is_safe_name(run, MAX_RUN_ID):
            raise RunsError(
                f"{path}: run id {run[:40]!r} is not usable as a file name (at most "
                f"{MAX_RUN_ID} {NAME_RULE})"
            )
    duplicated = ids[ids.duplicated()]
    if len(duplicated):
        raise RunsError(f"{path}: run {duplicated.iloc[0]!r} appears more than once")


def _check_names(path: Path, runs: pd.DataFrame, column: str) -> None:
    """Every cell of ``column`` one safe name, or several joined by its separator: a target
    names the drag stage's files, and no cell may be run as a spreadsheet formula."""
    separator = NAME_COLUMNS[column]
    for run, cell in zip(runs["run"], runs[column], strict=True):
        names = cell.split(separator) if separator else [cell]
        if not all(is_safe_name(name) for name in names):
            found = f"= {cell[:60]!r}" if cell else "empty"
            several = f", several joined by {separator!r}" if separator else ""
            raise RunsError(
                f"{path}: run {run!r} has {column} {found}; it must be a name of at most "
                f"{MAX_NAME} {NAME_RULE}{several}"
            )


def _check_paths(path: Path, runs: pd.DataFrame, column: str) -> None:
    """Paths relative to the raw folder and inside it: DVC tracks only what is there."""
    optional = column != "video"
    for run, cell in zip(runs["run"], runs[column], strict=True):
        if optional and pd.isna(cell):
            continue
        text = "" if pd.isna(cell) else str(cell)
        relative = PurePosixPath(text.replace("\\", "/"))
        if not text.strip() or relative.is_absolute() or ".." in relative.parts:
            found = "empty" if not text.strip() else f"= {text[:60]!r}"
            raise RunsError(
                f"{path}: run {run!r} has {column} {found}; it must be a path inside the raw "
                "folder, relative to it (no leading '/', no '..')"
            )


def check_value(column: str, value: float, key: str) -> float:
    """``value`` checked as the runs table checks ``column``; the message names ``key`` (a
    command-line option that stands for the column)."""
    rule = ">" if column in POSITIVE else ">=" if column in NON_NEGATIVE else "finite"
    number = float(value)
    if not obeys(np.array([number]), rule, MAXIMUM.get(column))[0]:
        raise RunsError(
            f"{key} = {value!r} is out of range; it must be {wanted(rule, MAXIMUM.get(column))}"
        )
    return number
