"""Outputs never destroy what they did not create: fresh temporary names, no output onto an
input, stage folders replaced only when the pipeline wrote them, one writer at a time."""

from __future__ import annotations

import os
from pathlib import Path

import pandas as pd
import pytest

from granular_impact.io.outputs import (
    MARKER,
    OutputError,
    atomic_path,
    check_outputs,
    staged_directory,
    write_csv,
)


def test_a_planted_symlink_is_never_written_through(tmp_path: Path) -> None:
    victim = tmp_path / "precious.txt"
    victim.write_text("keep me")
    # The names a fixed-name writer would use, pointing at the victim.
    for name in (".out.csv.partial", ".out.csv.tmp", ".out.csv"):
        (tmp_path / name).symlink_to(victim)
    write_csv(pd.DataFrame({"a": [1]}), tmp_path / "out.csv")
    assert victim.read_text() == "keep me"
    assert (tmp_path / "out.csv").read_text() == "a\n1\n"
    assert not (tmp_path / "out.csv").is_symlink()


def test_a_failed_write_leaves_nothing_and_the_old_file_intact(tmp_path: Path) -> None:
    out = tmp_path / "out.csv"
    out.write_text("old")
    with pytest.raises(RuntimeError), atomic_path(out) as tmp:
        tmp.write_text("half")
        raise RuntimeError("interrupted")
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv"]


def test_written_files_get_the_usual_permissions(tmp_path: Path) -> None:
    write_csv(pd.DataFrame({"a": [1]}), tmp_path / "out.csv")
    mask = os.umask(0)
    os.umask(mask)
    assert (tmp_path / "out.csv").stat().st_mode & 0o777 == 0o666 & ~mask


def test_an_output_onto_an_input_is_refused(tmp_path: Path) -> None:
    source = tmp_path / "in.csv"
    source.write_text("x")
    (tmp_path / "link.csv").symlink_to(source)
    for output in (source, tmp_path / "link.csv", tmp_path / "sub" / ".." / "in.csv"):
        with pytest.raises(OutputError, match="would overwrite"):
            check_outputs([output], [source])
    with pytest.raises(OutputError, match="would overwrite"):
        check_outputs([tmp_path / "a.csv", tmp_path / "a.csv"], [])
    with pytest.raises(OutputError, match="is a folder"):
        check_outputs([tmp_path], [])
    check_outputs([tmp_path / "new.csv"], [source])


def test_a_folder_it_did_not_write_is_never_replaced(tmp_path: Path) -> None:
    foreign = tmp_path / "thesis"
    foreign.mkdir()
    (foreign / "chapter1.tex").write_text("years of work")
    with (
        pytest.raises(OutputError, match="not written by granular-impact"),
        staged_directory(foreign) as stage,
    ):
        (stage / "x.csv").write_text("x")
    assert sorted(p.name for p in foreign.iterdir()) == ["chapter1.tex"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"], "staging or lock left"


def test_an_owned_folder_is_replaced_whole(tmp_path: Path) -> None:
    out = tmp_path / "tracks"
    with staged_directory(out) as stage:
        (stage / "a.csv").write_text("first")
    assert (out / MARKER).is_file()
    with staged_directory(out) as stage:
        (stage / "b.csv").write_text("second")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "b.csv"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tracks"]


def test_a_second_writer_is_refused_and_the_first_publishes(tmp_path: Path) -> None:
    out = tmp_path / "tracks"
    with staged_directory(out) as stage:
        (stage / "a.csv").write_text("first")
        with pytest.raises(OutputError, match="another process is writing"), staged_directory(out):
            pass
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.csv"]


def test_overlapping_inputs_and_files_are_refused(tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    raw.mkdir()
    for out in (raw, raw / "tracks", tmp_path):
        with (
            pytest.raises(OutputError, match="overlaps the input"),
            staged_directory(out, inputs=(raw,)),
        ):
            pass
    (tmp_path / "file").write_text("x")
    with pytest.raises(OutputError, match="is a file"), staged_directory(tmp_path / "file"):
        pass
    assert (tmp_path / "file").read_text() == "x"


def test_an_interrupted_writers_staging_is_cleaned_up(tmp_path: Path) -> None:
    stale = tmp_path / ".tracks.abc123.partial"
    stale.mkdir()
    (stale / MARKER).write_text("")
    foreign = tmp_path / ".tracks.mine.partial"  # not the pipeline's: left alone
    foreign.mkdir()
    with staged_directory(tmp_path / "tracks"):
        pass
    assert not stale.exists()
    assert foreign.exists()
