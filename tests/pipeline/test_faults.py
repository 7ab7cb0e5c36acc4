"""Bad inputs as a user meets them: each stops with one message naming the file, the run or the
key, exits non-zero and leaves no output behind.

The library-level checks live beside their modules and are not repeated here: header and data
mismatches and bad header keys in test_photron.py, every params.yaml rule in test_params.py, the
blank video and a missing .mraw in test_tracking.py, gaps in a track in test_drag.py. Here the
same faults arrive the way a user sends them: through the ``granular-impact`` command and
through the stages (the papermill notebooks, and ``dvc repro`` on a built copy).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from granular_impact.io import photron
from granular_impact.io.outputs import write_csv
from granular_impact.io.runs import RunsError, read_runs
from tests.helpers import (
    ROOT,
    dvc,
    linked_copy,
    linked_repository,
    outputs_digest,
    run_cli,
    run_stage_refused,
    write_params,
)

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full

RUN = "sand_s0_w3.8_h16_1"


def assert_refused(done, command: str, *names: object, outputs: Path) -> None:
    """Exit status 2, one line on stderr naming every one of ``names``, nothing in ``outputs``."""
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2, done.stderr
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith(f"granular-impact {command}: error: "), lines[0]
    for name in names:
        assert str(name) in lines[0], (name, lines[0])
    assert not list(outputs.iterdir()), "a refused command left output"


@pytest.fixture
def outputs(tmp_path: Path) -> Path:
    folder = tmp_path / "out"
    folder.mkdir()
    return folder


# --------------------------------------------------------------------------------------------
# Videos, through `granular-impact track`
# --------------------------------------------------------------------------------------------


def _edit_header(old: str, new: str) -> Callable[[Path], Path]:
    def edit(header: Path) -> Path:
        text = header.read_text()
        line = next(x for x in text.splitlines() if x.startswith(old))
        header.write_text(text.replace(line, new(line) if callable(new) else new))
        return header.with_suffix(".mraw")

    return edit


def _truncate(header: Path) -> Path:
    mraw = header.with_suffix(".mraw")
    os.truncate(mraw, mraw.stat().st_size - 1000)  # a copy cut short
    return mraw


def _remove_data(header: Path) -> Path:
    mraw = header.with_suffix(".mraw")
    mraw.unlink()
    return mraw


def _blank(header: Path) -> Path:
    h = photron.read_header(header)
    frames = np.full((h.n_frames, h.height, h.width), 2000, dtype=np.uint16)  # lens cap on
    photron.write_video(
        header, [frames], color_bit=h.color_bit, frame_rate=h.frame_rate, shutter_s=h.shutter_s
    )
    return header


def _more_frames(line: str) -> str:
    return f"Total Frame : {int(line.split(':')[1]) + 10}"


VIDEO_FAULTS = {
    "truncated mraw": (_truncate, "found"),
    "frame count": (_edit_header("Total Frame", _more_frames), "would hold"),
    "frame size": (_edit_header("Image Height", "Image Height : 100"), "would hold"),
    "bit depth": (_edit_header("Color Bit", "Color Bit : 8"), "is the bit depth wrong"),
    "no data file": (_remove_data, "not found"),
    "blank video": (_blank, "nothing in view moves"),
}


@pytest.mark.parametrize("fault", list(VIDEO_FAULTS))
def test_bad_video_on_the_command_line(small_campaign, tmp_path: Path, outputs, fault) -> None:
    header = tmp_path / f"{RUN}.cih"
    for suffix in (".cih", ".mraw"):
        shutil.copy(small_campaign["raw"] / "videos" / f"{RUN}{suffix}", header.with_suffix(suffix))
    edit, symptom = VIDEO_FAULTS[fault]
    named = edit(header)
    done = run_cli("track", header, "--cm-per-px", 0.04, "-o", outputs / "track.csv")
    assert_refused(done, "track", named, symptom, outputs=outputs)


# --------------------------------------------------------------------------------------------
# params.yaml, through `granular-impact synthesize` (refused before any work)
# --------------------------------------------------------------------------------------------

PARAMS_FAULTS = {
    "unknown key": ({"frame_rte_hz": 30000}, "unknown key 'camera.frame_rte_hz'"),
    "wrong type": ({"shutter_s": "20us"}, "camera.shutter_s must be a number"),
    "negative": ({"shutter_s": -2.0e-5}, "camera.shutter_s = -2e-05 is out of range"),
    "too narrow": ({"roi_width_px": 16}, "camera.roi_width_px = 16 is out of range"),
}


@pytest.mark.parametrize("fault", list(PARAMS_FAULTS))
def test_bad_params_on_the_command_line(tmp_path: Path, outputs, fault) -> None:
    camera, message = PARAMS_FAULTS[fault]
    path = write_params(tmp_path / "params.yaml", camera=camera)
    done = run_cli("synthesize", "--params", path, "--raw", outputs / "raw", "--truth", outputs)
    assert_refused(done, "synthesize", path, message, outputs=outputs)


# --------------------------------------------------------------------------------------------
# Tracks, through `granular-impact kinematics`
# --------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def good_track(small_campaign, tmp_path_factory: pytest.TempPathFactory) -> pd.DataFrame:
    """One run's track, as the session's track stage wrote it."""
    return pd.read_csv(small_campaign["tracks"] / f"{RUN}.csv")


def _nan_positions(track: pd.DataFrame) -> pd.DataFrame:
    track.loc[300:344, ["z_px", "z_cm"]] = np.nan  # quality still says ok; more than 40 frames
    return track


def _lost_frames(track: pd.DataFrame) -> pd.DataFrame:
    track.loc[300:340, ["z_px", "z_cm"]] = np.nan
    track.loc[300:340, "quality"] = "lost"
    return track


TRACK_FAULTS = {
    "NaN positions": (_nan_positions, "45 frames without a position"),
    "lost frames": (_lost_frames, "41 frames without a position"),
}


@pytest.mark.parametrize("fault", list(TRACK_FAULTS))
def test_bad_track_on_the_command_line(good_track, tmp_path: Path, outputs, fault) -> None:
    edit, message = TRACK_FAULTS[fault]
    path = tmp_path / "track.csv"
    write_csv(edit(good_track.copy()), path)
    done = run_cli("kinematics", path, "--mass-kg", 0.101, "-o", outputs / "kin.csv")
    assert_refused(done, "kinematics", path, message, "smoothing.max_gap_frames", outputs=outputs)


def test_unreadable_track_on_the_command_line(tmp_path: Path, outputs) -> None:
    path = tmp_path / "track.csv"
    path.write_text("")  # e.g. a copy that failed
    done = run_cli("kinematics", path, "--mass-kg", 0.101, "-o", outputs / "kin.csv")
    assert_refused(done, "kinematics", path, "not a readable CSV", outputs=outputs)


@pytest.mark.parametrize(
    ("option", "value", "message"),
    [
        ("--width-fraction", -0.1, "--width-fraction = -0.1 is out of range; it must be > 0.0"),
        ("--width-fraction", 1.5, "--width-fraction = 1.5 is out of range; it must be < 1.0"),
        ("--mass-kg", 0.0, "--mass-kg = 0.0 is out of range; it must be a finite number > 0"),
        ("--mass-kg", "inf", "--mass-kg = inf is out of range; it must be a finite number > 0"),
        ("--slope=-0.5", None, "--slope = -0.5 is out of range; it must be a finite number >= 0"),
        ("--g", -9.81, "--g = -9.81 is out of range; it must be the Earth's surface gravity"),
        ("--contact-row-px", "nan", "--contact-row-px must be finite"),
        ("--max-gap-frames", -1, "--max-gap-frames = -1.0 is out of range; it must be >= 0"),
    ],
)
def test_bad_option_on_the_command_line(
    good_track, tmp_path: Path, outputs, option, value, message
) -> None:
    path = tmp_path / "track.csv"
    write_csv(good_track, path)
    # argparse keeps the last of a repeated option
    given = [option] if value is None else [option, value]
    done = run_cli("kinematics", path, "--mass-kg", 0.101, *given, "-o", outputs / "k.csv")
    assert_refused(done, "kinematics", message, outputs=outputs)


def test_contact_row_on_the_command_line_is_the_track_stage_s(
    small_campaign, tmp_path: Path
) -> None:
    """track --contact-video --flat measures contact_row_px as the track stage does for a flat
    intruder; kinematics takes it in px, the unit of data/tracks/summary.csv, and places z = 0
    there."""
    from granular_impact.analysis.config import TrackerConfig
    from granular_impact.analysis.surface import measure_contact
    from granular_impact.analysis.tracking import lock_and_track

    raw = small_campaign["raw"]
    run = pd.read_csv(raw / "runs.csv").set_index("run").loc[RUN]
    video, still, scale = raw / run["video"], raw / run["contact_video"], float(run["cm_per_px"])
    track = tmp_path / "track.csv"
    done = run_cli(
        "track", video, "--cm-per-px", scale, "--contact-video", still, "--flat", "-o", track
    )
    assert done.returncode == 0, done.stderr
    row = float(re.search(r"contact_row_px ([0-9.]+)", done.stdout).group(1))
    tracked = lock_and_track(video, scale)
    expected = measure_contact(video, tracked, still, True, TrackerConfig())["contact_row_px"]
    assert row == pytest.approx(expected, abs=1e-4)
    kin = tmp_path / "kin.csv"
    done = run_cli("kinematics", track, "--mass-kg", run["mass_kg"], "--contact-row-px", row,
                   "-o", kin)  # fmt: skip
    assert done.returncode == 0, done.stderr
    frame = pd.read_csv(kin)
    # t and z count from impact: z = 0 at t = 0, where the fall reached the contact row
    assert np.interp(0.0, frame["t_s"], frame["z_cm"]) == pytest.approx(0.0, abs=0.01)


def test_a_cone_without_a_still_gets_its_contact_row_on_the_command_line(
    small_campaign, tmp_path: Path
) -> None:
    """track --cone, with no still, measures a cone's contact row from its own apex and bed as
    the track stage does (which reads the apex first too); without --cone nothing is printed."""
    from granular_impact.analysis.config import TrackerConfig
    from granular_impact.analysis.surface import measure_contact
    from granular_impact.analysis.tracking import lock_and_track

    raw = small_campaign["raw"]
    runs = pd.read_csv(raw / "runs.csv").set_index("run")
    run = runs[runs["slope"] > 0].index[0]
    video, scale = raw / runs.loc[run, "video"], float(runs.loc[run, "cm_per_px"])
    done = run_cli("track", video, "--cm-per-px", scale, "--cone", "-o", tmp_path / "t.csv")
    assert done.returncode == 0, done.stderr
    assert "from tip+surface" in done.stdout
    row = float(re.search(r"contact_row_px ([0-9.]+)", done.stdout).group(1))
    expected = measure_contact(video, lock_and_track(video, scale), None, False, TrackerConfig())
    assert row == pytest.approx(expected["contact_row_px"], abs=1e-4)
    stage = pd.read_csv(small_campaign["tracks"] / "summary.csv").set_index("run").loc[run]
    assert stage["contact_source"] == "tip+surface"
    assert row == pytest.approx(stage["contact_row_px"], abs=1e-3)
    plain = run_cli("track", video, "--cm-per-px", scale, "-o", tmp_path / "u.csv")
    assert "contact_row_px" not in plain.stdout


# --------------------------------------------------------------------------------------------
# runs.csv and the videos it lists, through the track stage's notebook
# --------------------------------------------------------------------------------------------


def _drop_video(raw: Path) -> tuple[str, ...]:
    for suffix in (".cih", ".mraw"):
        (raw / "videos" / f"{RUN}{suffix}").unlink()
    return "TrackingError", str(raw / "runs.csv"), repr(RUN), "does not exist"


def _drop_column(raw: Path) -> tuple[str, ...]:
    runs = pd.read_csv(raw / "runs.csv").drop(columns="video")
    runs.to_csv(raw / "runs.csv", index=False)
    return "RunsError", str(raw / "runs.csv"), "missing column(s) video"


def _bad_value(raw: Path) -> tuple[str, ...]:
    runs = pd.read_csv(raw / "runs.csv", dtype={"cm_per_px": str})
    runs.loc[runs["run"] == RUN, "cm_per_px"] = "0,04"  # a decimal comma
    runs.to_csv(raw / "runs.csv", index=False)
    return "RunsError", str(raw / "runs.csv"), repr(RUN), "cm_per_px = '0,04'"


def _drop_still(raw: Path) -> tuple[str, ...]:
    still = pd.read_csv(raw / "runs.csv").set_index("run").loc[RUN, "contact_video"]
    (raw / still).unlink()
    return "TrackingError", str(raw / "runs.csv"), repr(RUN), still, "does not exist"


def _truncated(raw: Path) -> tuple[str, ...]:
    return "PhotronError", str(_truncate(raw / "videos" / f"{RUN}.cih"))


STAGE_FAULTS = {
    "video missing": _drop_video,
    "contact still missing": _drop_still,
    "column missing": _drop_column,
    "bad value": _bad_value,
    "truncated mraw": _truncated,
}


@pytest.mark.parametrize("fault", list(STAGE_FAULTS))
def test_bad_raw_folder_in_the_track_stage(small_campaign, tmp_path: Path, fault) -> None:
    raw = tmp_path / "raw"
    linked_copy(small_campaign["raw"], raw, edited=(f"videos/{RUN}.mraw",))  # _truncated
    ename, *names = STAGE_FAULTS[fault](raw)
    tracks = tmp_path / "tracks"
    error = run_stage_refused("track", tmp_path, raw_dir=str(raw), tracks_dir=str(tracks))
    assert error.ename == ename
    for name in names:
        assert name in error.evalue, (name, error.evalue)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["raw", "track.ipynb"], "output left"


@pytest.mark.parametrize(
    ("run", "column", "value", "message"),
    [
        (RUN, "run", "../elsewhere", "run id '../elsewhere' is not usable as a file name"),
        (RUN, "run", "couscous_s0_w3.8_h90_1", "run 'couscous_s0_w3.8_h90_1' appears more than"),
        (RUN, "slope", "-1", f"run '{RUN}' has slope = '-1.0'; it must be a finite number >= 0"),
    ],
)
def test_bad_runs_table(small_campaign, tmp_path: Path, run, column, value, message) -> None:
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv", dtype=str)
    runs.loc[runs["run"] == run, column] = value
    runs.to_csv(tmp_path / "runs.csv", index=False)
    with pytest.raises(RunsError, match=re.escape(f"{tmp_path / 'runs.csv'}: {message}")):
        read_runs(tmp_path / "runs.csv", ("mass_kg", "slope", "cm_per_px"))


def test_track_with_lost_frames_in_the_kinematics_stage(
    small_campaign, good_track, tmp_path: Path
) -> None:
    tracks = tmp_path / "tracks"
    for run in pd.read_csv(small_campaign["raw"] / "runs.csv")["run"]:
        write_csv(good_track, tracks / f"{run}.csv")
    write_csv(_lost_frames(good_track.copy()), tracks / f"{RUN}.csv")
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv")["run"]
    write_csv(pd.DataFrame({"run": runs, "contact_row_px": np.nan}), tracks / "summary.csv")
    error = run_stage_refused(
        "kinematics",
        tmp_path,
        raw_dir=str(small_campaign["raw"]),
        tracks_dir=str(tracks),
        kinematics_dir=str(tmp_path / "kinematics"),
    )
    assert error.ename == "KinematicsError"
    assert f"{tracks / RUN}.csv: 41 frames without a position" in error.evalue
    assert sorted(p.name for p in tmp_path.iterdir()) == ["kinematics.ipynb", "tracks"]


# --------------------------------------------------------------------------------------------
# params.yaml, through dvc repro
# --------------------------------------------------------------------------------------------


def test_bad_params_in_a_stage_is_one_line(tmp_path: Path) -> None:
    """A stage's notebook whose params a cell refuses, run as dvc.yaml runs it (papermill's
    command, the in-process engine): that refusal in one line, exit status 2, no traceback."""
    path = write_params(tmp_path / "params.yaml", smoothing={"width_fraction": 1.5})
    command = [sys.executable, "-m", "papermill", "--engine", "inprocess", "--log-level",
               "WARNING", "--no-progress-bar", "--cwd", ROOT / "notebooks", "-k",
               "granular-impact", ROOT / "notebooks" / "kinematics.ipynb",
               tmp_path / "kinematics.ipynb", "-p", "params_path", path]  # fmt: skip
    done = subprocess.run(list(map(str, command)), capture_output=True, text=True, check=False)
    assert done.returncode == 2
    message = f"{path}: smoothing.width_fraction = 1.5 is out of range; it must be < 1.0"
    assert done.stderr == f"kinematics: {message}\n"


def test_bad_params_in_dvc_repro(built_repo: Path, tmp_path: Path) -> None:
    """The params stages refuse the file before any stage that reads it has emptied its outputs:
    one line naming the file and the key, every output as built."""
    repo = tmp_path / "repo"
    linked_repository(built_repo, repo)
    before = outputs_digest(repo)
    raw = yaml.safe_load((repo / "params.yaml").read_text())
    raw["smoothing"]["width_fraction"] = 1.5
    (repo / "params.yaml").write_text(yaml.safe_dump(raw, sort_keys=False))
    done = dvc(repo, "repro", check=False)
    assert done.returncode != 0
    message = "params.yaml: smoothing.width_fraction = 1.5 is out of range; it must be < 1.0"
    ours = [line for line in done.stderr.splitlines() if "smoothing.width_fraction" in line]
    assert ours == [f"granular-impact check-params: error: {message}"], done.stderr
    assert "Traceback" not in done.stdout + done.stderr
    assert "Running stage 'track'" not in done.stdout, "a stage ran after the refusal"
    stamps = {"reports/params/lab.txt", "reports/params/virtual.txt"}  # the refusing stage's own
    assert {k: v for k, v in outputs_digest(repo).items() if k not in stamps} == {
        k: v for k, v in before.items() if k not in stamps
    }
    for lock in ("dvc.lock", "virtual/dvc.lock"):
        assert (repo / lock).read_bytes() == (built_repo / lock).read_bytes(), lock
