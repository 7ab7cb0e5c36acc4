"""Writing outputs so that a reader never sees half of one, and no input is ever destroyed.

Files are written under a fresh temporary name (``tempfile``, in the target's directory, so no
planted file or symlink can be written through) and renamed into place; an output that is the
same file as one of the inputs is refused first. A stage's output folder is built beside its
final name and swapped in only when complete, and only over a folder the pipeline wrote itself
(it carries ``MARKER``) while holding a lock that refuses a second writer. An interrupted stage
therefore leaves either the previous complete output or nothing, and never replaces a folder of
someone else's files.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import shutil
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The file that marks a folder as written by the pipeline (it may then be replaced whole).
MARKER = ".granular-impact-output"
_MARKER_TEXT = "written by granular-impact: this folder is replaced whole when its stage runs\n"


class OutputError(ValueError):
    """An output that cannot be written without harming an input or a folder the pipeline does
    not own; the message names the paths."""


def check_outputs(outputs: Iterable[str | Path], inputs: Iterable[str | Path]) -> None:
    """Refuse outputs that are the same file as an input or as each other, or a folder."""
    inputs = [Path(p) for p in inputs]
    seen: list[Path] = []
    for output in map(Path, outputs):
        if output.is_dir():
            raise OutputError(f"{output}: is a folder, expected an output file name")
        for other in (*inputs, *seen):
            if _same_file(output, other):
                raise OutputError(f"{output}: output would overwrite {other}")
        seen.append(output)


def _same_file(a: Path, b: Path) -> bool:
    if a.exists() and b.exists():
        return os.path.samefile(a, b)
    return a.resolve() == b.resolve()


def _read_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# Read once, at import: setting the umask to read it is not thread-safe.
_UMASK = _read_umask()


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary sibling of ``path``; rename it to ``path`` if the block succeeds."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder, expected an output file name")
    fd, name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        # mkstemp makes the file private (0600); an output gets the permissions of any new file.
        os.chmod(tmp, 0o666 & ~_UMASK)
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
def staged_directory(path: str | Path, inputs: Iterable[str | Path] = ()) -> Iterator[Path]:
    """Yield an empty staging folder that replaces ``path`` when the block succeeds.

    Refused before any work: ``path`` overlapping an input folder (equal, inside or around it),
    ``path`` a file or a non-empty folder without ``MARKER``, or another writer holding the
    lock. Staging folders left by an interrupted writer (they carry the marker) are removed.
    """
    path = Path(os.path.abspath(path))  # '.' and '..' have no name to stage beside
    if not path.name:
        raise OutputError(f"{path}: the root folder cannot be an output folder")
    path.parent.mkdir(parents=True, exist_ok=True)
    with _lock(path):
        _check_folder(path, [Path(p) for p in inputs])
        for stale in path.parent.glob(f".{path.name}.*.partial"):
            if (stale / MARKER).is_file():
                shutil.rmtree(stale)
        stage = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent))
        os.chmod(stage, 0o777 & ~_UMASK)  # mkdtemp's folder is private; outputs are not
        (stage / MARKER).write_text(_MARKER_TEXT)
        try:
            yield stage
            _publish(stage, path)
        finally:
            shutil.rmtree(stage, ignore_errors=True)


def _check_folder(path: Path, inputs: list[Path]) -> None:
    """Refuse an output folder that would replace an input or a folder the pipeline did not
    write."""
    target = path.resolve()
    for folder in inputs:
        source = folder.resolve()
        if target == source or source.is_relative_to(target) or target.is_relative_to(source):
            raise OutputError(f"{path}: output folder overlaps the input {folder}")
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is a file, expected an output folder")
    if path.is_dir() and any(path.iterdir()) and not (path / MARKER).is_file():
        raise OutputError(
            f"{path}: not empty and not written by granular-impact (no {MARKER}); refusing to "
            "replace it: remove it or choose another folder"
        )


@contextlib.contextmanager
def _lock(path: Path) -> Iterator[None]:
    """Hold ``.<name>.lock`` beside ``path``; refuse if another writer holds it."""
    lock = path.with_name(f".{path.name}.lock")
    fd = os.open(lock, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputError(f"{path}: another process is writing this folder") from None
        # The holder before us may have removed the file after we opened it: then ours is stale.
        if not lock.exists() or os.stat(lock).st_ino != os.fstat(fd).st_ino:
            raise OutputError(f"{path}: another process is writing this folder")
        try:
            yield
        finally:
            lock.unlink(missing_ok=True)
    finally:
        os.close(fd)


def _publish(stage: Path, path: Path) -> None:
    """Swap the complete ``stage`` in for ``path``; the old folder is removed only afterwards."""
    if not path.exists():
        os.replace(stage, path)
        return
    old = Path(tempfile.mkdtemp(prefix=f".{path.name}.", suffix=".partial", dir=path.parent))
    # Marked before the old output moves in: a writer killed at any point leaves either an
    # empty folder or one the next writer recognises and removes.
    (old / MARKER).write_text(_MARKER_TEXT)
    os.replace(path, old / path.name)
    os.replace(stage, path)
    shutil.rmtree(old)
