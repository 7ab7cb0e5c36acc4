"""The tests' copies of shared data: what ``linked_copy`` links and copies, and the guard that
fails a test which changed the session's shared files (``tests/conftest.py``)."""

from __future__ import annotations

import os
from pathlib import Path

from tests.conftest import SHARED, _changed_shared_files, share
from tests.helpers import LINK_FROM_BYTES, linked_copy


def _folder(tmp_path: Path) -> Path:
    source = tmp_path / "source"
    source.mkdir()
    (source / "video.mraw").write_bytes(bytes(LINK_FROM_BYTES))
    (source / "runs.csv").write_text("run\na\n")
    return source


def test_large_files_are_linked_small_and_edited_ones_copied(tmp_path: Path) -> None:
    source = _folder(tmp_path)
    copy = linked_copy(source, tmp_path / "copy")
    edited = linked_copy(source, tmp_path / "edited", edited=("video.mraw",))
    inode = (source / "video.mraw").stat().st_ino
    assert (copy / "video.mraw").stat().st_ino == inode
    assert (edited / "video.mraw").stat().st_ino != inode
    assert (copy / "runs.csv").stat().st_ino != (source / "runs.csv").stat().st_ino
    assert (edited / "video.mraw").read_bytes() == (source / "video.mraw").read_bytes()


def test_a_write_through_a_link_into_shared_data_is_caught(tmp_path: Path) -> None:
    source = _folder(tmp_path)
    copy = linked_copy(source, tmp_path / "copy")
    edited = linked_copy(source, tmp_path / "edited", edited=("video.mraw",))
    share(source)
    try:
        (copy / "runs.csv").write_text("run\nb\n")
        os.truncate(edited / "video.mraw", 10)
        (copy / "video.mraw").unlink()  # replacing or deleting a linked file is safe
        assert _changed_shared_files() == []
        os.truncate(linked_copy(source, tmp_path / "again") / "video.mraw", 10)
        assert _changed_shared_files() == [str(source / "video.mraw")]
    finally:
        for path in source.iterdir():
            SHARED.pop(path, None)
