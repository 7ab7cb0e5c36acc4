"""Writing outputs so that a reader never sees half of one.

Files are written under a temporary name and renamed into place; a stage's output directory is
built beside its final name and swapped in only when complete. An interrupted stage therefore
leaves either the previous complete output or nothing.
"""

from __future__ import annotations

import contextlib
import os
import shutil
from collections.abc import Iterator
from pathlib import Path

import pandas as pd


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary sibling of ``path``; rename it to ``path`` if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.partial")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_csv(frame: pd.DataFrame, path: str | Path, float_format: str = "%.10g") -> None:
    """Deterministic CSV (fixed float format, no index), written atomically."""
    with atomic_path(path) as tmp:
        frame.to_csv(tmp, index=False, float_format=float_format, lineterminator="\n")


@contextlib.contextmanager
def staged_directory(path: str | Path) -> Iterator[Path]:
    """Yield an empty staging directory that replaces ``path`` when the block succeeds."""
    path = Path(path)
    stage = path.with_name(f".{path.name}.partial")
    shutil.rmtree(stage, ignore_errors=True)
    stage.mkdir(parents=True)
    try:
        yield stage
        shutil.rmtree(path, ignore_errors=True)
        os.replace(stage, path)
    finally:
        shutil.rmtree(stage, ignore_errors=True)
