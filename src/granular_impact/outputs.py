"""Writing outputs so that a reader never sees half of one.

Files are written under a temporary name and renamed into place; a stage's output directory is
built beside its final name and swapped in only when complete. An interrupted stage therefore
leaves either the previous complete output or nothing.
"""

from __future__ import annotations

import contextlib
import json
import math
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


def write_metrics(metrics: dict, path: str | Path) -> None:
    """Metrics as sorted JSON, written atomically; a number that cannot be given (NaN) is null."""
    text = json.dumps(_finite_or_null(metrics), indent=2, sort_keys=True, default=float)
    with atomic_path(path) as tmp:
        tmp.write_text(text + "\n")


def _finite_or_null(value: object) -> object:
    # NaN is not JSON: strict readers (jq, browsers) refuse the whole file over one of them.
    if isinstance(value, dict):
        return {k: _finite_or_null(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite_or_null(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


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
