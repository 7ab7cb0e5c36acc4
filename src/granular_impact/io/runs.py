"""``runs.csv``, the table of drops in a raw folder, read and checked for what a stage needs.

A lab writes this table by hand, so every stage reads it through here: a missing column, a
duplicate or unsafe run id, or a bad number stops with one message naming the file, the run
and the column, before any work.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.io.tables import read_table

#: Numeric columns that must be > 0, and those that must be >= 0.
POSITIVE = ("cm_per_px", "mass_kg", "width_cm", "grain_density_g_cm3", "frame_rate_hz")
NON_NEGATIVE = ("slope",)
#: Run ids name output files: no separators, no leading dot.
_RUN_ID = re.compile(r"[A-Za-z0-9_+-][A-Za-z0-9_.+-]*")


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
        ``slope`` >= 0, ...) are checked.

    Returns
    -------
    pandas.DataFrame
        The table as read.

    Raises
    ------
    RunsError
        A missing file or column, a repeated or unsafe run id, or a bad number; the message
        names the file, the run and the column.
    """
    path = Path(path)
    runs = read_table(path, ("run", *columns), RunsError, "runs table")
    _check_ids(path, runs["run"])
    for column in columns:
        if column in POSITIVE or column in NON_NEGATIVE:
            _check_numbers(path, runs, column, ">" if column in POSITIVE else ">=")
    return runs


def _check_ids(path: Path, ids: pd.Series) -> None:
    bad = [str(r) for r in ids if not (isinstance(r, str) and _RUN_ID.fullmatch(r))]
    if bad:
        raise RunsError(
            f"{path}: run id {bad[0]!r} is not usable as a file name "
            "(letters, digits and _ . + - only, not starting with '.')"
        )
    duplicated = ids[ids.duplicated()]
    if len(duplicated):
        raise RunsError(f"{path}: run {duplicated.iloc[0]!r} appears more than once")


def _check_numbers(path: Path, runs: pd.DataFrame, column: str, rule: str) -> None:
    """Every value of ``column`` a finite number, and ``rule`` 0 ('>', '>=') unless 'finite'."""
    values = pd.to_numeric(runs[column], errors="coerce").to_numpy(dtype=float)
    ok = _obeys(values, rule)
    if not ok.all():
        row = int(np.argmin(ok))
        cell = runs[column].iloc[row]
        found = "empty" if pd.isna(cell) else f"= {str(cell)!r}"
        raise RunsError(
            f"{path}: run {runs['run'].iloc[row]!r} has {column} {found}; it must be "
            f"{_wanted(rule)}"
        )


def check_value(column: str, value: float, key: str) -> float:
    """``value`` checked as the runs table checks ``column``; the message names ``key`` (a
    command-line option that stands for the column)."""
    rule = ">" if column in POSITIVE else ">=" if column in NON_NEGATIVE else "finite"
    number = float(value)
    if not _obeys(np.array([number]), rule)[0]:
        raise RunsError(f"{key} = {value!r} is out of range; it must be {_wanted(rule)}")
    return number


def _obeys(values: np.ndarray, rule: str) -> np.ndarray:
    ok = np.isfinite(values)
    if rule != "finite":
        ok &= (values > 0) if rule == ">" else (values >= 0)
    return ok


def _wanted(rule: str) -> str:
    return "a finite number" + ("" if rule == "finite" else f" {rule} 0")


def group_label(target: str, slope: float, width_cm: float) -> str:
    """The name of the runs of one intruder in one target, ``<target>_s<slope>_w<width>``: the
    drag stage's tables and the truth models are named so."""
    return f"{target}_s{slope:g}_w{width_cm:g}"
