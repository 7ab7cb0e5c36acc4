"""Outputs never destroy what they did not create: fresh temporary names, no output onto an
input or onto anything but a regular file (a FIFO, a device, a socket, a symbolic link), stage
folders replaced only when the pipeline wrote them, one writer at a time; temporary names short
enough for any legal output name, and an OS error (a full disk) one line naming the output."""

from __future__ import annotations

import errno
import os
import re
import shutil
import socket
import stat
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.io.outputs import (
    MARKER,
    OutputError,
    atomic_path,
    check_outputs,
    staged_directory,
    staging_pattern,
    write_csv,
)
from granular_impact.io.photron import write_video
from granular_impact.pipeline import cli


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


def test_an_output_folder_that_is_a_symlink_is_refused(tmp_path: Path) -> None:
    elsewhere = tmp_path / "big-disk" / "tracks"
    with staged_directory(elsewhere) as stage:
        (stage / "a.csv").write_text("there")
    (tmp_path / "tracks").symlink_to(elsewhere)
    before = _listing(tmp_path)
    with (
        pytest.raises(OutputError, match=re.escape(f"{tmp_path / 'tracks'}: is a symbolic link")),
        staged_directory(tmp_path / "tracks") as stage,
    ):
        (stage / "b.csv").write_text("here")
    assert _listing(tmp_path) == before
    assert sorted(p.name for p in elsewhere.iterdir()) == [MARKER, "a.csv"]


def test_an_interrupted_writers_staging_is_cleaned_up(tmp_path: Path) -> None:
    stale = tmp_path / staging_pattern(tmp_path / "tracks").replace("*", "abc123")
    stale.mkdir()
    (stale / MARKER).write_text("")
    foreign = tmp_path / staging_pattern(tmp_path / "tracks").replace("*", "mine")
    foreign.mkdir()  # no marker: not the pipeline's, left alone
    # Another output's staging, being written beside: not this writer's to remove.
    other = tmp_path / staging_pattern(tmp_path / "kinematics").replace("*", "abc123")
    other.mkdir()
    (other / MARKER).write_text("")
    with staged_directory(tmp_path / "tracks"):
        pass
    assert not stale.exists()
    assert foreign.exists()
    assert other.exists()


# Outputs replace only regular files; temporaries are short; OS errors name the output.


def _make(kind: str, path: Path) -> None:
    """A ``kind`` of thing at ``path`` that an output must never replace."""
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "symlink to a file":
        (path.parent / "target.txt").write_text("keep")
        path.symlink_to(path.parent / "target.txt")
    elif kind == "dangling symlink":
        path.symlink_to(path.parent / "nowhere")
    elif kind == "socket":
        server = socket.socket(socket.AF_UNIX)
        server.bind(str(path))
        server.close()  # the socket file stays
    elif kind == "device":
        try:  # a copy of /dev/null, where only root may make one
            os.mknod(path, stat.S_IFCHR | 0o666, os.makedev(1, 3))
        except PermissionError:
            pytest.skip("making a device node needs root")
    else:
        path.mkdir()


KINDS = {
    "fifo": "is a FIFO",
    "symlink to a file": "is a symbolic link",
    "dangling symlink": "is a symbolic link",
    "socket": "is a socket",
    "device": "is a character device",
    "folder": "is a folder",
}


def _listing(folder: Path) -> dict[str, int]:
    return {p.name: os.lstat(p).st_mode for p in folder.iterdir()}


@pytest.mark.parametrize("kind", KINDS)
def test_an_output_that_is_not_a_regular_file_is_refused(tmp_path: Path, kind: str) -> None:
    out = tmp_path / "out.csv"
    _make(kind, out)
    before = _listing(tmp_path)
    with pytest.raises(OutputError, match=re.escape(f"{out}: {KINDS[kind]}")):
        check_outputs([out], [])
    with pytest.raises(OutputError, match=re.escape(f"{out}: {KINDS[kind]}")):
        write_csv(pd.DataFrame({"a": [1]}), out)
    assert _listing(tmp_path) == before, "replaced, or a temporary left"


@pytest.mark.parametrize(
    ("output", "kind"),
    [("/dev/null", "is a character device"), ("/dev/stdout", "is a symbolic link")],
)
def test_the_systems_special_files_are_refused_before_any_work(
    output: str, kind: str, monkeypatch, capsys
) -> None:
    import granular_impact.analysis.kinematics as module

    # The real ones, root or not: nothing is written before the work, and the work fails the
    # test, so even a regression cannot replace them.
    monkeypatch.setattr(module, "kinematics", _no_work)
    before = os.lstat(output)
    code = cli.main(["kinematics", "track.csv", "--mass-kg", "0.1", "-o", output])
    line = capsys.readouterr().err
    assert code == 2
    assert line == (
        f"granular-impact kinematics: error: {output}: {kind}; an output may only replace a "
        "regular file\n"
    )
    after = os.lstat(output)
    assert (after.st_mode, after.st_ino) == (before.st_mode, before.st_ino)


@pytest.mark.parametrize("kind", ["fifo", "symlink to a file", "device"])
def test_the_command_line_refuses_such_an_output_before_the_work(
    tmp_path: Path, kind: str, monkeypatch, capsys
) -> None:
    import granular_impact.analysis.kinematics as module

    monkeypatch.setattr(module, "kinematics", _no_work)
    out = tmp_path / "k.csv"
    _make(kind, out)
    before = _listing(tmp_path)
    code = cli.main(["kinematics", str(tmp_path / "track.csv"), "--mass-kg", "0.1", "-o", str(out)])
    line = capsys.readouterr().err
    assert code == 2 and line.count("\n") == 1, line
    assert f"{out}: {KINDS[kind]}" in line
    assert _listing(tmp_path) == before


def _no_work(*args: object) -> None:
    raise AssertionError("the work ran before the outputs were checked")


def _kinematics_result(*args: object) -> tuple[pd.DataFrame, dict[str, float]]:
    return pd.DataFrame({"t_s": [0.0], "z_cm": [0.0]}), {"K_i_J": 1.0}


def test_a_250_character_output_name_is_written(tmp_path: Path, monkeypatch, capsys) -> None:
    import granular_impact.analysis.kinematics as module

    monkeypatch.setattr(module, "kinematics", _kinematics_result)
    out, events = tmp_path / ("k" * 246 + ".csv"), tmp_path / ("e" * 251 + ".csv")
    argv = ["kinematics", str(tmp_path / "t.csv"), "--mass-kg", "0.1", "-o", str(out)]
    assert cli.main([*argv, "--events", str(events)]) == 0, capsys.readouterr().err
    assert out.read_text() == "t_s,z_cm\n0,0\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([out.name, events.name])
    with atomic_path(tmp_path / ("x" * 255)) as tmp:
        assert len(tmp.name) < 30
        tmp.write_text("longest")
    assert (tmp_path / ("x" * 255)).read_text() == "longest"


def test_a_250_character_output_folder_is_staged_and_replaced(tmp_path: Path) -> None:
    out = tmp_path / ("f" * 250)
    for text in ("first", "second"):
        with staged_directory(out) as stage:
            (stage / "a.csv").write_text(text)
    assert (out / "a.csv").read_text() == "second"
    assert sorted(p.name for p in tmp_path.iterdir()) == [out.name], "staging or lock left"


def _disk_full(self: pd.DataFrame, path: Path, **options: object) -> None:
    Path(path).write_text("half a tab")
    raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))


def test_a_full_disk_names_the_output(tmp_path: Path, monkeypatch, capsys) -> None:
    import granular_impact.analysis.kinematics as module

    out = tmp_path / "k.csv"
    out.write_text("old")
    monkeypatch.setattr(pd.DataFrame, "to_csv", _disk_full)
    with pytest.raises(
        OutputError,
        match=f"^{re.escape(str(out))}: cannot be written \\(No space left on device\\)$",
    ):
        write_csv(pd.DataFrame({"a": [1]}), out)
    monkeypatch.setattr(module, "kinematics", _kinematics_result)
    code = cli.main(["kinematics", str(tmp_path / "t.csv"), "--mass-kg", "0.1", "-o", str(out)])
    assert code == 2
    assert capsys.readouterr().err == (
        f"granular-impact kinematics: error: {out}: cannot be written (No space left on device)\n"
    )
    assert out.read_text() == "old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.csv"], "a temporary left"


def test_a_failed_copy_names_the_output_and_its_source(tmp_path: Path) -> None:
    source, out = tmp_path / "build" / "main.pdf", tmp_path / "main.pdf"
    with (
        pytest.raises(OutputError, match=f"{re.escape(str(out))}: cannot be written .*{source}"),
        atomic_path(out) as tmp,
    ):
        shutil.copyfile(source, tmp)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("suffix", [".cih", ".mraw"])
def test_a_video_onto_a_symlink_or_fifo_is_refused_before_its_frames(
    tmp_path: Path, suffix: str
) -> None:
    (tmp_path / "old.cih").write_text("keep")
    (tmp_path / f"v{suffix}").symlink_to(tmp_path / "old.cih")
    os.mkfifo(tmp_path / "w.mraw")
    before = _listing(tmp_path)
    for name, kind in {f"v{suffix}": "a symbolic link", "w.mraw": "a FIFO"}.items():
        header = (tmp_path / name).with_suffix(".cih")
        with pytest.raises(OutputError, match=re.escape(f"{tmp_path / name}: is {kind}")):
            write_video(header, _no_frames(), color_bit=8, frame_rate=1e3, shutter_s=1e-4)
    assert _listing(tmp_path) == before
    assert (tmp_path / "old.cih").read_text() == "keep"


def _no_frames() -> Iterator[np.ndarray]:
    raise AssertionError("frames were made before the outputs were checked")
    yield np.zeros((1, 8, 8), np.uint8)
