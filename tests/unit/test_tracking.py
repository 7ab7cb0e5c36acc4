"""Tracking against known truth, the Cramer-Rao bound, real camera files and flagged frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import TrackerConfig
from granular_impact.analysis.tracking import (
    TRACK_COLUMNS,
    Roi,
    TrackingError,
    lock_and_track,
    track_video,
)
from granular_impact.checks import cramer_rao
from granular_impact.checks.config import CheckParams
from granular_impact.experiment import camera
from granular_impact.io import photron
from granular_impact.io.runs import RunsError
from granular_impact.stages.track import track_campaign
from tests.helpers import ROOT, linked_copy, run_cli

SAMPLES = ROOT / "tests" / "data" / "photron-samples"


def _scene(truth_runs: Path, cfg: CheckParams, run: str) -> camera.Scene:
    """The run's rod and band, rebuilt from the truth the synthesis kept."""
    row = pd.read_csv(truth_runs).set_index("run").loc[run]
    cam = cfg.camera
    return camera.Scene(
        int(row.roi_height_px),
        int(row.roi_width_px),
        float(row.marker_row_at_impact_px),
        float(row.rod_col_px),
        float(np.radians(row.tilt_deg)),
        cfg.intruder.marker_height_cm / cam.cm_per_px,
        cfg.intruder.rod_width_cm / cam.cm_per_px,
    )


def _error(track: pd.DataFrame, truth: pd.DataFrame) -> np.ndarray:
    ok = track["quality"] == "ok"
    return (track["z_px"] - truth["marker_row_px"])[ok].to_numpy()


def accuracy_report(
    raw: Path, truth_dir: Path, cfg: CheckParams, run: str, track: pd.DataFrame, columns
) -> dict[str, float]:
    """RMS error (bias removed), bias, worst error of the kept frames and the Cramer-Rao bound
    of the pixels the tracker read (px)."""
    cam = cfg.camera
    truth = pd.read_csv(truth_dir / "runs" / f"{run}.csv")
    error = _error(track, truth)
    scene = _scene(truth_dir / "runs.csv", cfg, run)
    speed = truth["v_m_s"].to_numpy() * 100 / cam.cm_per_px
    rows = truth["marker_row_px"].to_numpy()
    sweep = 0.5 * speed * cam.shutter_s
    bound = cramer_rao.band_bound_px(scene, cam, rows - sweep, rows + sweep, slice(*columns))
    rms = float(np.sqrt(np.mean((error - error.mean()) ** 2)))
    return {
        "rms": rms,
        "crb": float(np.sqrt(np.mean(bound**2))),
        "bias": float(error.mean()),
        "worst": float(np.max(np.abs(error - error.mean()))),
        "kept": float((track["quality"] == "ok").mean()),
    }


def test_accuracy_near_the_cramer_rao_bound(small_campaign, repo_params) -> None:
    """Every run of the small campaign: bed, wall, body, ejecta, flicker, shake, hot pixels.

    Achieved: RMS 1.03-1.22 times the bound (README), offsets within 0.013 px, worst kept
    error 0.029 px, every frame kept.
    """
    report = []
    for run in pd.read_csv(small_campaign["raw"] / "runs.csv").itertuples():
        tracked = lock_and_track(small_campaign["raw"] / run.video, run.cm_per_px)
        assert list(tracked.track.columns) == TRACK_COLUMNS
        r = accuracy_report(
            small_campaign["raw"],
            small_campaign["truth"],
            repo_params,
            run.run,
            tracked.track,
            tracked.columns,
        )
        report.append(
            f"{run.run}: RMS {r['rms']:.4f} px, CRB {r['crb']:.4f} px, ratio "
            f"{r['rms'] / r['crb']:.2f}, offset {r['bias']:+.4f}, worst {r['worst']:.3f} px, "
            f"kept {r['kept']:.3f}"
        )
        assert r["rms"] <= 1.3 * r["crb"], report[-1]
        # A constant offset (template centre against band centre under the uneven lighting)
        # is absorbed by the contact still, measured the same way.
        assert abs(r["bias"]) < 0.05, report[-1]
        # A grain crossing the band is flagged, not mis-located.
        assert r["worst"] < 0.06, report[-1]
        assert r["kept"] > 0.99, report[-1]
    print("\n".join(report))


def _copy_with(tmp_path: Path, video: Path, edit) -> Path:
    """A copy of a video whose frames pass through ``edit(first_index, block)``."""
    source = photron.Video(video)
    header = source.header
    out = tmp_path / video.name

    def chunks():
        for first, block in source.iter_chunks(256):
            yield edit(first, block.copy())

    photron.write_video(
        out,
        chunks(),
        **photron.recording_of(header),
    )
    return out


def test_lost_frames_are_flagged_not_filled(small_campaign, tmp_path: Path) -> None:
    video = small_campaign["raw"] / "videos" / "sand_s0_w3.8_h90_1.cih"
    lost = np.r_[40:60, 1500:1520]

    def occlude(first: int, block: np.ndarray) -> np.ndarray:
        for k in lost[(lost >= first) & (lost < first + len(block))]:
            block[k - first] = block[k - first].mean()  # something passes in front
        return block

    track = track_video(_copy_with(tmp_path, video, occlude), 0.04)
    flagged = track["quality"] != "ok"
    assert set(np.flatnonzero(flagged)) == set(lost)
    assert track.loc[flagged, "z_px"].isna().all()
    truth = pd.read_csv(small_campaign["truth"] / "runs" / "sand_s0_w3.8_h90_1.csv")
    error = _error(track, truth)
    assert np.sqrt(np.mean((error - error.mean()) ** 2)) < 0.02


def test_marker_leaving_the_region_is_flagged(small_campaign) -> None:
    video = small_campaign["raw"] / "videos" / "sand_s2.1_w3.8_h90_1.cih"
    header = photron.read_header(video)
    truth = pd.read_csv(small_campaign["truth"] / "runs" / "sand_s2.1_w3.8_h90_1.csv")
    stop = int(truth["marker_row_px"].quantile(0.3))
    track = track_video(video, 0.04, roi=Roi(0, stop, 0, header.width))
    outside = truth["marker_row_px"] > stop - 5  # part of the band is beyond the region
    assert (track.loc[outside, "quality"] != "ok").all()
    assert track.loc[outside, "z_px"].isna().all()
    inside = truth["marker_row_px"] < stop - 14
    assert (track.loc[inside, "quality"] == "ok").all()


def test_real_beam_recording_is_ambiguous_until_a_region_is_chosen() -> None:
    """A real 16-bit recording: a speckled beam and a bright spot move in different columns,
    ambiguous unless a region is chosen; in the beam's region, every frame is tracked."""
    with pytest.raises(TrackingError, match=r"beam.cihx: \d+ objects move .*--roi"):
        track_video(SAMPLES / "beam.cihx", 0.01)
    track = track_video(SAMPLES / "beam.cihx", 0.01, roi=Roi(0, 80, 200, 1000))
    assert len(track) == 4
    assert np.allclose(track["t_s"], np.arange(4) / 50000)
    assert track["quality"].eq("ok").all() and track["z_px"].notna().all()
    # A vibration of 0.60 px, not a jump to another structure (the band's pitch is 10 px).
    assert np.ptp(track["z_px"]) < 1.5


def test_blank_video_is_refused(tmp_path: Path, small_campaign) -> None:
    video = small_campaign["raw"] / "videos" / "sand_s0_w3.8_h16_1.cih"
    blank = _copy_with(tmp_path, video, lambda first, block: np.full_like(block, 1000))
    with pytest.raises(TrackingError, match=str(blank)):
        track_video(blank, 0.04)


def test_campaign_refuses_a_missing_video(small_campaign, tmp_path: Path) -> None:
    raw = tmp_path / "raw"
    linked_copy(small_campaign["raw"], raw)
    (raw / "videos" / "sand_s0_w3.8_h16_1.mraw").unlink()
    with pytest.raises(photron.PhotronError, match="sand_s0_w3.8_h16_1"):
        track_campaign(raw, tmp_path / "tracks", TrackerConfig(), workers=1)
    assert not (tmp_path / "tracks").exists(), "no half-written output"
    runs = pd.read_csv(raw / "runs.csv").drop(columns="cm_per_px")
    runs.to_csv(raw / "runs.csv", index=False)
    with pytest.raises(RunsError, match="missing column.*cm_per_px"):
        track_campaign(raw, tmp_path / "tracks", TrackerConfig(), workers=1)


def test_command_line(small_campaign, tmp_path: Path) -> None:
    video = small_campaign["raw"] / "videos" / "sand_s0_w3.8_h16_1.cih"
    out = tmp_path / "track.csv"
    args = ["track", video, "--cm-per-px", 0.04]
    done = run_cli(*args, "-o", out)
    assert done.returncode == 0, done.stderr
    assert list(pd.read_csv(out).columns) == TRACK_COLUMNS
    bad = run_cli(*args, "--roi", "5:1,0:4", "-o", out)
    assert bad.returncode == 2
    assert "region of interest" in bad.stderr and str(video) in bad.stderr


def test_hot_pixel_on_the_rods_flank_does_not_move_the_band(small_campaign, tmp_path) -> None:
    """A hot pixel put on the rod's blurred side, where the band passes after the impact, moves
    the track by little more than its noise (0.007 px) as the band's edges cross it.

    Measured, 1 and 2 columns either side of the rod's axis: at most 0.0025-0.0084 px; with
    the row neighbours' mean for a patch, 0.005-0.027 px (0.026 and 0.027 at two of them).
    """
    run = "sand_s0_w3.8_h90_1"
    video = small_campaign["raw"] / "videos" / f"{run}.cih"
    scene = pd.read_csv(small_campaign["truth"] / "runs.csv").set_index("run").loc[run]
    row = int(round(scene.marker_row_at_impact_px)) + 20
    clean = track_video(video, 0.04)["z_px"].to_numpy()
    for side in (-2, -1, 1, 2):
        col = int(round(scene.rod_col_px)) + side

        def heat(first: int, block: np.ndarray, col: int = col) -> np.ndarray:
            block[:, row, col] = 3972  # 0.97 of the 12-bit full scale, as the camera's
            return block

        moved = track_video(_copy_with(tmp_path, video, heat), 0.04)["z_px"].to_numpy() - clean
        assert np.nanmax(np.abs(moved)) < 0.012, (side, np.nanmax(np.abs(moved)))
