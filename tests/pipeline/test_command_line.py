"""Options of the command line and of the track stage that change what is computed: each must
reach the computation (the result equals the library's with that setting and differs from the
default's), every params key a refusal names has its option, and a Dask scheduler named in
params.yaml is used, or refused when it is not there. The README's own-video example runs, and a
notebook runs by hand from the repository's root as from its folder."""

from __future__ import annotations

import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import numpy as np
import pandas as pd
import papermill
import pytest

from granular_impact.analysis.config import DragConfig, SmoothingConfig, TrackerConfig
from granular_impact.analysis.drag import group_drag, read_events, read_kinematics
from granular_impact.analysis.kinematics import kinematics
from granular_impact.analysis.tracking import Roi, lock_and_track
from tests.helpers import (
    MASS,
    ROOT,
    G,
    constant_drag_track,
    linked_copy,
    run_cli,
    run_stage_refused,
    write_params,
    write_track,
)

VIDEO = "sand_s0_w3.8_h16_1"


def _events(path: Path) -> dict:
    return pd.read_csv(path).iloc[0].drop("run").to_dict()


def test_track_in_a_chosen_region(small_campaign, tmp_path: Path) -> None:
    """--roi: the marker tracked inside the region given, as the library tracks it there."""
    video = small_campaign["raw"] / "videos" / f"{VIDEO}.cih"
    truth = pd.read_csv(small_campaign["truth"] / "runs" / f"{VIDEO}.csv")
    bottom = int(truth["marker_row_px"].max()) + 12
    out = tmp_path / "roi.csv"
    done = run_cli("track", video, "--cm-per-px", 0.04, "--roi", f"0:{bottom},8:56", "-o", out)
    assert done.returncode == 0, done.stderr
    track = pd.read_csv(out)
    expected = lock_and_track(video, 0.04, roi=Roi(0, bottom, 8, 56)).track
    pd.testing.assert_frame_equal(track, expected, check_dtype=False)
    ok = track["quality"] == "ok"
    assert ok.mean() > 0.99
    error = (track["z_px"] - truth["marker_row_px"])[ok]
    assert np.std(error) < 0.02  # achieved 0.007 px, as without a region


def test_track_lost_correlation(small_campaign, tmp_path: Path) -> None:
    """--lost-correlation: frames matching below it are flagged lost (here the quarter of them
    below 0.99; by default, none)."""
    video = small_campaign["raw"] / "videos" / f"{VIDEO}.cih"
    out = tmp_path / "strict.csv"
    done = run_cli("track", video, "--cm-per-px", 0.04, "--lost-correlation", 0.99, "-o", out)
    assert done.returncode == 0, done.stderr
    track = pd.read_csv(out)
    strict = TrackerConfig(lost_correlation=0.99)
    expected = lock_and_track(video, 0.04, settings=strict).track
    pd.testing.assert_frame_equal(track, expected, check_dtype=False)
    default = lock_and_track(video, 0.04).track
    assert (default["quality"] == "ok").all()
    assert 0.1 < (track["quality"] == "lost").mean() < 0.6
    assert track.loc[track["quality"] == "ok", "match"].min() >= 0.99


def test_a_moved_trigger_gives_the_same_analysis(small_campaign, tmp_path: Path) -> None:
    """The trigger frame (a light gate's, a hand's on the button) only sets the clock's origin:
    with the trigger 40 frames later, the track's t_s and the impact time shift by 40 frames,
    and the impact speed and energy, the stop's depth and its time from impact do not move."""
    source = small_campaign["raw"] / "videos" / f"{VIDEO}.cih"
    header = source.read_text()
    trigger = int(re.search(r"^Correct Trigger Frame : (\d+)$", header, re.MULTILINE).group(1))
    moved = tmp_path / "moved" / f"{VIDEO}.cih"
    moved.parent.mkdir()
    moved.write_text(
        header.replace(f"Start Frame : {-trigger}\n", f"Start Frame : {-trigger - 40}\n").replace(
            f"Correct Trigger Frame : {trigger}\n", f"Correct Trigger Frame : {trigger + 40}\n"
        )
    )
    os.link(source.with_suffix(".mraw"), moved.with_suffix(".mraw"))
    found = {}
    for name, video in (("recorded", source), ("moved", moved)):
        track, events = tmp_path / f"{name}_track.csv", tmp_path / f"{name}_events.csv"
        assert run_cli("track", video, "--cm-per-px", 0.04, "-o", track).returncode == 0
        args = ("kinematics", track, "--mass-kg", MASS, "-o", tmp_path / f"{name}.csv")
        assert run_cli(*args, "--events", events).returncode == 0
        found[name] = (pd.read_csv(track), _events(events), pd.read_csv(tmp_path / f"{name}.csv"))
    (track, events, kin), (moved_track, moved_events, moved_kin) = found.values()
    frame = 1 / 30000
    np.testing.assert_allclose(moved_track["t_s"], track["t_s"] - 40 * frame, atol=1e-12)
    assert moved_events.pop("t_impact_s") == pytest.approx(events.pop("t_impact_s") - 40 * frame)
    # The fits see t shifted, rounded to the CSV's digits: the change-point fits stop within
    # 1e-4 frames (their xatol), which that rounding can move (measured: 6e-8 of t_stop and
    # z_stop, 2 nm), and their rounding moves z by nanometres (a pixel is 0.4 mm). The
    # penetration's start, continued from the impact's v, carries that into a (measured:
    # 2.3e-4 m/s^2 at most, against the frames' noise of several m/s^2).
    assert moved_events == pytest.approx(events, rel=1e-6)
    pd.testing.assert_frame_equal(
        moved_kin.drop(columns="a_m_s2"),
        kin.drop(columns="a_m_s2"),
        check_exact=False,
        rtol=1e-6,
        atol=1e-6,
    )
    np.testing.assert_allclose(moved_kin["a_m_s2"], kin["a_m_s2"], rtol=0.0, atol=1e-3)


def test_kinematics_slope_and_gravity(tmp_path: Path) -> None:
    """--slope (the onset of the departure from free fall) and --g reach the impact fit."""
    t, z, _ = constant_drag_track(3.0, 1.3e-5)
    track = write_track(tmp_path / "track.csv", t, z)
    found = {}
    for name, extra, slope, g in (
        ("default", [], 0.0, G),
        ("cone", ["--slope", 2.1], 2.1, G),
        ("gravity", ["--g", 9.78], 0.0, 9.78),  # at the equator
    ):
        out, events = tmp_path / f"{name}.csv", tmp_path / f"{name}_events.csv"
        args = ("kinematics", track, "--mass-kg", MASS, "-o", out, "--events", events)
        done = run_cli(*args, *extra)
        assert done.returncode == 0, done.stderr
        assert "stopped = True," in done.stdout  # as the events CSV writes it, not 1
        expected = kinematics(track, MASS, slope, SmoothingConfig(), g)[1]
        found[name] = _events(events)
        for key, value in expected.items():
            # The events CSV keeps 10 significant digits.
            assert found[name][key] == pytest.approx(value, rel=1e-9, abs=1e-15), (name, key)
    # The flat onset is the right model of this track: achieved 0.0024 frames off.
    assert found["default"]["t_impact_s"] == pytest.approx(1.3e-5, abs=0.01 / 30000)
    for name in ("cone", "gravity"):
        assert found[name]["t_impact_s"] != pytest.approx(found["default"]["t_impact_s"], abs=1e-9)


def test_kinematics_max_gap_frames(tmp_path: Path) -> None:
    """--max-gap-frames sets smoothing.max_gap_frames, the key the refusal of a longer gap
    names: refused at the default 40, the track's 41 lost frames are bridged at 41."""
    t, z, _ = constant_drag_track(3.0, 0.0)
    quality = np.where((t > 0.02) & (t < 0.02 + 40.5 / 30000), "lost", "ok")
    track = write_track(tmp_path / "track.csv", t, np.where(quality == "ok", z, np.nan), quality)
    out = tmp_path / "kin.csv"
    refused = run_cli("kinematics", track, "--mass-kg", MASS, "-o", out)
    assert refused.returncode == 2 and refused.stdout == ""
    assert refused.stderr.count("\n") == 1 and "41 frames without a position" in refused.stderr
    assert "smoothing.max_gap_frames = 40 allows" in refused.stderr
    assert not out.exists()
    done = run_cli("kinematics", track, "--mass-kg", MASS, "--max-gap-frames", 41, "-o", out)
    assert done.returncode == 0, done.stderr
    expected, _ = kinematics(track, MASS, 0.0, SmoothingConfig(max_gap_frames=41), G)
    pd.testing.assert_frame_equal(pd.read_csv(out), expected, check_dtype=False, atol=1e-12)
    assert (expected["quality"] == "bridged").sum() == 41


def _drag_inputs(tmp_path: Path, speeds: tuple[float, ...]) -> tuple[list[Path], list[Path]]:
    """Kinematics and events CSVs of exact constant-drag runs at ``speeds`` (m/s)."""
    outputs, events = [], []
    for v_i in speeds:
        t, z, _ = constant_drag_track(v_i, 0.0)
        path = write_track(tmp_path / f"track{v_i}.csv", t, z)
        frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
        frame.to_csv(tmp_path / f"run{v_i}.csv", index=False)
        pd.DataFrame([{"run": f"run{v_i}", **summary}]).to_csv(
            tmp_path / f"events{v_i}.csv", index=False
        )
        outputs.append(tmp_path / f"run{v_i}.csv")
        events.append(tmp_path / f"events{v_i}.csv")
    return outputs, events


def _library_drag(outputs: list[Path], events: list[Path], config: DragConfig) -> pd.DataFrame:
    runs = read_events(events, [p.stem for p in outputs])
    return group_drag([read_kinematics(p) for p in outputs], runs, MASS, config)[0]


def test_drag_min_relative_dk(tmp_path: Path) -> None:
    """--min-relative-dk sets drag.min_relative_dk, the key the refusal of two runs too close
    in K_i names (3.0 and 3.2 m/s: 13 % apart)."""
    outputs, events = _drag_inputs(tmp_path, (3.0, 3.2))
    out = tmp_path / "drag.csv"
    args = ("drag", *outputs, "--events", *events, "--mass-kg", MASS, "-o", out)
    refused = run_cli(*args)
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1
    assert "no usable pair" in refused.stderr and "drag.min_relative_dk = 0.2" in refused.stderr
    assert not out.exists()
    done = run_cli(*args, "--min-relative-dk", 0.1)
    assert done.returncode == 0, done.stderr
    expected = _library_drag(outputs, events, DragConfig(min_relative_dk=0.1))
    pd.testing.assert_frame_equal(pd.read_csv(out), expected, check_dtype=False, atol=1e-12)


@pytest.mark.parametrize(("option", "key", "value"), [
    ("--min-runs", "min_runs", 5),
    ("--max-band-fraction", "max_band_fraction", 0.01),
])  # fmt: skip
def test_drag_curve_end_options(tmp_path: Path, option: str, key: str, value: float) -> None:
    """--min-runs and --max-band-fraction, the keys the curve's end names (``ends_at``), reach
    the computation: the table is the library's with that setting."""
    outputs, events = _drag_inputs(tmp_path, (3.0, 4.0, 5.0, 6.0, 7.0))
    out = tmp_path / "drag.csv"
    done = run_cli("drag", *outputs, "--events", *events, "--mass-kg", MASS, option, value,
                   "-o", out)  # fmt: skip
    assert done.returncode == 0, done.stderr
    expected = _library_drag(outputs, events, DragConfig(**{key: value}))
    pd.testing.assert_frame_equal(pd.read_csv(out), expected, check_dtype=False, atol=1e-12)
    if key == "min_runs":  # five runs needed: the curve ends where the slowest one stops
        default = _library_drag(outputs, events, DragConfig())
        assert expected["int_h_kg"].count() < default["int_h_kg"].count()


def test_drag_kp_cutoff(tmp_path: Path) -> None:
    """--kp-cutoff: K_p below it is not used, so int h dz stops shallower."""
    # Enough runs that drag.min_runs does not end the curve before the cutoff does.
    outputs, events = _drag_inputs(tmp_path, (3.0, 4.0, 5.0, 6.0, 7.0))
    tables = {}
    for cutoff in (0.05, 0.4):
        out = tmp_path / f"drag{cutoff}.csv"
        done = run_cli(
            "drag",
            *outputs,
            "--events",
            *events,
            "--mass-kg",
            MASS,
            "--kp-cutoff",
            cutoff,
            "-o",
            out,
        )
        assert done.returncode == 0, done.stderr
        tables[cutoff] = pd.read_csv(out)
        expected = _library_drag(outputs, events, DragConfig(kp_cutoff=cutoff))
        pd.testing.assert_frame_equal(tables[cutoff], expected, check_dtype=False, atol=1e-12)
    strict = tables[0.4].dropna(subset=["int_h_kg"])
    assert (strict["kp"] >= 0.4 - 1e-12).all()
    assert strict["z_cm"].max() < tables[0.05].dropna(subset=["int_h_kg"])["z_cm"].max()


def _track_stage(raw: Path, tracks: Path, params_path: Path, out: Path) -> None:
    papermill.execute_notebook(
        str(ROOT / "notebooks" / "track.ipynb"),
        str(out),
        kernel_name="python3",
        cwd=str(ROOT / "notebooks"),
        progress_bar=False,
        parameters={
            "params_path": str(params_path),
            "raw_dir": str(raw),
            "tracks_dir": str(tracks),
        },
    )


@pytest.mark.full  # two more trackings of the campaign, 20 s
def test_track_stage_on_a_dask_cluster(small_campaign, tmp_path: Path) -> None:
    """tracking.scheduler_address sends the stage's videos to that cluster; the tracks are the
    local processes' byte for byte, and those the session's `dvc repro` wrote (the notebook in a
    kernel, as a reviewer runs it, against papermill's in-process engine)."""
    from distributed import LocalCluster

    local = tmp_path / "local"
    _track_stage(small_campaign["raw"], local, small_campaign["params"], tmp_path / "local.ipynb")
    import dask

    with (
        dask.config.set({"temporary-directory": str(tmp_path)}),  # not /tmp/dask-scratch-space
        LocalCluster(n_workers=2, threads_per_worker=1, dashboard_address=None) as cluster,
    ):
        params_path = write_params(
            tmp_path / "params.yaml",
            synthesize={"campaign": "small"},
            tracking={"scheduler_address": cluster.scheduler_address},
        )
        remote = tmp_path / "cluster"
        _track_stage(small_campaign["raw"], remote, params_path, tmp_path / "cluster.ipynb")
        assert cluster.scheduler.task_prefixes, "the cluster ran the videos"
    assert sorted(p.name for p in local.iterdir()) == sorted(p.name for p in remote.iterdir())
    for path in sorted(local.iterdir()):
        assert path.read_bytes() == (remote / path.name).read_bytes(), path.name
    assert sorted(p.name for p in local.iterdir()) == sorted(
        p.name for p in small_campaign["tracks"].iterdir()
    )
    for path in sorted(local.iterdir()):
        assert path.read_bytes() == (small_campaign["tracks"] / path.name).read_bytes(), path.name


def test_unreachable_scheduler_is_refused(
    small_campaign, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A scheduler address where nothing listens: one line naming the key and the address, and
    no output, after Dask's connect timeout (cut to 2 s here)."""
    monkeypatch.setenv("DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT", "2s")
    params_path = write_params(
        tmp_path / "params.yaml",
        synthesize={"campaign": "small"},
        tracking={"scheduler_address": "tcp://127.0.0.1:9"},
    )
    error = run_stage_refused(
        "track",
        tmp_path,
        params_path=str(params_path),
        raw_dir=str(small_campaign["raw"]),
        tracks_dir=str(tmp_path / "tracks"),
    )
    assert error.ename == "TrackingError"
    assert "tracking.scheduler_address" in error.evalue and "tcp://127.0.0.1:9" in error.evalue
    assert not (tmp_path / "tracks").exists()


def _readme_example() -> list[list[str]]:
    """The command lines of the README's example that takes two videos through track,
    kinematics and drag (the ``sh`` block after "Single recordings")."""
    text = (ROOT / "README.md").read_text()
    block = text.split("Single recordings", 1)[1].split("```sh\n", 1)[1].split("```", 1)[0]
    return [shlex.split(line) for line in block.splitlines()]


def test_the_readme_example_runs(small_campaign, tmp_path: Path) -> None:
    """The README's own-video example, on two drops of the small campaign (one intruder, one
    bed, 16 and 90 cm), as the files it names: every command succeeds and drag writes int h dz."""
    videos = small_campaign["raw"] / "videos"
    for name, run in (("run07", "sand_s0_w3.8_h16_1"), ("run08", "sand_s0_w3.8_h90_1")):
        shutil.copyfile(videos / f"{run}.cih", tmp_path / f"{name}.cih")
        os.link(videos / f"{run}.mraw", tmp_path / f"{name}.mraw")
    commands = _readme_example()
    assert [c[:2] for c in commands] == [["granular-impact", "track"]] * 2 + [
        ["granular-impact", "kinematics"]
    ] * 2 + [["granular-impact", "drag"]]
    for command in commands:
        done = run_cli(*command[1:], cwd=tmp_path)
        assert done.returncode == 0, (command, done.stderr)
    drag = pd.read_csv(tmp_path / "drag.csv")
    assert drag["int_h_kg"].count() > 10 and (drag["int_h_kg"].dropna() >= 0).all()


def test_a_notebook_runs_by_hand_from_the_root_or_its_folder(small_campaign, tmp_path: Path):
    """``papermill -k granular-impact notebooks/kinematics.ipynb OUT`` from the repository's
    root, and ``papermill ... kinematics.ipynb OUT`` from notebooks/, run the same notebook on
    the same files (its paths count from its folder) and print the smoothing it ran with."""
    repo = tmp_path / "repo"
    (repo / ".dvc").mkdir(parents=True)
    (repo / "notebooks").mkdir()
    shutil.copyfile(
        ROOT / "notebooks" / "kinematics.ipynb", repo / "notebooks" / "kinematics.ipynb"
    )
    write_params(repo / "params.yaml", smoothing={"width_fraction": 0.03})
    (repo / "data" / "raw").mkdir(parents=True)
    shutil.copyfile(small_campaign["raw"] / "runs.csv", repo / "data" / "raw" / "runs.csv")
    linked_copy(small_campaign["tracks"], repo / "data" / "tracks")
    papermill_cli = [
        sys.executable,
        "-m",
        "papermill",
        "-k",
        "granular-impact",
        "--no-progress-bar",
    ]
    summaries = []
    for cwd, notebook in (
        (repo, "notebooks/kinematics.ipynb"),
        (repo / "notebooks", "kinematics.ipynb"),
    ):
        out = tmp_path / f"{cwd.name}.ipynb"
        done = subprocess.run([*papermill_cli, notebook, str(out)], cwd=cwd, capture_output=True,
                              text=True, check=False)  # fmt: skip
        assert done.returncode == 0, done.stderr
        summary = repo / "scratch" / "data" / "kinematics" / "summary.csv"
        summaries.append(summary.read_bytes())
        shutil.rmtree(repo / "scratch")
        printed = "".join(
            output.get("text", "") for cell in nbformat.read(out, as_version=4).cells
            for output in cell.get("outputs", [])
        )  # fmt: skip
        assert "SmoothingConfig(width_fraction=0.03," in printed
        assert "smoothing.width_fraction = 0.03 of" in printed
    assert summaries[0] == summaries[1]
