"""Options of the command line and of the track stage that change what is computed: each must
reach the computation (the result equals the library's with that setting and differs from the
default's), and a Dask scheduler named in params.yaml is used, or refused when it is not there."""

from __future__ import annotations

import os
import re
from pathlib import Path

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
    assert moved_events == pytest.approx(events, rel=1e-8)
    # The fits see t shifted: their rounding moves z by nanometres (a pixel is 0.4 mm).
    pd.testing.assert_frame_equal(moved_kin, kin, check_exact=False, rtol=1e-6, atol=1e-6)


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
        expected = kinematics(track, MASS, slope, SmoothingConfig(), g)[1]
        found[name] = _events(events)
        for key, value in expected.items():
            # The events CSV keeps 10 significant digits.
            assert found[name][key] == pytest.approx(value, rel=1e-9, abs=1e-15), (name, key)
    # The flat onset is the right model of this track: achieved 0.0024 frames off.
    assert found["default"]["t_impact_s"] == pytest.approx(1.3e-5, abs=0.01 / 30000)
    for name in ("cone", "gravity"):
        assert found[name]["t_impact_s"] != pytest.approx(found["default"]["t_impact_s"], abs=1e-9)


def test_drag_kp_cutoff(tmp_path: Path) -> None:
    """--kp-cutoff: K_p below it is not used, so int h dz stops shallower."""
    outputs, events = [], []
    # Enough runs that drag.min_runs does not end the curve before the cutoff does.
    for v_i in (3.0, 4.0, 5.0, 6.0, 7.0):
        t, z, _ = constant_drag_track(v_i, 0.0)
        path = write_track(tmp_path / f"track{v_i}.csv", t, z)
        frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
        frame.to_csv(tmp_path / f"run{v_i}.csv", index=False)
        pd.DataFrame([{"run": f"run{v_i}", **summary}]).to_csv(
            tmp_path / f"events{v_i}.csv", index=False
        )
        outputs.append(tmp_path / f"run{v_i}.csv")
        events.append(tmp_path / f"events{v_i}.csv")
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
        runs = read_events(events, [p.stem for p in outputs])
        expected, _ = group_drag(
            [read_kinematics(p) for p in outputs], runs, MASS, DragConfig(kp_cutoff=cutoff)
        )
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
