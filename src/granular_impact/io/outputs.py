"""Writing outputs so that a reader never sees half of one, and no input is ever destroyed.

Files are written under a fresh temporary name (``tempfile``, in the target's directory, so no
planted file or symlink can be written through) and renamed into place; an output that is the
same file as one of the inputs is refused first, and so is one that exists as anything but a
regular file (a folder, ``/dev/null``, a FIFO, a socket, a symbolic link such as ``/dev/stdout``),
which the rename would replace. A stage's output folder is built beside its final name and
swapped in only when complete, and only over a folder the pipeline wrote itself (it carries
``MARKER``) while holding a lock that refuses a second writer. An interrupted stage therefore
leaves either the previous complete output or nothing, and never replaces a folder of someone
else's files.

Temporaries and locks have short names (``TEMP_PREFIX``), not the output's name and more, so
that every name a file system allows can be an output. An OS error while writing (a full disk,
a read-only folder) is an ``OutputError`` naming the output.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import math
import os
import shutil
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pandas only for the annotations: check-params writes its stamp here, fast
    import pandas as pd
    from matplotlib.figure import Figure

#: The file that marks a folder as written by the pipeline (it may then be replaced whole).
MARKER = ".granular-impact-output"
_MARKER_TEXT = "written by granular-impact: this folder is replaced whole when its stage runs\n"
#: The start of every temporary name beside an output (files, staging folders, locks): short, so
#: that an output name of the 255 bytes a file system allows still leaves room for it.
TEMP_PREFIX = ".gi-"
#: What a path that is not a regular file is, for messages (``stat``'s tests, in order).
_KINDS = (
    (stat.S_ISREG, "a file"),
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISLNK, "a symbolic link"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


class OutputError(ValueError):
    """An output that cannot be written without harming an input, a folder the pipeline does
    not own or something that is not a regular file, or that the system refused (a full disk);
    the message names the paths."""


def check_outputs(outputs: Iterable[str | Path], inputs: Iterable[str | Path]) -> None:
    """Refuse, before any work, outputs that are the same file as an input or as each other, or
    that exist as anything but a regular file (``_check_replaceable``)."""
    inputs = [Path(p) for p in inputs]
    seen: list[Path] = []
    for output in map(Path, outputs):
        for other in (*inputs, *seen):
            if _same_file(output, other):
                raise OutputError(f"{output}: output would overwrite {other}")
        _check_replaceable(output)
        seen.append(output)


def _check_replaceable(path: Path) -> None:
    """Refuse ``path`` unless it is absent or a regular file: the rename into place would replace
    a folder, a device (``/dev/null``), a FIFO, a socket or a symbolic link (``/dev/stdout``)."""
    kind = _kind(path)
    if kind not in (None, "a file"):
        raise OutputError(f"{path}: is {kind}; an output may only replace a regular file")


def _kind(path: Path) -> str | None:
    """What ``path`` itself is (a symbolic link is not followed), or None if it does not exist."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return None
    except NotADirectoryError:
        raise OutputError(f"{path}: a part of its folder is a file, not a folder") from None
    return next((name for test, name in _KINDS if test(mode)), "not a regular file")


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
def _naming(path: Path) -> Iterator[None]:
    """Turn an OSError of the block into an OutputError naming the output ``path``: a full disk
    says no file name, and a temporary's is not the one the user gave."""
    try:
        yield
    except OSError as err:
        reason = err.strerror or str(err)
        # A file elsewhere (a missing source of a copy, a parent folder) is named too.
        if err.filename and Path(os.fsdecode(err.filename)).parent != path.parent:
            reason = f"{reason}: {os.fsdecode(err.filename)}"
        raise OutputError(f"{path}: cannot be written ({reason})") from err


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a fresh temporary sibling of ``path``; rename it to ``path`` if the block succeeds.

    Refused before the block: ``path`` existing as anything but a regular file. Any OSError,
    the block's included, is an OutputError naming ``path``."""
    path = Path(path)
    with _naming(path):
        _check_replaceable(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=TEMP_PREFIX, suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
        try:
            yield tmp
            # mkstemp's file is private (0600); an output gets the permissions of any new file.
            os.chmod(tmp, 0o666 & ~_UMASK)
            _check_replaceable(path)  # again: the block may have run for minutes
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
    ``path`` anything but a folder (a file, a symbolic link...) or a non-empty folder without
    ``MARKER``, or another writer holding the lock. Staging folders left by an interrupted
    writer (they carry the marker) are removed. The folder's own OSErrors (a full disk) are
    OutputErrors naming ``path``; the block's are its own (its files name themselves).
    """
    path = Path(os.path.abspath(path))  # '.' and '..' have no name to stage beside
    if not path.name:
        raise OutputError(f"{path}: the root folder cannot be an output folder")
    with _naming(path):
        path.parent.mkdir(parents=True, exist_ok=True)
    with _lock(path):
        _check_folder(path, [Path(p) for p in inputs])
        with _naming(path):
            stage = _new_stage(path)
        try:
            yield stage
            with _naming(path):
                _publish(stage, path)
        finally:
            shutil.rmtree(stage, ignore_errors=True)


def staging_pattern(path: Path) -> str:
    """The glob pattern of the staging folders of the output folder ``path``, beside it."""
    return f"{_temp_stem(path)}.*.partial"


def _temp_stem(path: Path) -> str:
    """The start of the names of ``path``'s staging folders and lock: short for any name, and
    its own, so that a writer never takes another output's staging folder for stale."""
    return TEMP_PREFIX + hashlib.sha256(os.fsencode(path.name)).hexdigest()[:16]


def _new_stage(path: Path) -> Path:
    """A fresh, marked staging folder beside ``path``, after removing those an interrupted
    writer left (they carry the marker)."""
    for stale in path.parent.glob(staging_pattern(path)):
        if (stale / MARKER).is_file():
            shutil.rmtree(stale)
    stage = _marked_folder(path)
    os.chmod(stage, 0o777 & ~_UMASK)  # mkdtemp's folder is private; outputs are not
    return stage


def _marked_folder(path: Path) -> Path:
    """A new empty folder beside ``path`` that ``_new_stage`` recognises as stale if left."""
    folder = Path(
        tempfile.mkdtemp(prefix=f"{_temp_stem(path)}.", suffix=".partial", dir=path.parent)
    )
    (folder / MARKER).write_text(_MARKER_TEXT)
    return folder


def _check_folder(path: Path, inputs: list[Path]) -> None:
    """Refuse an output folder that would replace an input or a folder the pipeline did not
    write."""
    target = path.resolve()
    for folder in inputs:
        source = folder.resolve()
        if target == source or source.is_relative_to(target) or target.is_relative_to(source):
            raise OutputError(f"{path}: output folder overlaps the input {folder}")
    kind = _kind(path)
    if kind not in (None, "a folder"):
        raise OutputError(f"{path}: is {kind}, expected an output folder")
    if path.is_dir() and any(path.iterdir()) and not (path / MARKER).is_file():
        raise OutputError(
            f"{path}: not empty and not written by granular-impact (no {MARKER}); refusing to "
            "replace it: remove it or choose another folder"
        )


@contextlib.contextmanager
def _lock(path: Path) -> Iterator[None]:
    """Hold a lock file beside ``path``; refuse if another writer holds it."""
    lock = path.with_name(f"{_temp_stem(path)}.lock")
    with _naming(path):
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
    # Marked before the old output moves in: a writer killed at any point leaves either an
    # empty folder or one the next writer recognises and removes.
    old = _marked_folder(path)
    os.replace(path, old / path.name)
    os.replace(stage, path)
    shutil.rmtree(old)
