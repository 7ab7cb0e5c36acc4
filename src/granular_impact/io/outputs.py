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
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from matplotlib.figure import Figure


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


def write_text(text: str, path: str | Path) -> None:
    """``text`` written atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_metrics(metrics: dict, path: str | Path, significant_digits: int | None = None) -> None:
    """Metrics as sorted JSON, written atomically; a number that cannot be given (NaN) is null.

    ``significant_digits`` rounds every float, so that last-bit differences between machines
    cannot change the file (the numerics report's sums over many integrations need it).
    """
    text = json.dumps(_json_ready(metrics, significant_digits), indent=2, sort_keys=True)
    write_text(text + "\n", path)


def _json_ready(value: object, digits: int | None) -> object:
    """Plain Python numbers, NaN as None: NaN is not JSON, and strict readers (jq, browsers)
    refuse the whole file over one of them."""
    if isinstance(value, dict):
        return {str(k): _json_ready(v, digits) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(v, digits) for v in value]
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        if not math.isfinite(value):
            return None
        return float(value) if digits is None else float(f"{float(value):.{digits}g}")
    return value


def write_pdf(fig: Figure, path: str | Path, metadata: dict, **savefig: object) -> None:
    """A matplotlib figure as a PDF, written atomically; ``metadata`` must blank the dates and
    versions (``CreationDate``, ``Producer``) for the bytes to be reproducible.

    The figure then leaves pyplot's list of open figures, so that a notebook shows it once, as
    the value of its last line, rather than a second time when the cell ends."""
    import matplotlib.pyplot as plt  # only the writers of figures pay for pyplot

    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="pdf", metadata=metadata, **savefig)
    plt.close(fig)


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
