"""The virtual experiment end to end on the small campaign: files, truth, physics, determinism."""

from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np
import pandas as pd
import pyMRAW
import pytest
from scipy.integrate import OdeSolution, solve_ivp

from granular_impact.checks.config import CheckParams
from granular_impact.experiment import camera, synthesis
from granular_impact.experiment.campaign import RUNS_COLUMNS, plan
from granular_impact.experiment.config import SeriesConfig
from granular_impact.experiment.forces import DepthProfile
from granular_impact.experiment.synthesis import force_law, synthesize_campaign
from granular_impact.io import photron
from tests.helpers import load_params


def _runs(small_campaign: dict[str, Path]) -> pd.DataFrame:
    return pd.read_csv(small_campaign["raw"] / "runs.csv")


def _truth(small_campaign: dict[str, Path], run: str) -> pd.DataFrame:
    return pd.read_csv(small_campaign["truth"] / "runs" / f"{run}.csv")


def film_one(cfg: CheckParams, run_id: str, out: Path) -> tuple[dict, Path, Path]:
    """One run performed and filmed alone (its framing planned from it): the truth row, the
    raw and the truth folders."""
    run = next(r for r in plan(cfg) if r.run_id == run_id)
    framings = synthesis.plan_framings(cfg, [synthesis.extent(run, cfg)], [run])
    row = synthesis.synthesize_run(run, cfg, framings, out / "raw", out / "truth")
    return row, out / "raw", out / "truth"


def plain_scene(cfg: CheckParams, **camera_keys) -> CheckParams:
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


def test_runs_table(small_campaign: dict[str, Path], repo_params: CheckParams) -> None:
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


def test_videos_load_with_pymraw(small_campaign: dict[str, Path], repo_params: CheckParams) -> None:
    cam = repo_params.camera
    before = round(cam.pretrigger_s * cam.frame_rate_hz)
    summary = pd.read_csv(small_campaign["truth"] / "runs.csv").set_index("run")
    heights, lengths = {}, {}
    for run in _runs(small_campaign).itertuples():
        images, cih = pyMRAW.load_video(str(small_campaign["raw"] / run.video))
        assert images.shape[0] == cih["Total Frame"]
        assert cih["Record Rate(fps)"] == 30000
        assert cih["Color Bit"] == 12
        assert images.max() <= 4095
        assert images.shape[2] >= 64
        ours = photron.Video(small_campaign["raw"] / run.video).read(frames=slice(0, 5))
        assert np.array_equal(np.asarray(images[:5]), ours)
        framing = summary.loc[run.run, "framing"]
        heights.setdefault(framing, set()).add(images.shape[1])
        lengths.setdefault(framing, set()).add(images.shape[0])
        header = photron.read_header(small_campaign["raw"] / run.video)
        assert header.trigger_frame == before
    assert all(len(h) == 1 for h in heights.values()), "one framing per intruder and target"
    assert len(set().union(*heights.values())) > 1, "each framing fits its intruder's travel"
    assert all(len(n) == 1 for n in lengths.values()), "one record length per framing"


def test_records_hold_every_stop_and_their_triggers_vary(
    small_campaign: dict[str, Path], repo_params: CheckParams
) -> None:
    """The light gate triggers each record: the frames before impact vary with the speed, so the
    trigger tells nothing of the impact's frame; every stop lies inside its framing's record,
    with the rest the operator keeps after it."""
    cam = repo_params.camera
    summary = pd.read_csv(small_campaign["truth"] / "runs.csv").set_index("run")
    before_impact = {}
    for run in summary.index:
        truth = _truth(small_campaign, run)
        before_impact[run] = int((truth["t_s"] < 0).sum())
        t_gate = camera.gate_time(
            summary.loc[run, "v_impact_m_s"],
            repo_params.constants.g_m_s2,
            cam.trigger_gate_cm / 100.0,
        )
        expected = round((cam.pretrigger_s - t_gate) * cam.frame_rate_hz)
        assert abs(before_impact[run] - expected) <= 1
        assert truth["t_s"].iloc[-1] >= summary.loc[run, "t_stop_s"] + cam.rest_after_stop_s - 1e-3
    assert len(set(before_impact.values())) > len(before_impact) / 2


def test_record_length_is_the_operators_rounded_choice() -> None:
    cam = load_params().camera
    assert camera.record_length(cam, 0.0) == cam.min_record_s
    assert camera.record_length(cam, 0.0612) == pytest.approx(
        np.ceil((0.0612 + cam.rest_after_stop_s) / cam.record_step_s) * cam.record_step_s
    )
    assert camera.record_length(cam, np.inf) == cam.max_record_s


def test_gate_time_is_the_free_fall_across_the_gate() -> None:
    v, g, d = 3.0, 9.81, 0.01
    t = camera.gate_time(v, g, d)
    assert t < 0.0
    assert v * t + 0.5 * g * t * t == pytest.approx(-d, rel=1e-12)


def test_band_rendered_where_the_truth_says(tmp_path: Path, repo_params: CheckParams) -> None:
    cfg = plain_scene(repo_params)
    _, raw, truth = film_one(cfg, "sand_s1_w3.8_h90_1", tmp_path)
    images, _ = pyMRAW.load_video(str(raw / "videos" / "sand_s1_w3.8_h90_1.cih"))
    band_px = cfg.intruder.marker_height_cm / cfg.camera.cm_per_px
    rows = pd.read_csv(truth / "runs" / "sand_s1_w3.8_h90_1.csv")["marker_row_px"].to_numpy()
    error = marker_rows(np.asarray(images), band_px, rows) - rows
    assert np.sqrt(np.mean(error**2)) < 0.1  # achieved 0.03 px, shake of 1 px included


def test_truth_is_consistent(small_campaign: dict[str, Path], repo_params: CheckParams) -> None:
    summary = pd.read_csv(small_campaign["truth"] / "runs.csv")
    for row in summary.itertuples():
        truth = _truth(small_campaign, row.run)
        after = truth[truth["t_s"] >= row.t_stop_s]
        assert np.allclose(after["z_cm"], row.z_stop_cm) and (after["v_m_s"] == 0).all()
        before = truth[truth["t_s"] < 0]
        assert np.allclose(before["a_m_s2"], repo_params.constants.g_m_s2)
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


def test_true_models(small_campaign: dict[str, Path], repo_params: CheckParams) -> None:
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


def test_accelerometer_record_keeps_the_impulse(
    small_campaign: dict[str, Path], repo_params: CheckParams
) -> None:
    """The record's format, range and total impulse; its filter, noise, ADC and clock are
    tested against their definitions in test_instruments.py."""
    record = pd.read_csv(small_campaign["raw"] / "accel" / "couscous_s2.1_w3.8_h40_1.csv")
    assert list(record.columns) == ["t_s", "specific_force_g"]
    assert np.allclose(np.diff(record["t_s"]), 1 / 500)
    assert record["specific_force_g"].abs().max() <= 200
    truth = _truth(small_campaign, "couscous_s2.1_w3.8_h40_1")
    g = repo_params.constants.g_m_s2
    # The filter has unit gain at DC, so the recorded impulse equals the true one.
    recorded = record["specific_force_g"].sum() / 500
    true = np.trapezoid((truth["a_m_s2"] - g) / g, truth["t_s"])
    assert recorded == pytest.approx(true, rel=0.008)  # achieved 0.16 %


def reference_drop(
    profile: DepthProfile, mass: float, g: float, v_i: float
) -> tuple[float, float, OdeSolution]:
    """t_stop, z_stop and z, v(t) of the penetration through a tabulated profile, integrated
    independently of ``forces.integrate``: linear interpolation (flat beyond the table), DOP853
    at rtol 1e-12."""
    z_grid = profile.dz_m * np.arange(profile.drag.size)

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        z = max(y[0], 0.0)
        drag, static = (np.interp(z, z_grid, table) for table in (profile.drag, profile.static))
        return [y[1], g - (static + drag * y[1] ** 2) / mass]

    def halted(_t: float, y: np.ndarray) -> float:
        return y[1]

    halted.terminal, halted.direction = True, -1.0
    done = solve_ivp(
        rhs,
        (0.0, 1.0),
        [0.0, v_i],
        "DOP853",
        events=halted,
        dense_output=True,
        rtol=1e-12,
        atol=[1e-15, 1e-12],
    )
    return float(done.t_events[0][0]), float(done.y_events[0][0][0]), done.sol


#: Relative errors allowed against the reference, about 5x those achieved with the default RK45
#: at rtol 1e-8 (in brackets; at rtol 1e-6 they are 30-100x larger): t_stop, z_stop, z(t) against
#: z_stop, v(t) against v_i. The flat intruder's table is exact for its law (h constant, f
#: linear); a cone's h ~ z^2 and f ~ z^3 are tabulated piecewise linear, and the kinks at every
#: node (0.1 mm) cost RK45's error control two orders of magnitude.
MEAN_LAW_TOLERANCES = {
    "sand_s0_w3.8_h90_1": (5e-8, 1e-8, 4e-8, 5e-8),  # (9.3e-9, 1.8e-9, 7.6e-9, 1.0e-8)
    "couscous_s1_w3.8_h40_1": (5e-7, 2.5e-6, 2.5e-6, 4.5e-6),  # (1.0e-7, 5.1e-7, 5.1e-7, 9.1e-7)
}


@pytest.mark.parametrize("run_id", sorted(MEAN_LAW_TOLERANCES))
def test_switches_make_the_mean_model(repo_params: CheckParams, run_id: str) -> None:
    """Without fluctuations and scatter a drop meets the tabulated mean force law at nominal
    packing and height, and its trajectory is that law's (``MEAN_LAW_TOLERANCES``)."""
    quiet = dataclasses.replace(
        repo_params,
        synthesize=dataclasses.replace(
            repo_params.synthesize, campaign="small", fluctuations=False, scatter=False
        ),
    )
    run = next(r for r in plan(quiet) if r.run_id == run_id)
    real, trajectory, times = synthesis.drop(quiet, run, quiet.camera.max_record_s)
    assert (real.density_factor, real.tilt_rad, real.surface_cm) == (1.0, 0.0, 0.0)
    assert real.release_height_cm == run.release_height_cm
    depth = quiet.physics.container_depth_cm / 100.0 + 0.01
    law = force_law(quiet, run.intruder, run.target)
    mean = DepthProfile.tabulate(law, depth, synthesis.DEPTH_STEP_M)
    profile = synthesis.run_profile(quiet, run, real, np.random.default_rng(0))
    np.testing.assert_array_equal(profile.drag, mean.drag)
    np.testing.assert_array_equal(profile.static, mean.static)
    g = quiet.constants.g_m_s2
    t_stop, z_stop, reference = reference_drop(mean, run.intruder.mass_kg, g, trajectory.v_impact)
    t_tol, z_tol, path_tol, v_tol = MEAN_LAW_TOLERANCES[run_id]
    assert trajectory.t_stop == pytest.approx(t_stop, rel=t_tol)
    assert trajectory.z_stop == pytest.approx(z_stop, rel=z_tol)
    moving = (times > 0.0) & (times < min(t_stop, trajectory.t_stop))
    z, v, _ = trajectory.state(times[moving])
    z_ref, v_ref = reference(times[moving])
    assert np.max(np.abs(z - z_ref)) < path_tol * z_stop
    assert np.max(np.abs(v - v_ref)) < v_tol * trajectory.v_impact


def test_scatter_draws_what_params_say(repo_params: CheckParams) -> None:
    """Packing, release height, tilt and bed level are normal about their nominal values with
    the stds of ``scatter``; the rod's column and the impact's phase in the frame uniform."""
    sc = repo_params.scatter
    run = next(r for r in plan(repo_params) if r.run_id == "sand_s0_w3.8_h90_1")
    rng = np.random.default_rng(11)
    draws = [synthesis.realise(run, repo_params, rng) for _ in range(4000)]
    table = pd.DataFrame([dataclasses.asdict(d) for d in draws])
    normal = {
        "density_factor": (1.0, sc.packing_rel),
        "release_height_cm": (run.release_height_cm, sc.height_cm),
        "tilt_rad": (0.0, np.radians(sc.tilt_deg)),
        "surface_cm": (0.0, sc.surface_cm),
    }
    # 4000 draws: means scatter by 1.6 % of the std, stds by 1.1 %; achieved at most 2.0 % and
    # 1.2 %, and a kurtosis within 0.11 of a normal's 3.
    for name, (mean, std) in normal.items():
        values = table[name].to_numpy()
        assert values.mean() == pytest.approx(mean, abs=0.06 * std), name
        assert values.std() == pytest.approx(std, rel=0.05), name
        assert np.mean(((values - values.mean()) / values.std()) ** 4) == pytest.approx(3, abs=0.3)
    for name, (low, high) in {"col_offset_px": (-0.5, 0.5), "impact_phase": (0.0, 1.0)}.items():
        values = table[name].to_numpy()
        assert low <= values.min() and values.max() < high, name
        # The std of a uniform draw, (high - low) / sqrt(12): achieved 0.5 % (scatter 0.7 %).
        assert values.std() == pytest.approx((high - low) / np.sqrt(12.0), rel=0.03), name


def test_fluctuations_as_applied(repo_params: CheckParams) -> None:
    """A drop's drag is the mean drag times its packing times a field of relative std
    ``physics.fluctuation_amplitude`` and correlation length ``correlation_grains`` grains; its
    static force is the mean one times the packing alone."""
    run = next(r for r in plan(repo_params) if r.run_id == "sand_s0_w3.8_h90_1")
    depth = repo_params.physics.container_depth_cm / 100.0 + 0.01
    law = force_law(repo_params, run.intruder, run.target)
    mean = DepthProfile.tabulate(law, depth, synthesis.DEPTH_STEP_M)
    inside = mean.drag > 0
    fields = []
    for seed in range(20):
        real = synthesis.realise(run, repo_params, np.random.default_rng(seed))
        profile = synthesis.run_profile(repo_params, run, real, np.random.default_rng(100 + seed))
        np.testing.assert_allclose(
            profile.static[inside], real.density_factor * mean.static[inside], rtol=1e-15
        )
        fields.append(profile.drag[inside] / (real.density_factor * mean.drag[inside]))
    field = np.concatenate(fields)
    ph = repo_params.physics
    # 20 drops of 20 cm at 3 mm correlation: ~750 independent stretches, so the mean scatters by
    # 0.9 % and the std by 3 %; achieved 0.23 % and 1.6 %, and 4.5 % on the correlation length.
    assert field.mean() == pytest.approx(1.0, abs=0.02)
    assert field.std() == pytest.approx(ph.fluctuation_amplitude, rel=0.08)
    length_m = ph.correlation_grains * repo_params.targets[run.target].grain_diameter_mm / 1000
    lag = int(round(length_m / synthesis.DEPTH_STEP_M))
    logs = [np.log(f) - np.log(f).mean() for f in fields]
    rho = sum(np.sum(x[:-lag] * x[lag:]) for x in logs) / sum(np.sum(x[lag:] ** 2) for x in logs)
    assert lag / np.sqrt(-2.0 * np.log(rho)) == pytest.approx(lag, rel=0.1)
    steady = dataclasses.replace(
        repo_params, synthesize=dataclasses.replace(repo_params.synthesize, fluctuations=False)
    )
    profile = synthesis.run_profile(steady, run, real, np.random.default_rng(3))
    np.testing.assert_allclose(profile.drag, real.density_factor * mean.drag, rtol=1e-15)


def test_exposure_spans_v_times_the_shutter(
    tmp_path: Path, repo_params: CheckParams, monkeypatch: pytest.MonkeyPatch
) -> None:
    """Each frame's band travels v x shutter during the exposure, centred on the frame time."""
    seen: dict[str, np.ndarray] = {}
    render = camera.render

    def spy(shot, cam, scene_cfg, band_rows, times, *args, **kwargs):
        if "start" not in seen:  # the run, not its contact still
            seen["start"], seen["stop"] = band_rows(np.arange(times.size))
        return render(shot, cam, scene_cfg, band_rows, times, *args, **kwargs)

    monkeypatch.setattr(synthesis.camera, "render", spy)
    cfg = plain_scene(repo_params)
    _, _, truth = film_one(cfg, "sand_s0_w3.8_h16_1", tmp_path)
    table = pd.read_csv(truth / "runs" / "sand_s0_w3.8_h16_1.csv")
    cam = cfg.camera
    travel_px = (seen["stop"] - seen["start"]) * cam.cm_per_px / 100.0
    # Achieved 4e-9 m/s against the frame's own v (the deceleration changes v by 1e-3 m/s
    # within an exposure at most; the shutter's travel is 2e-5 s x v).
    np.testing.assert_allclose(travel_px / cam.shutter_s, table["v_m_s"], rtol=0, atol=2e-3)
    # Before impact (no shake yet) the exposure's mid-travel is the band at the frame time.
    falling = table["t_s"].to_numpy() < 0.0
    centre = 0.5 * (seen["start"] + seen["stop"])[falling]
    # Off by g T^2 / 8 = 1.2e-6 px (the mean of the open and close positions of a parabola).
    np.testing.assert_allclose(centre, table["marker_row_px"][falling], rtol=0, atol=5e-6)


def _digest(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def test_byte_identical_reruns(tmp_path: Path, repo_params: CheckParams) -> None:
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


def test_eight_bit_camera(tmp_path: Path, repo_params: CheckParams) -> None:
    cam8 = plain_scene(repo_params, bit_depth=8)
    _, raw, truth_dir = film_one(cam8, "sand_s0_w3.8_h16_1", tmp_path)
    images, cih = pyMRAW.load_video(str(raw / "videos" / "sand_s0_w3.8_h16_1.cih"))
    assert cih["Color Bit"] == 8 and images.dtype == np.uint8
    truth = pd.read_csv(truth_dir / "runs" / "sand_s0_w3.8_h16_1.csv")
    band_px = cam8.intruder.marker_height_cm / cam8.camera.cm_per_px
    rows = truth["marker_row_px"].to_numpy()
    error = marker_rows(np.asarray(images), band_px, rows) - rows
    assert np.sqrt(np.mean(error**2)) < 0.1
