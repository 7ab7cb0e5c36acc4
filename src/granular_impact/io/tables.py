"""CSV tables read by the stages and the command line, checked before use: a missing, unreadable
or oversized file, a missing or repeated column or a bad number stops with one message that
names the file (and the run or row, and the column). Names (``TEXT_COLUMNS``) are read as text,
whatever they look like."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pandas as pd

#: Largest CSV read (bytes): a track of the longest record accepted (``photron.MAX_FRAMES``,
#: 2 million frames) takes about 120 MB at 60 bytes a row; pandas needs a few times the file.
MAX_TABLE_BYTES = 256 * 2**20
#: Columns read as typed wherever they appear: run ids and names such as '007', '1e3' or 'NA'
#: are names; read as numbers or gaps they would become 7, 1000.0 or NaN and match no file.
TEXT_COLUMNS = ("run", "target", "series")


def read_table(
    path: str | Path, columns: Sequence[str], error: type[Exception], what: str
) -> pd.DataFrame:
    """The CSV table at ``path`` with at least ``columns``, each named once, and
    ``TEXT_COLUMNS`` as the strings typed (an empty cell: ''); any problem raises ``error`` with
    a message naming the file and calling the table ``what`` (e.g. "track")."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    size = path.stat().st_size
    if size > MAX_TABLE_BYTES:
        raise error(
            f"{path}: {size} bytes is larger than any {what} this pipeline writes "
            f"(at most {MAX_TABLE_BYTES} bytes)"
        )
    header = _parsed(path, error, what, header=None, nrows=1, dtype=str, keep_default_na=False)
    # pandas renames a repeated column ('z_cm.1') and the first would be used unseen; unnamed
    # columns ('') are never asked for.
    names = [name for name in header.iloc[0] if name]
    repeated = next((name for name in names if names.count(name) > 1), None)
    if repeated is not None:
        raise error(f"{path}: column {repeated!r} appears more than once")
    table = _parsed(path, error, what, dtype=dict.fromkeys(TEXT_COLUMNS, str))
    text = [c for c in TEXT_COLUMNS if c in table.columns]
    if text:  # a second pass: pandas' missing-value words apply to a whole table or none
        typed = _parsed(path, error, what, usecols=text, dtype=str, keep_default_na=False)
        table[text] = typed[text]  # usecols keeps the file's order
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise error(f"{path}: missing column(s) {', '.join(map(str, missing))}")
    return table


def _parsed(path: Path, error: type[Exception], what: str, **options: object) -> pd.DataFrame:
    """``pandas.read_csv(path, **options)``; a parser, empty-file or decoding error raises
    ``error`` naming the file."""
    try:
        return pd.read_csv(path, **options)
    except (ValueError, OverflowError) as err:
        reason = " ".join(str(err).split())[:200]
        raise error(f"{path}: not a readable CSV {what} ({reason})") from None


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
