"""The tracker locks onto what moves, in the scenes a lab films, and refuses what it cannot tell.

Scenes come from the virtual camera with one effect turned up at a time (its params key), and
from a real Photron recording of a falling ball above a static surface.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import TrackerConfig
from granular_impact.analysis.tracking import Roi, TrackingError, lock_and_track, measure_still
from granular_impact.checks.config import CheckParams
from granular_impact.experiment import synthesis
from granular_impact.experiment.campaign import plan
from granular_impact.io import photron
from tests.helpers import ROOT, load_params, run_cli, write_params
from tests.unit.test_tracking import accuracy_report

BALL = ROOT / "tests" / "data" / "photron-samples" / "ball_12bit.cihx"
QUIET = {"ejecta_count": 0, "shake_px": 0.0}


def film(tmp_path: Path, run_id: str, scene: dict, camera: dict | None = None) -> tuple:
    """One run of the small campaign filmed with some scene and camera keys replaced: its raw
    and truth folders and the params used."""
    path = write_params(
        tmp_path / "params.yaml",
        synthesize={"campaign": "small"},
        scene=scene,
        camera=camera or {},
    )
    cfg: CheckParams = load_params(path)
    run = next(r for r in plan(cfg) if r.run_id == run_id)
    framings = synthesis.plan_framings(cfg, [synthesis.extent(run, cfg)], [run])
    raw, truth = tmp_path / "raw", tmp_path / "truth"
    row = synthesis.synthesize_run(run, cfg, framings, raw, truth)
    pd.DataFrame([row]).to_csv(truth / "runs.csv", index=False)
    still = synthesis.synthesize_still(run, cfg, framings[run.framing], raw)
    pd.DataFrame([still]).to_csv(truth / "contact.csv", index=False)
    return raw / run.video_path, raw / run.contact_path, raw, truth, cfg


@pytest.mark.parametrize(
    ("run_id", "scene", "camera"),
    [
        # Static bed surface and container rim (stronger edges than the band), nothing else.
        ("sand_s0_w3.8_h90_1", QUIET, {"flicker_rel": 0.0, "hot_pixels": 0, "vignetting": 0.0}),
        ("sand_s1_w3.8_h16_1", QUIET, {"flicker_rel": 0.15}),  # lamps flickering by 15 %
        ("sand_s0_w3.8_h90_1", {"ejecta_count": 0, "shake_px": 1.5}, {}),  # the camera rings
        ("sand_s2.1_w3.8_h90_1", QUIET, {"hot_pixels": 8, "prnu_rel": 0.02}),  # a worse sensor
        ("couscous_s0_w3.8_h90_1", {"ejecta_count": 60, "ejecta_speed_rel": 0.6}, {}),
    ],
    ids=["bed-and-rim", "flicker", "shake", "defects", "ejecta"],
)
def test_each_scene_near_the_cramer_rao_bound(
    tmp_path: Path, run_id: str, scene: dict, camera: dict
) -> None:
    video, _, raw, truth, cfg = film(tmp_path, run_id, scene, camera)
    tracked = lock_and_track(video, cfg.camera.cm_per_px)
    r = accuracy_report(raw, truth, cfg, run_id, tracked.track, tracked.columns)
    summary = ", ".join(f"{k} {v:.4f}" for k, v in r.items())
    print(f"{run_id} {scene} {camera}: {summary}, ratio {r['rms'] / r['crb']:.2f}")
    # Achieved: 1.00-1.15 times the bound, worst kept error 0.026 px, every frame kept (ejecta
    # crossing the band are flagged, not mis-located). The worse sensor reaches 1.27-1.46 (the
    # value depends on the pixels its band crosses): the bound counts the white noise only, and
    # a 2 % fixed pattern adds an error that follows the band's path.
    worse_sensor = camera.get("prnu_rel", 0.0) > 0.01
    assert r["rms"] <= (1.6 if worse_sensor else 1.3) * r["crb"], summary
    assert r["worst"] < 0.07, summary
    assert r["kept"] > (0.95 if scene.get("ejecta_count") else 0.99), summary


def test_a_grain_crossing_the_band_is_flagged_not_mislocated(
    tmp_path: Path, small_campaign
) -> None:
    """A dark 5-px grain (couscous) drawn across the band during 30 frames of the penetration."""
    run = "couscous_s1_w3.8_h40_1"
    source = photron.Video(small_campaign["raw"] / "videos" / f"{run}.cih")
    truth = pd.read_csv(small_campaign["truth"] / "runs" / f"{run}.csv")
    crossing = np.arange(400, 430)
    rows, cols = np.mgrid[0 : source.header.height, 0 : source.header.width]

    def frames():
        for first, block in source.iter_chunks(256):
            block = block.astype(float)
            for k in crossing[(crossing >= first) & (crossing < first + len(block))]:
                col = 20.0 + (k - crossing[0]) * 24.0 / crossing.size  # left to right
                disc = (rows - truth["marker_row_px"][k]) ** 2 + (cols - col) ** 2 <= 2.5**2
                block[k - first][disc] *= 0.2
            yield np.rint(block).astype(np.uint16)

    out = tmp_path / f"{run}.cih"
    photron.write_video(
        out,
        frames(),
        **photron.recording_of(source.header),
    )
    track = lock_and_track(out, 0.04).track
    error = (track["z_px"] - truth["marker_row_px"]).to_numpy()
    ok = (track["quality"] == "ok").to_numpy()
    offset = np.median(error[ok])
    assert (~ok[crossing]).sum() >= 5, "the crossing is flagged"
    # The frames kept during the crossing (the grain beside the band) are not mis-located.
    assert np.max(np.abs(error[crossing][ok[crossing]] - offset), initial=0.0) < 0.1
    assert ok[np.r_[0:380, 450 : len(track)]].mean() > 0.99


def test_contact_still_measured_with_the_runs_template(tmp_path: Path) -> None:
    video, still, _, truth, cfg = film(tmp_path, "sand_s1_w3.8_h90_1", {})
    tracked = lock_and_track(video, cfg.camera.cm_per_px)
    row = measure_still(still, tracked, TrackerConfig())
    # The still's own truth: its band's row on its own freshly levelled bed (achieved 0.006 px;
    # the integer peak of the match alone is off by up to half a pixel).
    true_row = pd.read_csv(truth / "contact.csv")["contact_row_px"].iloc[0]
    print(f"contact still: {row - true_row:+.4f} px")
    assert abs(row - true_row) < 0.05
    with pytest.raises(TrackingError, match="nothing in view moves.*--roi"):
        lock_and_track(still, cfg.camera.cm_per_px)


def test_a_still_in_a_chosen_region_gives_its_constant_row(tmp_path: Path) -> None:
    """With --roi the user says where the marker is: at rest is then an answer, not a lock on
    something static."""
    _, still, _, _, cfg = film(tmp_path, "sand_s0_w3.8_h16_1", QUIET)
    header = photron.read_header(still)
    track = lock_and_track(still, cfg.camera.cm_per_px, roi=Roi(0, 60, 0, header.width)).track
    assert (track["quality"] == "ok").all()
    assert np.ptp(track["z_px"]) < 0.05  # noise only (achieved 0.02 px)


def test_two_objects_moving_side_by_side_are_refused(tmp_path: Path, small_campaign) -> None:
    videos = small_campaign["raw"] / "videos"
    a = photron.Video(videos / "sand_s0_w3.8_h16_1.cih")
    b = photron.Video(videos / "sand_s0_w3.8_h90_1.cih")
    n = min(len(a), len(b))
    rows = min(a.header.height, b.header.height)
    both = np.concatenate(
        [a.read(frames=slice(0, n))[:, :rows], b.read(frames=slice(0, n))[:, :rows]], axis=2
    )
    out = tmp_path / "two.cih"
    photron.write_video(out, [both], color_bit=12, frame_rate=30000.0, shutter_s=2e-5)
    with pytest.raises(TrackingError, match=r"two.cih: 2 objects move in separate columns.*--roi"):
        lock_and_track(out, 0.04)


def silhouette_centres(frames: np.ndarray, cols: slice = slice(165, 186)) -> np.ndarray:
    """The ball's centre row per frame, independently of the tracker: the mean of its top and
    bottom edges (half-level crossings, linearly interpolated) in the columns about its axis."""
    centres = []
    for image in frames.astype(float):
        profile = image[:300, cols].mean(axis=1)
        half = 0.5 * (profile.min() + np.median(profile[:30]))
        dark = np.flatnonzero(profile < half)
        top, bottom = dark[0], dark[-1]
        top_edge = top - 1 + (profile[top - 1] - half) / (profile[top - 1] - profile[top])
        bottom_edge = bottom + (profile[bottom] - half) / (profile[bottom] - profile[bottom + 1])
        centres.append(0.5 * (top_edge + bottom_edge))
    return np.asarray(centres)


def _parabola(frames: np.ndarray, rows: np.ndarray) -> tuple[float, float]:
    """Mid-record velocity (px/frame) and RMS residual (px) of the parabola through rows."""
    fit = np.polyfit(frames, rows, 2)
    residual = float(np.sqrt(np.mean((rows - np.polyval(fit, frames)) ** 2)))
    return float(np.polyval(np.polyder(fit), frames.mean())), residual


def test_real_ball_recording_without_a_region() -> None:
    """FASTCAM Nova, 30 000 frames/s, 12 bits packed: a ball falls above a static surface (row
    332). The track follows a parabola (free fall) and the ball's own silhouette."""
    track = lock_and_track(BALL, 1.0).track
    assert (track["quality"] == "ok").all()
    frames, rows = track["frame"].to_numpy(), track["z_px"].to_numpy()
    velocity, residual = _parabola(frames, rows)
    reference, reference_residual = _parabola(
        frames, silhouette_centres(photron.Video(BALL).read())
    )
    # Achieved: 2.6426 px/frame (the fit's own uncertainty 4e-4) and 0.0057 px; the
    # silhouette's edges give 2.6473 px/frame with 0.0104 px of residual (their lighting).
    assert velocity == pytest.approx(2.6426, abs=2e-3), velocity
    assert velocity == pytest.approx(reference, abs=0.01), (velocity, reference)
    assert residual <= 0.012 and residual < reference_residual, residual


def test_command_line_preview(tmp_path: Path) -> None:
    out, png = tmp_path / "ball.csv", tmp_path / "ball.png"
    done = run_cli("track", BALL, "--cm-per-px", 0.01, "-o", out, "--preview", png)
    assert done.returncode == 0, done.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(pd.read_csv(out)) == 15
