"""CSV tables read by the stages and the command line, checked before use: a missing or
unreadable file, or a missing column, stops with one message that names the file."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import pandas as pd


def read_table(
    path: str | Path, columns: Sequence[str], error: type[Exception], what: str
) -> pd.DataFrame:
    """The CSV table at ``path`` with at least ``columns``; any problem raises ``error`` with a
    message naming the file and calling the table ``what`` (e.g. "track")."""
    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: no such {what}")
    try:
        table = pd.read_csv(path)
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError) as err:
        raise error(f"{path}: not a readable CSV {what} ({err})") from None
    missing = [c for c in columns if c not in table.columns]
    if missing:
        raise error(f"{path}: missing column(s) {', '.join(missing)}")
    return table
