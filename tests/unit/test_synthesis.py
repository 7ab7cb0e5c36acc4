"""The virtual experiment end to end on the small campaign: files, truth, physics, determinism."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pyMRAW
import pytest

from granular_impact import params
from granular_impact.experiment import camera, synthesis
from granular_impact.experiment.campaign import RUNS_COLUMNS, plan
from granular_impact.experiment.config import SeriesConfig
from granular_impact.experiment.synthesis import force_law, synthesize_campaign
from granular_impact.io import photron


def _runs(small_campaign: dict[str, Path]) -> pd.DataFrame:
    return pd.read_csv(small_campaign["raw"] / "runs.csv")


def _truth(small_campaign: dict[str, Path], run: str) -> pd.DataFrame:
    return pd.read_csv(small_campaign["truth"] / "runs" / f"{run}.csv")


def film_one(cfg: params.Params, run_id: str, out: Path) -> tuple[dict, Path, Path]:
    """One run performed and filmed alone (its framing planned from it): the truth row, the
    raw and the truth folders."""
    run = next(r for r in plan(cfg) if r.run_id == run_id)
    framings = synthesis.plan_framings(cfg, [synthesis.extent(run, cfg)], [run])
    row = synthesis.synthesize_run(run, cfg, framings, out / "raw", out / "truth")
    return row, out / "raw", out / "truth"


def plain_scene(cfg: params.Params, **camera_keys) -> params.Params:
    """The rod and band over the backlight and the bed, every other effect switched off, but
    the camera's ring after impact (the truth must follow it)."""
    scene = dataclasses.replace(cfg.scene, ejecta_count=0, wall_width_px=0, shake_px=1.0)
    cam = dataclasses.replace(
        cfg.camera, flicker_rel=0.0, vignetting=0.0, prnu_rel=0.0, hot_pixels=0, **camera_keys
    )
    intruder = dataclasses.replace(cfg.intruder, body_height_cm=0.0)
    return dataclasses.replace(cfg, scene=scene, camera=cam, intruder=intruder)


def marker_rows(frames: np.ndarray, band_px: float, near: np.ndarray) -> np.ndarray:
    """Band centre per frame from the row sums of the rod's darkness (independent of the tilt),
    searched within 15 px of ``near`` (below the rod's end the rows are brighter still).

    Every row holds the whole rod, so sum_x I is a constant plus rod width times the rod's level,
    which the bright band raises; the centroid of that bump is the band centre.
    """
    sums = frames.astype(float).sum(axis=2)
    bump = sums - np.median(sums, axis=1, keepdims=True)
    rows = np.arange(sums.shape[1])
    half = int(np.ceil(band_px / 2 + 4))
    centres = np.empty(len(frames))
    for i, profile in enumerate(bump):
        low = max(int(near[i]) - 15, 0)
        peak = low + int(np.argmax(profile[low : int(near[i]) + 16]))
        window = slice(max(peak - half, 0), peak + half + 1)
        weight = np.clip(profile[window], 0.0, None)
        centres[i] = np.sum(rows[window] * weight) / np.sum(weight)
    return centres


def test_runs_table(small_campaign: dict[str, Path], repo_params: params.Params) -> None:
    runs = _runs(small_campaign)
    assert list(runs.columns) == RUNS_COLUMNS
    assert len(runs) == 13
    assert runs["run"].is_unique
    assert set(runs["frame_rate_hz"]) == {30000}
    assert set(runs["cm_per_px"]) == {0.04}
    accel = runs[runs["instruments"] == "camera+accelerometer"]
    assert list(accel["run"]) == ["couscous_s2.1_w3.8_h40_1"]
    flat = runs[runs["slope"] == 0]
    assert (flat["tip_length_cm"] == 0).all()
    assert np.allclose(runs["tip_length_cm"], runs["slope"] * runs["width_cm"] / 2)


def test_only_the_accelerometer_run_has_a_record(small_campaign: dict[str, Path]) -> None:
    files = sorted(p.name for p in (small_campaign["raw"] / "accel").iterdir())
    assert files == ["couscous_s2.1_w3.8_h40_1.csv"]
    runs = _runs(small_campaign)
    assert pd.isna(runs["accelerometer"]).sum() == len(runs) - 1


def test_videos_load_with_pymraw(
    small_campaign: dict[str, Path], repo_params: params.Params
) -> None:
    cam = repo_params.camera
    before = round(cam.pretrigger_s * cam.frame_rate_hz)
    after = round(cam.record_after_impact_s * cam.frame_rate_hz)
    summary = pd.read_csv(small_campaign["truth"] / "runs.csv").set_index("run")
    heights = {}
    for run in _runs(small_campaign).itertuples():
        images, cih = pyMRAW.load_video(str(small_campaign["raw"] / run.video))
        t_stop = summary.loc[run.run, "t_stop_s"]
        total = camera.frame_count(cam, t_stop)[1]
        assert images.shape[0] == total == cih["Total Frame"]
        assert total == before + after or t_stop + cam.rest_after_stop_s > cam.record_after_impact_s
        assert cih["Record Rate(fps)"] == 30000
        assert cih["Color Bit"] == 12
        assert images.max() <= 4095
        assert images.shape[2] >= 64
        ours = photron.Video(small_campaign["raw"] / run.video).read(frames=slice(0, 5))
        assert np.array_equal(np.asarray(images[:5]), ours)
        heights.setdefault(summary.loc[run.run, "framing"], set()).add(images.shape[1])
        header = photron.read_header(small_campaign["raw"] / run.video)
        assert header.trigger_frame == before
    assert all(len(h) == 1 for h in heights.values()), "one framing per intruder and target"
    assert len(set().union(*heights.values())) > 1, "each framing fits its intruder's travel"


def test_band_rendered_where_the_truth_says(tmp_path: Path, repo_params: params.Params) -> None:
    cfg = plain_scene(repo_params)
    _, raw, truth = film_one(cfg, "sand_s1_w3.8_h90_1", tmp_path)
    images, _ = pyMRAW.load_video(str(raw / "videos" / "sand_s1_w3.8_h90_1.cih"))
    band_px = cfg.intruder.marker_height_cm / cfg.camera.cm_per_px
    rows = pd.read_csv(truth / "runs" / "sand_s1_w3.8_h90_1.csv")["marker_row_px"].to_numpy()
    error = marker_rows(np.asarray(images), band_px, rows) - rows
    assert np.sqrt(np.mean(error**2)) < 0.1  # achieved 0.03 px, shake of 1 px included


def test_truth_is_consistent(small_campaign: dict[str, Path], repo_params: params.Params) -> None:
    summary = pd.read_csv(small_campaign["truth"] / "runs.csv")
    for row in summary.itertuples():
        truth = _truth(small_campaign, row.run)
        after = truth[truth["t_s"] >= row.t_stop_s]
        assert np.allclose(after["z_cm"], row.z_stop_cm) and (after["v_m_s"] == 0).all()
        before = truth[truth["t_s"] < 0]
        assert np.allclose(before["a_m_s2"], repo_params.constants.g_m_s2)
        assert before["t_s"].min() == pytest.approx(-repo_params.camera.pretrigger_s, abs=1 / 3e4)
        dz = np.diff(truth["z_cm"].to_numpy()) / 100
        v_mid = 0.5 * (truth["v_m_s"].to_numpy()[1:] + truth["v_m_s"].to_numpy()[:-1])
        assert np.allclose(dz * 30000, v_mid, atol=2e-3)
        assert row.outcome == "stopped"


def test_calibration(small_campaign: dict[str, Path]) -> None:
    runs = _runs(small_campaign).merge(pd.read_csv(small_campaign["truth"] / "runs.csv"), on="run")
    key = runs.set_index(["target", "slope", "release_height_cm_x"])
    flat = key.loc[("sand", 0.0, 90)]
    assert flat.K_i_J > 0.5
    assert 0.035 <= flat.t_stop_s <= 0.045
    assert 2.0 <= flat.z_stop_cm <= 7.0
    for height in (16, 90):
        assert key.loc[("sand", 2.1, height)].z_stop_cm > key.loc[("sand", 0.0, height)].z_stop_cm
    couscous = key.loc[("couscous", 0.0, 90)]
    assert couscous.z_stop_cm > flat.z_stop_cm and couscous.t_stop_s > flat.t_stop_s


def test_true_models(small_campaign: dict[str, Path], repo_params: params.Params) -> None:
    models = sorted(p.stem for p in (small_campaign["truth"] / "models").iterdir())
    runs = _runs(small_campaign)
    groups = {f"{r.target}_s{r.slope:g}_w{r.width_cm:g}" for r in runs.itertuples()}
    assert models == sorted(groups), "one true model per intruder and target that was run"
    flat = pd.read_csv(small_campaign["truth"] / "models" / "sand_s0_w3.8.csv")
    ph = repo_params.physics
    expected = ph.drag_coefficient * 2100 * 0.038**2
    inside = flat["z_cm"] > 0
    assert np.allclose(flat.loc[inside, "h_kg_m"], expected), "flat intruder: no tip term"
    assert np.allclose(flat["int_h_kg"], expected * flat["z_cm"] / 100, rtol=1e-9, atol=1e-12)


def test_accelerometer_record(small_campaign: dict[str, Path], repo_params: params.Params) -> None:
    record = pd.read_csv(small_campaign["raw"] / "accel" / "couscous_s2.1_w3.8_h40_1.csv")
    assert list(record.columns) == ["t_s", "specific_force_g"]
    assert np.allclose(np.diff(record["t_s"]), 1 / 500)
    assert record["specific_force_g"].abs().max() <= 200
    truth = _truth(small_campaign, "couscous_s2.1_w3.8_h40_1")
    g = repo_params.constants.g_m_s2
    # The filter has unit gain at DC, so the recorded impulse equals the true one.
    recorded = record["specific_force_g"].sum() / 500
    true = np.trapezoid((truth["a_m_s2"] - g) / g, truth["t_s"])
    assert recorded == pytest.approx(true, rel=0.05)


def test_switches_make_the_mean_model(tmp_path: Path, repo_params: params.Params) -> None:
    """Without fluctuations and scatter a run follows the mean force law exactly."""
    quiet = dataclasses.replace(
        repo_params,
        synthesize=dataclasses.replace(repo_params.synthesize, fluctuations=False, scatter=False),
    )
    run = next(r for r in plan(quiet) if r.run_id == "sand_s1_w3.8_h60_1")
    row, _, _ = film_one(quiet, run.run_id, tmp_path / "a")
    assert row["release_height_cm"] == 60 and row["density_factor"] == 1.0
    assert row["surface_cm"] == 0.0
    law = force_law(quiet, run.intruder, run.target)
    assert law.drag(0.2) > 0
    again, _, _ = film_one(quiet, run.run_id, tmp_path / "b")
    assert again == row


def _digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def test_byte_identical_reruns(tmp_path: Path, repo_params: params.Params) -> None:
    campaign = {"one": SeriesConfig(["sand"], [3.8], [0.5], [25.0], accelerometer=True)}
    tiny = dataclasses.replace(
        repo_params,
        campaigns={"tiny": campaign},
        synthesize=dataclasses.replace(repo_params.synthesize, campaign="tiny", workers=1),
    )
    first = synthesize_campaign(tiny, tmp_path / "a" / "raw", tmp_path / "a" / "truth")
    second = synthesize_campaign(tiny, tmp_path / "b" / "raw", tmp_path / "b" / "truth")
    assert first.equals(second)
    assert _digest(tmp_path / "a") == _digest(tmp_path / "b")
    assert not list(tmp_path.rglob("*.partial")), "no staging leftovers"


def test_eight_bit_camera(tmp_path: Path, repo_params: params.Params) -> None:
    cam8 = plain_scene(repo_params, bit_depth=8)
    _, raw, truth_dir = film_one(cam8, "sand_s0_w3.8_h16_1", tmp_path)
    images, cih = pyMRAW.load_video(str(raw / "videos" / "sand_s0_w3.8_h16_1.cih"))
    assert cih["Color Bit"] == 8 and images.dtype == np.uint8
    truth = pd.read_csv(truth_dir / "runs" / "sand_s0_w3.8_h16_1.csv")
    band_px = cam8.intruder.marker_height_cm / cam8.camera.cm_per_px
    rows = truth["marker_row_px"].to_numpy()
    error = marker_rows(np.asarray(images), band_px, rows) - rows
    assert np.sqrt(np.mean(error**2)) < 0.1
