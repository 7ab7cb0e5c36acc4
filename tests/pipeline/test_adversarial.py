"""Issue 15's findings, each a test: nothing lost, nothing crashes, no wrong result with exit 0.

Every bad input arrives through the ``granular-impact`` command (and, where it applies, a stage):
it must end in exit status 2 and one line on stderr naming the file, run or key, write nothing
and leave every input as it was. The command runs in this process (``cli.main`` with its
argument list: quick), and in a fresh interpreter where that matters: the memory probes run
under an address-space limit (``helpers.MEMORY_LIMIT``), so that a regression fails at once
instead of swapping the machine.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.kinematics import KinematicsError, kinematics, read_track
from granular_impact.io import photron
from granular_impact.io.outputs import OutputError, staged_directory, write_csv
from granular_impact.io.runs import RunsError, read_runs
from granular_impact.pipeline import cli
from granular_impact.stages.track import track_campaign
from tests.helpers import MEMORY_LIMIT, linked_copy, run_cli, run_stage_refused, write_params

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full

RUNS = ("sand_s0_w3.8_h16_1", "sand_s0_w3.8_h90_1")
RUN = RUNS[0]


def digest(*paths: Path) -> dict[str, str]:
    """sha256 of every file under ``paths``: what must not change."""
    files = [f for p in paths for f in ([p] if p.is_file() else sorted(p.rglob("*")))]
    return {str(f): hashlib.sha256(f.read_bytes()).hexdigest() for f in files if f.is_file()}


def cli_run(*args: object, **options: object) -> subprocess.CompletedProcess:
    """``granular-impact ARGS``: in this process, or (with ``cwd`` or ``memory_limit``, see
    ``helpers.run_cli``) in a fresh interpreter."""
    if options:
        return run_cli(*args, **options)
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        code = cli.main([str(a) for a in args])
    return subprocess.CompletedProcess(args, code, stdout.getvalue(), stderr.getvalue())


def refused(done, *names: object) -> str:
    """Exit 2 and one line on stderr naming every one of ``names``; the line is returned."""
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    for name in names:
        assert str(name) in lines[0], (name, lines[0])
    return lines[0]


def stage_refused(stage: str, tmp_path: Path, **parameters: str) -> str:
    """Run a stage's notebook as dvc does; it must fail with a one-line error, returned."""
    error = run_stage_refused(stage, tmp_path, **parameters)
    return f"{error.ename}: {error.evalue}"


@pytest.fixture
def video(small_campaign, tmp_path: Path) -> Path:
    """A copy of one run's recording: its header."""
    for suffix in (".cih", ".mraw"):
        shutil.copy(small_campaign["raw"] / "videos" / f"{RUN}{suffix}", tmp_path / f"v{suffix}")
    return tmp_path / "v.cih"


@pytest.fixture(scope="module")
def files(small_campaign, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """Track, kinematics and events CSVs of two runs of one intruder, as the commands write them
    (the tracks the session's track stage wrote)."""
    folder = tmp_path_factory.mktemp("runs")
    rows = []
    for run in RUNS:
        shutil.copyfile(small_campaign["tracks"] / f"{run}.csv", folder / f"{run}_track.csv")
        frame, events = kinematics(folder / f"{run}_track.csv", 0.101, 0.0, SmoothingConfig(), 9.81)
        write_csv(frame, folder / f"{run}.csv")
        rows.append({"run": run, **events})
    write_csv(pd.DataFrame(rows), folder / "events.csv")
    return {"folder": folder, "track": folder / f"{RUN}_track.csv", "events": folder / "events.csv"}


def _copy(files: dict[str, Path], tmp_path: Path) -> dict[str, Path]:
    folder = tmp_path / "in"
    shutil.copytree(files["folder"], folder)
    return {name: folder / path.name for name, path in files.items() if name != "folder"} | {
        "kinematics": [folder / f"{run}.csv" for run in RUNS]
    }


def _drag(given: dict, output: Path, events: Path | None = None) -> list:
    return [
        "drag",
        *given["kinematics"],
        "--events",
        events or given["events"],
        "--mass-kg",
        0.101,
        "-o",
        output,
    ]


# --------------------------------------------------------------------------------------------
# 1. synthesize --raw never deletes what the folder held
# --------------------------------------------------------------------------------------------


def test_synthesize_refuses_a_folder_it_did_not_write(small_campaign, tmp_path: Path) -> None:
    thesis = tmp_path / "thesis"
    thesis.mkdir()
    (thesis / "chapter.tex").write_text("years of work")
    before = digest(thesis)
    done = cli_run(
        "synthesize",
        "--params",
        small_campaign["params"],
        "--raw",
        thesis,
        "--truth",
        tmp_path / "truth",
    )
    refused(done, thesis, "not written by granular-impact")
    assert digest(thesis) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]


def test_synthesize_raw_dot_dot_leaves_the_parent_alone(small_campaign, tmp_path: Path) -> None:
    work = tmp_path / "work"
    work.mkdir()
    (tmp_path / "notes.txt").write_text("mine")
    before = digest(tmp_path)
    done = cli_run(
        "synthesize",
        "--params",
        small_campaign["params"],
        "--raw",
        "..",
        "--truth",
        "truth",
        cwd=work,
    )
    refused(done, tmp_path)
    assert digest(tmp_path) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt", "work"]


@pytest.mark.parametrize("case", ["raw is truth", "raw is a file", "truth inside raw"])
def test_synthesize_bad_folders_are_refused_before_any_work(
    small_campaign, tmp_path: Path, case
) -> None:
    (tmp_path / "file.txt").write_text("keep")
    raw, truth = {
        "raw is truth": (tmp_path / "out", tmp_path / "out"),
        "raw is a file": (tmp_path / "file.txt", tmp_path / "truth"),
        "truth inside raw": (tmp_path / "out", tmp_path / "out" / "truth"),
    }[case]
    done = cli_run(
        "synthesize", "--params", small_campaign["params"], "--raw", raw, "--truth", truth
    )
    refused(done, raw)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file.txt"]
    assert (tmp_path / "file.txt").read_text() == "keep"


def test_synthesize_stage_refuses_a_foreign_folder(small_campaign, tmp_path: Path) -> None:
    foreign = tmp_path / "raw"
    foreign.mkdir()
    (foreign / "mine.txt").write_text("x")
    error = stage_refused(
        "synthesize",
        tmp_path,
        params_path=str(small_campaign["params"]),
        virtual_params_path=str(small_campaign["params"]),
        raw_dir=str(foreign),
        truth_dir=str(tmp_path / "truth"),
    )
    assert "OutputError" in error and "not written by granular-impact" in error
    assert sorted(p.name for p in foreign.iterdir()) == ["mine.txt"]


def test_track_stage_refuses_to_write_over_its_input(small_campaign, tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    linked_copy(small_campaign["raw"], raw)
    before = digest(raw)
    error = stage_refused("track", tmp_path, raw_dir=str(raw), tracks_dir=str(raw))
    assert "OutputError" in error and "overlaps the input" in error
    assert digest(raw) == before


# --------------------------------------------------------------------------------------------
# 2. -o onto an input is refused, the input untouched
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "case",
    [
        "track -o .mraw",
        "track -o .cih",
        "kinematics -o track",
        "kinematics --events = -o",
        "kinematics --events = track",
        "drag -o events",
        "drag -o kinematics",
    ],
)
def test_an_output_onto_an_input_is_refused(video, files, tmp_path: Path, case) -> None:
    given = _copy(files, tmp_path)
    track, out = given["track"], tmp_path / "out.csv"
    args = {
        "track -o .mraw": ["track", video, "--cm-per-px", 0.04, "-o", video.with_suffix(".mraw")],
        "track -o .cih": ["track", video, "--cm-per-px", 0.04, "-o", video],
        "kinematics -o track": ["kinematics", track, "--mass-kg", 0.101, "-o", track],
        "kinematics --events = -o": [
            "kinematics",
            track,
            "--mass-kg",
            0.101,
            "-o",
            out,
            "--events",
            out,
        ],
        "kinematics --events = track": [
            "kinematics",
            track,
            "--mass-kg",
            0.101,
            "-o",
            out,
            "--events",
            track,
        ],
        "drag -o events": _drag(given, given["events"]),
        "drag -o kinematics": _drag(given, given["kinematics"][1]),
    }[case]
    before = digest(tmp_path)
    refused(cli_run(*args), "would overwrite")
    assert digest(tmp_path) == before


# --------------------------------------------------------------------------------------------
# 3. No fixed temporary names; one writer per folder
# --------------------------------------------------------------------------------------------


def test_a_planted_symlink_does_not_redirect_the_output(files, tmp_path: Path) -> None:
    given = _copy(files, tmp_path)
    victim = tmp_path / "victim.txt"
    victim.write_text("keep")
    (tmp_path / ".out.csv.partial").symlink_to(victim)
    done = cli_run("kinematics", given["track"], "--mass-kg", 0.101, "-o", tmp_path / "out.csv")
    assert done.returncode == 0, done.stderr
    assert victim.read_text() == "keep"
    assert pd.read_csv(tmp_path / "out.csv").shape[0] > 0


def test_a_second_writer_of_a_stage_folder_is_refused(small_campaign, tmp_path: Path) -> None:
    tracks = tmp_path / "tracks"
    with staged_directory(tracks) as stage:  # another stage is writing the folder
        (stage / "first.csv").write_text("first")
        with pytest.raises(OutputError, match="another process is writing"):
            track_campaign(small_campaign["raw"], tracks, cli.TrackerConfig(), workers=1)
    assert sorted(p.name for p in tracks.iterdir()) == [".granular-impact-output", "first.csv"]


# --------------------------------------------------------------------------------------------
# 4. Memory bounded before allocation (under an address-space limit)
# --------------------------------------------------------------------------------------------


def _alias_bomb(path: Path) -> None:
    lines = ['a0: &a0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 9) + "]")
    path.write_text("\n".join(lines) + "\n")


PARAMS_BOMBS = {
    "alias bomb": (_alias_bomb, "aliases are expanded"),
    "deep nesting": (lambda p: p.write_text("[" * 100_000 + "]" * 100_000), "nested deeper"),
    "frame rate 1e12": (
        lambda p: write_params(p, camera={"frame_rate_hz": 1.0e12}),
        "camera.frame_rate_hz = 1000000000000.0 is out of range",
    ),
    "pretrigger 1e6 s": (
        lambda p: write_params(p, camera={"pretrigger_s": 1.0e6}),
        "camera.pretrigger_s = 1000000.0 is out of range",
    ),
    "pretrigger 5 s at 1 Mfps": (
        lambda p: write_params(p, camera={"pretrigger_s": 5.0, "frame_rate_hz": 1.0e6}),
        "frames per record",
    ),
}


@pytest.mark.parametrize("case", list(PARAMS_BOMBS))
def test_params_that_would_exhaust_memory(tmp_path: Path, case) -> None:
    make, message = PARAMS_BOMBS[case]
    path = tmp_path / "params.yaml"
    make(path)
    line = refused(cli_run("check-params", path, memory_limit=MEMORY_LIMIT), path, message)
    assert len(line) < 300, "the message must not print the value"


def test_a_region_of_interest_larger_than_a_sensor(tmp_path: Path) -> None:
    path = write_params(
        tmp_path / "params.yaml", synthesize={"campaign": "small"}, camera={"cm_per_px": 1.0e-5}
    )
    done = cli_run(
        "synthesize",
        "--params",
        path,
        "--raw",
        tmp_path / "raw",
        "--truth",
        tmp_path / "truth",
        memory_limit=MEMORY_LIMIT,
    )
    assert done.returncode == 2, done.stderr
    # The refusal comes once the first run's travel is known: after the progress bar started.
    assert "Traceback" not in done.stderr and done.stderr.count("error:") == 1
    assert (
        done.stderr.strip()
        .splitlines()[-1]
        .startswith(
            "granular-impact synthesize: error: framing couscous_s0_w3.8: the region of interest"
        )
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml"]


def test_the_memory_probe_lets_a_valid_run_through(video, tmp_path: Path) -> None:
    done = cli_run(
        "track", video, "--cm-per-px", 0.04, "-o", tmp_path / "t.csv", memory_limit=MEMORY_LIMIT
    )
    assert done.returncode == 0, done.stderr


def _edit(header: Path, key: str, value: object) -> None:
    text = header.read_text()
    line = next(x for x in text.splitlines() if x.startswith(key))
    header.write_text(text.replace(line, f"{key} : {value}"))


def test_a_header_of_a_huge_sparse_recording(video, tmp_path: Path) -> None:
    """Real frames first, then gigabytes of holes: the tracker would need ~10 GiB of profiles."""
    header = photron.read_header(video)
    frame_bytes, frames = header.frame_bytes, 1_400_000
    assert 8 * 8 * frames * header.height > 8 * MEMORY_LIMIT
    _edit(video, "Total Frame", frames)
    os.truncate(video.with_suffix(".mraw"), frames * frame_bytes)
    done = cli_run(
        "track", video, "--cm-per-px", 0.04, "-o", tmp_path / "t.csv", memory_limit=MEMORY_LIMIT
    )
    refused(done, video, "GiB of memory")
    _edit(video, "Total Frame", 3_000_000)
    os.truncate(video.with_suffix(".mraw"), 3_000_000 * frame_bytes)
    done = cli_run(
        "track", video, "--cm-per-px", 0.04, "-o", tmp_path / "t.csv", memory_limit=MEMORY_LIMIT
    )
    refused(done, video, "more than the 2000000 frames")


@pytest.mark.parametrize("name", ["v.cih", "track.csv"])
def test_a_gigabyte_of_nuls(tmp_path: Path, name) -> None:
    path = tmp_path / name
    with open(path, "wb") as file:
        file.truncate(2**30)
    command = (
        ["track", path, "--cm-per-px", 0.04]
        if name.endswith(".cih")
        else ["kinematics", path, "--mass-kg", 0.101]
    )
    done = cli_run(*command, "-o", tmp_path / "out.csv", memory_limit=MEMORY_LIMIT)
    refused(done, path, "bytes")


def test_drag_with_a_stop_deeper_than_its_run(files, tmp_path: Path) -> None:
    given = _copy(files, tmp_path)
    events = pd.read_csv(given["events"])
    events.loc[0, "z_stop_cm"] = 1.0e7
    events.to_csv(given["events"], index=False)
    done = cli_run(*_drag(given, tmp_path / "d.csv"), memory_limit=MEMORY_LIMIT)
    refused(done, RUN, "z_stop_cm = 1e+07 is deeper than its kinematics reach")


# --------------------------------------------------------------------------------------------
# 5. Results right or refused
# --------------------------------------------------------------------------------------------


def _drop_rows(track: pd.DataFrame) -> pd.DataFrame:
    return track.drop(index=range(300, 341))


def _uneven(track: pd.DataFrame) -> pd.DataFrame:
    track.loc[300:, "t_s"] += 0.5 / 30000
    return track


def _static(track: pd.DataFrame) -> pd.DataFrame:
    track["z_cm"] = 5.0
    return track


def _upside_down(track: pd.DataFrame) -> pd.DataFrame:
    track["z_cm"] = -track["z_cm"]
    return track


def _scaled_time(track: pd.DataFrame) -> pd.DataFrame:
    track["t_s"] *= 1e300
    return track


def _huge_z(track: pd.DataFrame) -> pd.DataFrame:
    track["z_cm"] *= 1e306
    return track


def _text_time(track: pd.DataFrame) -> pd.DataFrame:
    track["t_s"] = track["t_s"].astype(object)
    track.loc[5, "t_s"] = "later"
    return track


TRACK_FAULTS = {
    "frames missing": (_drop_rows, "41 frames without a position"),
    "uneven times": (_uneven, "not evenly spaced"),
    "constant z": (_static, "does not move"),
    "upside down": (_upside_down, "moves upward"),
    "t_s x 1e300": (_scaled_time, "frames/s"),
    "z_cm x 1e306": (_huge_z, "not a drop's track"),
    "text in t_s": (_text_time, "row 6 has t_s = 'later'"),
}


@pytest.mark.parametrize("case", list(TRACK_FAULTS))
def test_a_track_that_gives_no_right_result_is_refused(files, tmp_path: Path, case) -> None:
    edit, message = TRACK_FAULTS[case]
    path = tmp_path / "track.csv"
    edit(pd.read_csv(files["track"])).to_csv(path, index=False)
    done = cli_run("kinematics", path, "--mass-kg", 0.101, "-o", tmp_path / "k.csv")
    refused(done, path, message)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["track.csv"]


def test_missing_frames_are_bridged_only_within_max_gap(files, tmp_path: Path) -> None:
    track = pd.read_csv(files["track"])
    path = tmp_path / "track.csv"
    _drop_rows(track.copy()).to_csv(path, index=False)
    t, z, bridged = read_track(path, max_gap_frames=41)
    t_full, z_full, _ = read_track(files["track"], max_gap_frames=0)
    assert t.size == t_full.size and int(bridged.sum()) == 41
    assert np.flatnonzero(bridged).tolist() == list(range(300, 341))
    np.testing.assert_allclose(t, t_full, rtol=0, atol=1e-8)  # bridged times: t0 + k dt
    assert np.abs(z - z_full).max() < 1e-4  # 41 frames of a smooth fall, bridged by a line
    with pytest.raises(KinematicsError, match="max_gap_frames = 40"):
        read_track(path, max_gap_frames=40)


def test_a_track_with_bridged_frames_in_the_kinematics_stage(
    small_campaign, files, tmp_path: Path
) -> None:
    tracks = tmp_path / "tracks"
    for run in pd.read_csv(small_campaign["raw"] / "runs.csv")["run"]:
        write_csv(pd.read_csv(files["track"]), tracks / f"{run}.csv")
    write_csv(_drop_rows(pd.read_csv(files["track"])), tracks / f"{RUN}.csv")
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv")["run"]
    write_csv(pd.DataFrame({"run": runs, "contact_row_px": np.nan}), tracks / "summary.csv")
    error = stage_refused(
        "kinematics",
        tmp_path,
        raw_dir=str(small_campaign["raw"]),
        tracks_dir=str(tracks),
        kinematics_dir=str(tmp_path / "kin"),
    )
    assert f"{tracks / RUN}.csv: 41 frames without a position" in error
    assert not (tmp_path / "kin").exists()


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("Record Rate(fps)", "5e-324", "outside the 1 to 1e+07 frames/s"),
        ("Correct Trigger Frame", "-1000000", "outside the record"),
        ("Correct Trigger Frame", "100000000", "outside the record"),
        ("Correct Trigger Frame", "1e300", "outside the record"),
    ],
)
def test_a_header_that_gives_infinite_or_shifted_times(video, tmp_path, key, value, message):
    _edit(video, key, value)
    done = cli_run("track", video, "--cm-per-px", 0.04, "-o", tmp_path / "t.csv")
    refused(done, video, key, message)


def test_an_absurd_scale_is_refused(video, tmp_path: Path) -> None:
    done = cli_run("track", video, "--cm-per-px", "1e308", "-o", tmp_path / "t.csv")
    refused(done, "--cm-per-px = 1e+308 is out of range")


def test_an_absurd_mass_is_refused(files, tmp_path: Path) -> None:
    """1e308 kg still gives a finite K_i (1.6e308 J): only the bound catches it."""
    done = cli_run("kinematics", files["track"], "--mass-kg", "1e308", "-o", tmp_path / "k.csv")
    refused(done, "--mass-kg = 1e+308 is out of range; it must be a finite number > 0 and <= 1000")


@pytest.mark.parametrize(
    ("table", "column", "value", "message"),
    [
        ("events", "K_i_J", "inf", "K_i_J = 'inf'; it must be a finite number > 0"),
        ("events", "K_i_J", "-0.2", "K_i_J = '-0.2'; it must be a finite number > 0"),
        ("events", "K_i_J", "", "K_i_J empty"),
        ("kinematics", "v_m_s", "", "v_m_s empty"),
        ("kinematics", "v_m_s", "inf", "v_m_s = 'inf'"),
        ("kinematics", "v_m_s", "fast", "v_m_s = 'fast'"),
    ],
)
def test_drag_inputs_that_would_drop_a_run(files, tmp_path, table, column, value, message):
    given = _copy(files, tmp_path)
    path = given["events"] if table == "events" else given["kinematics"][0]
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    frame[column] = value  # every row: an all-NaN v is the case the issue found
    frame.to_csv(path, index=False)
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), path.name, message)
    assert not (tmp_path / "d.csv").exists()


@pytest.fixture(scope="module")
def stage_outputs(small_campaign, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The small campaign's kinematics, as their stage writes them from the session's tracks."""
    from granular_impact.stages.kinematics import kinematics_campaign

    folder = tmp_path_factory.mktemp("stages")
    kinematics_campaign(
        small_campaign["raw"], small_campaign["tracks"], folder / "kin", SmoothingConfig(), 9.81
    )
    return {"raw": small_campaign["raw"], "kin": folder / "kin"}


def test_a_run_alone_in_its_group_is_named(stage_outputs, tmp_path: Path) -> None:
    from granular_impact.stages.drag import drag_campaign

    with pytest.warns(
        UserWarning, match=r"1 run\(s\) alone in their group.*couscous_s2.1_w3.8_h40_1"
    ):
        drag_campaign(
            stage_outputs["raw"], stage_outputs["kin"], tmp_path / "drag", cli.DragConfig()
        )


@pytest.mark.parametrize("value", ["inf", "-0.1"])
def test_a_bad_k_i_in_the_drag_stage(stage_outputs, tmp_path: Path, value) -> None:
    kin = tmp_path / "kin"
    shutil.copytree(stage_outputs["kin"], kin)
    summary = pd.read_csv(kin / "summary.csv", dtype=str)
    summary.loc[summary["run"] == RUN, "K_i_J"] = value
    summary.to_csv(kin / "summary.csv", index=False)
    error = stage_refused(
        "drag",
        tmp_path,
        raw_dir=str(stage_outputs["raw"]),
        kinematics_dir=str(kin),
        drag_dir=str(tmp_path / "drag"),
    )
    assert "DragError" in error and f"run {RUN!r} has K_i_J = {value!r}" in error
    assert not (tmp_path / "drag").exists()


# --------------------------------------------------------------------------------------------
# 6. One line, never a traceback
# --------------------------------------------------------------------------------------------


def test_an_os_error_is_one_line_naming_the_file(files, monkeypatch, capsys, tmp_path) -> None:
    import granular_impact.analysis.kinematics as module

    def unreadable(path, *args):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(module, "kinematics", unreadable)
    code = cli.main(
        ["kinematics", str(files["track"]), "--mass-kg", "0.101", "-o", str(tmp_path / "k.csv")]
    )
    assert code == 2
    assert capsys.readouterr().err == (
        f"granular-impact kinematics: error: {files['track']}: Permission denied\n"
    )


@pytest.mark.parametrize("case", ["output is a folder", "output under a file"])
def test_an_unwritable_output_is_one_line(files, tmp_path: Path, case) -> None:
    (tmp_path / "file.txt").write_text("x")
    output = tmp_path if case == "output is a folder" else tmp_path / "file.txt" / "k.csv"
    done = cli_run("kinematics", files["track"], "--mass-kg", 0.101, "-o", output)
    refused(done, tmp_path)
    assert (tmp_path / "file.txt").read_text() == "x"


def test_a_bug_is_one_line_and_a_log_of_its_traceback(files, monkeypatch, capsys) -> None:
    import granular_impact.analysis.kinematics as module

    def bug(*args):
        raise RuntimeError("a bug")

    monkeypatch.setattr(module, "kinematics", bug)
    code = cli.main(["kinematics", str(files["track"]), "--mass-kg", "0.101", "-o", "k.csv"])
    line = capsys.readouterr().err
    assert code == 3 and line.count("\n") == 1, line
    log = Path(line.rsplit(" ", 1)[1].strip())
    assert "unexpected RuntimeError (a bug)" in line
    text = log.read_text()
    log.unlink()
    assert "Traceback" in text and "RuntimeError: a bug" in text


def test_events_without_k_i_are_one_line(files, tmp_path: Path) -> None:
    given = _copy(files, tmp_path)
    pd.read_csv(given["events"]).drop(columns="K_i_J").to_csv(given["events"], index=False)
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), given["events"], "missing column(s) K_i_J")


# --------------------------------------------------------------------------------------------
# 7. runs.csv: paths inside data/raw, run ids checked, no rows refused
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("column", "value", "message"),
    [
        ("video", "/etc/passwd.cih", "video = '/etc/passwd.cih'; it must be a path inside"),
        ("video", "../../elsewhere/v.cih", "video = '../../elsewhere/v.cih'; it must be a path"),
        ("video", "", "video empty"),
        ("run", "r" * 300, "is not usable as a file name (at most 100"),
    ],
)
def test_runs_table_paths_and_ids(small_campaign, tmp_path: Path, column, value, message) -> None:
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv", dtype=str)
    runs.loc[0, column] = value
    runs.to_csv(tmp_path / "runs.csv", index=False)
    with pytest.raises(RunsError, match=f"{tmp_path / 'runs.csv'}: .*" + message.replace("(", ".")):
        read_runs(tmp_path / "runs.csv", ("video", "cm_per_px"))


def test_numeric_looking_run_ids_stay_as_typed(small_campaign, tmp_path: Path) -> None:
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv", dtype=str)
    runs["run"] = [f"{i:03d}" for i in range(len(runs) - 1)] + ["1e3"]
    runs.to_csv(tmp_path / "runs.csv", index=False)
    assert list(read_runs(tmp_path / "runs.csv", ("video",))["run"]) == list(runs["run"])


def test_a_video_outside_the_raw_folder_in_the_track_stage(small_campaign, tmp_path) -> None:
    raw = tmp_path / "raw"
    linked_copy(small_campaign["raw"], raw)
    runs = pd.read_csv(raw / "runs.csv")
    linked_copy(raw / "videos", tmp_path / "outside")
    runs.loc[0, "video"] = f"../outside/{Path(runs.loc[0, 'video']).name}"
    runs.to_csv(raw / "runs.csv", index=False)
    error = stage_refused("track", tmp_path, raw_dir=str(raw), tracks_dir=str(tmp_path / "tr"))
    assert "RunsError" in error and "it must be a path inside the raw folder" in error
    assert not (tmp_path / "tr").exists()


def test_a_runs_table_without_rows_in_the_kinematics_stage(small_campaign, tmp_path) -> None:
    raw = tmp_path / "raw"
    raw.mkdir()
    pd.read_csv(small_campaign["raw"] / "runs.csv").head(0).to_csv(raw / "runs.csv", index=False)
    error = stage_refused(
        "kinematics",
        tmp_path,
        raw_dir=str(raw),
        tracks_dir=str(tmp_path),
        kinematics_dir=str(tmp_path / "kin"),
    )
    assert "RunsError" in error and "no runs" in error
    assert not (tmp_path / "kin").exists()


# --------------------------------------------------------------------------------------------
# 8. Messages name the file or key, in one line
# --------------------------------------------------------------------------------------------


def test_drag_messages_name_the_file(files, tmp_path: Path) -> None:
    given = _copy(files, tmp_path)
    events, first = given["events"], given["kinematics"][0]
    pd.read_csv(first).drop(columns="v_m_s").to_csv(first, index=False)
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), first, "missing column(s) v_m_s")
    given = _copy(files, tmp_path / "2")
    pd.read_csv(given["events"]).drop(columns="run").to_csv(given["events"], index=False)
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), given["events"], "missing column(s) run")
    given["events"].write_text("")
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), given["events"], "not a readable CSV")
    given = _copy(files, tmp_path / "3")
    doubled = pd.concat([pd.read_csv(given["events"])] * 2)
    doubled.to_csv(given["events"], index=False)
    refused(cli_run(*_drag(given, tmp_path / "d.csv")), events.name, "appears more than once")


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("smoothing:\n  comment: 'caf\u00e9'\n".encode("latin-1"), "not UTF-8 text"),
        (b"synthesize:\n  seed: " + b"7" * 5000 + b"\n", "not usable YAML"),
    ],
    ids=["latin-1", "5000-digit seed"],
)
def test_params_messages_name_the_file(tmp_path: Path, content: bytes, message) -> None:
    path = tmp_path / "params.yaml"
    path.write_bytes(content)
    line = refused(cli_run("check-params", path), path, message)
    assert len(line) < 400


def test_a_region_of_interest_too_small_for_the_marker(video, tmp_path: Path) -> None:
    done = cli_run("track", video, "--cm-per-px", 0.04, "--roi", "0:1,0:18", "-o", tmp_path / "t")
    refused(done, video, "has 1 rows; the marker and its edges need at least 8")


def test_a_usage_error_is_one_line(tmp_path: Path) -> None:
    refused(run_cli("track", "--cm-per-px", "x"), "invalid float value", "--help")
