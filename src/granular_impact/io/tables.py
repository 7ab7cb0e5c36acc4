"""CSV tables read by the stages and the command line, checked before use: a missing, unreadable
or oversized file, a missing column or a bad number stops with one message that names the file
(and the run or row, and the column)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

#: Largest CSV read (bytes): a track of the longest record accepted (``photron.MAX_FRAMES``,
#: 2 million frames) takes about 120 MB at 60 bytes a row; pandas needs a few times the file.
MAX_TABLE_BYTES = 256 * 2**20


def read_table(
    path: str | Path, columns: Sequence[str], error: type[Exception], what: str
) -> pd.DataFrame:
    """The CSV table at ``path`` with at least ``columns``; any problem raises ``error`` with a
    message naming the file and calling the table ``what`` (e.g. "track")."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    size = path.stat().st_size
    if size > MAX_TABLE_BYTES:
        raise error(
            f"{path}: {size} bytes is larger than any {what} this pipeline writes "
            f"(at most {MAX_TABLE_BYTES} bytes)"
        )
    try:
        table = pd.read_csv(path)
    except (ValueError, OverflowError) as err:  # pandas' parser, empty and decoding errors
        reason = " ".join(str(err).split())[:200]
        raise error(f"{path}: not a readable CSV {what} ({reason})") from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise error(f"{path}: missing column(s) {', '.join(map(str, missing))}")
    return table


def check_numbers(
    path: Path,
    table: pd.DataFrame,
    column: str,
    rule: str,
    error: type[Exception],
    maximum: float | None = None,
) -> np.ndarray:
    """``column`` as floats, every value a finite number that obeys ``rule`` ('>' or '>=' 0, or
    'finite') and is at most ``maximum``; otherwise ``error`` names the file, the run (or row),
    the column and the value."""
    values = pd.to_numeric(table[column], errors="coerce").to_numpy(dtype=float)
    ok = obeys(values, rule, maximum)
    if not ok.all():
        row = int(np.argmin(ok))
        cell = table[column].iloc[row]
        found = "empty" if pd.isna(cell) else f"= {str(cell)[:40]!r}"
        where = f"run {table['run'].iloc[row]!r}" if "run" in table else f"row {row + 1}"
        raise error(f"{path}: {where} has {column} {found}; it must be {wanted(rule, maximum)}")
    return values


def obeys(values: np.ndarray, rule: str, maximum: float | None = None) -> np.ndarray:
    """Which ``values`` are finite, obey ``rule`` ('>' 0, '>=' 0 or just 'finite') and are at
    most ``maximum``."""
    ok = np.isfinite(values)
    if rule != "finite":
        ok &= (values > 0) if rule == ">" else (values >= 0)
    if maximum is not None:
        ok &= values <= maximum
    return ok


def wanted(rule: str, maximum: float | None = None) -> str:
    """``rule`` (and ``maximum``) in words, for messages."""
    words = "a finite number" + ("" if rule == "finite" else f" {rule} 0")
    return words + ("" if maximum is None else f" and <= {maximum:g}")
