"""Kinematics against exact tracks: smoothing exact on a parabola, impact and stop of a
closed-form drop (the stop unbiased, its fit window used whole), v and a at the start of the
penetration (a flat face's jump, a cone's onset, tracking noise), and refusals of gaps and of a
filter wider than the record."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.kinematics import (
    KinematicsError,
    _grid_costs,
    _grid_minimum,
    _impact_model,
    _stop_design,
    kinematics,
    sigma_frames,
    smooth_apart,
    smooth_derivatives,
    track_kinematics,
)
from tests.helpers import MASS, G, constant_drag_track, write_track


def test_events_from_an_exact_track(tmp_path: Path) -> None:
    t, z, truth = constant_drag_track(3.0, 1.3e-5)
    path = write_track(tmp_path / "track.csv", t, z)
    frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
    # With the contact row the impact is a root of the fitted free fall: exact to rounding
    # (achieved 6e-20 s and 6e-16 relative).
    assert summary["t_impact_s"] == pytest.approx(1.3e-5, abs=1e-15)
    assert summary["v_i_m_s"] == pytest.approx(3.0, rel=1e-12)
    # Achieved: -0.013 frames and -2.7e-7 cm.
    assert summary["t_stop_s"] == pytest.approx(truth["t_stop"], abs=0.05 / 30000)
    assert summary["z_stop_cm"] == pytest.approx(truth["z_stop"] * 100, abs=1.5e-6)
    without_contact = kinematics(path, MASS, 0.0, SmoothingConfig(), G)[1]
    # The change-point fit of the impact: achieved -0.0024 frames and -2.5e-7 relative.
    assert without_contact["t_impact_s"] == pytest.approx(1.3e-5, abs=0.01 / 30000)
    assert without_contact["v_i_m_s"] == pytest.approx(3.0, rel=1e-6)
    assert list(frame.columns) == ["t_s", "z_cm", "v_m_s", "a_m_s2", "quality"]


@pytest.mark.parametrize("v_i", [1.0, 2.0, 4.0, 6.0])
def test_stop_is_unbiased_on_exact_tracks(v_i: float) -> None:
    """The stop fit's model error: achieved -0.011 (1 m/s) to -0.014 frames (6 m/s); a cubic
    approach to rest put it 0.47-0.58 frames late."""
    t, z, truth = constant_drag_track(v_i, 0.0)
    exact = np.zeros(t.size, dtype=bool)
    summary = track_kinematics(t, z, exact, MASS, 0.0, SmoothingConfig(), G, 0.0, "exact")[1]
    assert abs(summary["t_stop_s"] - truth["t_stop"]) * 30000 < 0.05


def test_stop_fit_uses_the_whole_approach_to_rest() -> None:
    """With 0.1 px of white tracking noise the 10 ms approach of ``smoothing.stop_fit_s`` times
    the stop to 0.030 frames rms over 20 tracks; half of it gives 0.088 (at 0.05 px, 0.021 and
    0.044: the approach to rest without a tau^3 term resolves the stop from fewer frames)."""
    rng = np.random.default_rng(1)
    errors = []
    for v_i in (2.0, 4.0):
        t, z, truth = constant_drag_track(v_i, 0.0)
        for _ in range(10):
            noisy = z + rng.normal(0.0, 0.1 * 4e-6, z.size)  # 0.1 px of 0.04 mm
            summary = track_kinematics(
                t, noisy, np.zeros(t.size, dtype=bool), MASS, 0.0, SmoothingConfig(), G, 0.0, "n"
            )[1]
            errors.append((summary["t_stop_s"] - truth["t_stop"]) * 30000)
    assert np.sqrt(np.mean(np.square(errors))) < 0.05


def test_smoothing_is_exact_on_a_parabola() -> None:
    t = np.arange(3000) / 30000
    z = 0.5 - 2.0 * t + 4.0 * t**2
    z_s, v, a = smooth_derivatives(z, 1 / 30000, 12.0)
    # Achieved: 7.7e-13 m/s and 2.0e-9 m/s^2 (rounding, amplified by 1/dt and 1/dt^2).
    assert np.allclose(v, -2.0 + 8.0 * t, rtol=0, atol=4e-12)
    assert np.allclose(a, 8.0, rtol=0, atol=1e-8)


def test_gaps_are_refused_unless_allowed(tmp_path: Path) -> None:
    t, z, _ = constant_drag_track(3.0, 0.0)
    quality = np.full(t.size, "ok", dtype=object)
    quality[500:505] = "lost"
    z[500:505] = np.nan
    path = write_track(tmp_path / "gappy.csv", t, z, quality)
    with pytest.raises(KinematicsError, match=r"gappy.csv: 5 frames without a position"):
        kinematics(path, MASS, 0.0, SmoothingConfig(max_gap_frames=4), G)
    frame, _ = kinematics(path, MASS, 0.0, SmoothingConfig(max_gap_frames=5), G)
    assert (frame["quality"].iloc[500:505] == "bridged").all()


def test_filter_wider_than_the_record_is_refused() -> None:
    with pytest.raises(KinematicsError, match="not shorter than the record"):
        smooth_derivatives(np.zeros(100), 1 / 30000, 100 / 5)


def _exact_flat_drop() -> tuple[pd.DataFrame, float, float]:
    """The kinematics of constant_drag_track's exact 3 m/s drop (constant f and b), with the
    closed form's w and t_stop: v = (m/2) w tan(w (t_stop - t)) after the impact."""
    t, z, _ = constant_drag_track(3.0, 0.0)
    exact = np.zeros(t.size, dtype=bool)
    frame = track_kinematics(t, z, exact, MASS, 0.0, SmoothingConfig(), G, 0.0, "exact")[0]
    c = (6.0 - MASS * G) / 2.0  # f and b of constant_drag_track
    w = 2.0 * np.sqrt(c) / MASS
    return frame, w, float(np.arctan(3.0 / np.sqrt(c)) / w)


def _first_2_ms(frame: pd.DataFrame) -> pd.Series:
    return (frame["t_s"] > 0.0) & (frame["t_s"] < 0.002)


def test_velocity_after_impact_is_not_smoothed_into_the_free_fall() -> None:
    """v in the first millimetres of the penetration, on an exact track of constant f and b.
    A window across the impact mixed the free fall in: v came out 1.3 % low in the first 0.5 ms
    (achieved now: 0.074 %; a free parabola at the penetration's start, 0.13 %), and h(z) of the
    flat intruder nearly twice its value at z = 0."""
    frame, w, t_stop = _exact_flat_drop()
    early = _first_2_ms(frame)
    tau = frame.loc[early, "t_s"].to_numpy()
    v_true = MASS / 2.0 * w * np.tan(w * (t_stop - tau))
    error = frame.loc[early, "v_m_s"].to_numpy() / v_true - 1.0
    assert np.max(np.abs(error)) < 2e-3


def test_the_free_fall_before_impact_keeps_its_acceleration() -> None:
    """On an exact track the frames up to the impact are one parabola: smoothed apart from the
    penetration, their acceleration is g to rounding (achieved: below 1e-6 m/s^2). A split one
    frame early puts a penetration frame into the fall and bends its last milliseconds."""
    frame, _, _ = _exact_flat_drop()
    falling = frame["t_s"] <= 0.0
    assert falling.sum() > 10
    assert np.max(np.abs(frame.loc[falling, "a_m_s2"] - G)) < 1e-3


def test_the_free_fall_keeps_g_up_to_its_ends_under_noise() -> None:
    """With the tracker's noise (0.005 px, 40 draws) the first frames of the free fall are no
    noisier than its middle: its parabola continues each end over the whole window (achieved:
    a - g of 1.1 m/s^2 rms at the ends, 1.3 in the middle; fitted over 3 sigma, 4.9 at the ends)."""
    rng = np.random.default_rng(2)
    t, z, _ = constant_drag_track(3.0, 0.0)
    ends, middle = [], []
    for _ in range(40):
        noisy = z + 0.005 * 4e-4 * rng.standard_normal(t.size)
        frame = track_kinematics(
            t, noisy, np.zeros(t.size, dtype=bool), MASS, 0.0, SmoothingConfig(), G, 0.0, "n"
        )[0]
        fall = frame.loc[frame["t_s"] <= 0.0, "a_m_s2"].to_numpy() - G
        ends.append(np.abs(fall[[0, 1, 2, -3, -2, -1]]).max())
        middle.append(fall[fall.size // 2])
    assert np.sqrt(np.mean(np.square(ends))) < 1.5 * np.sqrt(np.mean(np.square(middle)))


def test_the_penetration_starts_with_its_own_deceleration() -> None:
    """a(t) in the first 2 ms after impact, on the same exact track, against the closed form
    dv/dt = -(m/2) w^2 / cos^2(w (t_stop - t)): within 25 m/s^2 (achieved 9.0, the smoothing's
    edge; a split one frame late mixes the fall in and gives 238)."""
    frame, w, t_stop = _exact_flat_drop()
    early = _first_2_ms(frame)
    tau = frame.loc[early, "t_s"].to_numpy()
    a_true = -0.5 * MASS * w**2 / np.cos(w * (t_stop - tau)) ** 2
    assert np.max(np.abs(frame.loc[early, "a_m_s2"].to_numpy() - a_true)) < 25.0


def _onset_track(v_i: float, a_drag: float, rise_s: float, t_i: float) -> tuple[np.ndarray, ...]:
    """Exact track of a cone-like onset at 30 kHz: free fall, then a = g - a_drag (1 -
    exp(-tau / rise_s)) from the impact at ``t_i`` (z, v, a continuous): t, z, true a."""
    t = np.arange(-0.003, 0.03, 1 / 30000)
    tau = np.maximum(t - t_i, 0.0)
    ramp = tau**2 / 2 - rise_s * tau + rise_s**2 * (1 - np.exp(-tau / rise_s))
    z = v_i * (t - t_i) + 0.5 * G * (t - t_i) ** 2 - a_drag * ramp
    return t, z, np.where(t > t_i, G - a_drag * (1 - np.exp(-tau / rise_s)), G)


def test_a_cone_starts_its_penetration_at_g() -> None:
    """A drag rising from zero over 0.3 ms (the s = 0.2 cone's tip at 6 m/s): in the first
    millisecond a(t) follows the truth's a averaged by the same Gaussian over the penetration
    within 40 m/s^2 (achieved 16.5). A free parabola continuing the penetration's start took the
    mean deceleration of its first 3 sigma for a's start: off by 154, a spike at the impact."""
    sigma, t_i = 12.5, 1.1e-5
    t, z, a_true = _onset_track(5.0, 600.0, 3e-4, t_i)
    a = smooth_apart(t, z, sigma, t_i, 0.0, 5.0)[2]
    after = t > t_i
    lag = (t[after][:, None] - t[after][None, :]) * 30000 / sigma
    weights = np.exp(-0.5 * lag**2)
    averaged = weights @ a_true[after] / weights.sum(axis=1)
    first_ms = t[after] - t_i < 1e-3
    assert np.max(np.abs(a[after] - averaged)[first_ms]) < 40.0


def test_the_penetration_starts_no_noisier_than_it_goes_on() -> None:
    """With 0.01 px of white tracking noise (30 draws) on the exact constant-drag track, the
    largest a - a_true of the penetration's first three frames is 8.7 m/s^2 rms (the middle's
    error: 3.0): only the deceleration is fitted there, z and v come from the impact. A free
    parabola gave 19.6."""
    rng = np.random.default_rng(2)
    t_i = 1.1e-5
    t, z, truth = constant_drag_track(3.0, t_i)
    c = (6.0 - MASS * G) / 2.0  # f and b of constant_drag_track
    w = 2.0 * np.sqrt(c) / MASS
    first = np.flatnonzero(t > t_i)[:3]
    a_true = -0.5 * MASS * w**2 / np.cos(w * (truth["t_stop"] - (t[first] - t_i))) ** 2
    sigma = sigma_frames(t.size, SmoothingConfig().width_fraction)
    errors = []
    for _ in range(30):
        noisy = z + 0.01 * 4e-4 * rng.standard_normal(t.size)
        a = smooth_apart(t, noisy, sigma, t_i, 0.0, 3.0)[2]
        errors.append(np.max(np.abs(a[first] - a_true)))
    assert np.sqrt(np.mean(np.square(errors))) < 13.0


@pytest.mark.parametrize("seed", range(6))
def test_the_batched_change_point_grid_chooses_as_the_one_by_one_scan(seed: int) -> None:
    """The grid's lower bounds must never hide the join lstsq ranks first, including the
    windows' ends, where few frames lie on one side and lstsq's rank cut drops columns."""
    rng = np.random.default_rng(seed)
    t, z, _ = constant_drag_track(float(rng.uniform(1.0, 6.0)), 0.0)
    z = z + rng.normal(0.0, rng.choice([1e-9, 4e-8, 4e-6]), z.size)
    stop = int(np.argmax(np.diff(z) <= 0.0)) or z.size // 2
    cases = (
        (slice(max(stop - 300, 0), min(stop + 24, z.size)), _stop_design),
        (slice(0, min(stop, 400)), _impact_model(G, int(rng.choice([2, 4])))),
    )
    for window, design in cases:
        tw, zw = t[window], z[window]
        joins = tw[2:-2]
        costs = []
        for join in joins:
            matrix, known = design(tw - join)
            coef, *_ = np.linalg.lstsq(matrix, zw - known, rcond=None)
            costs.append(float(np.sum((zw - known - matrix @ coef) ** 2)))
        by_join = dict(zip(joins.tolist(), costs, strict=True))
        chosen = _grid_minimum(tw, zw, design, joins, by_join.__getitem__)
        assert chosen == int(np.argmin(costs))


def test_the_grid_ranks_by_the_cost_where_its_bounds_cannot_tell() -> None:
    """``_grid_minimum`` takes the bounds as bounds only: a candidate whose cost lies far above
    its bound (as lstsq's rank cut can put it) loses to the next one."""
    t, z, _ = constant_drag_track(3.0, 0.0)
    stop = int(np.argmax(np.diff(z) <= 0.0))
    tw, zw = t[stop - 300 : stop + 24], z[stop - 300 : stop + 24]
    joins = tw[2:-2]
    bounds = _grid_costs(tw, zw, _stop_design, joins)[0]
    first, second = np.argsort(bounds)[:2]
    raised = {float(joins[first]): bounds[second] * 2.0 + 1.0}

    def cost(join: float) -> float:
        return raised.get(float(join), float(bounds[int(np.flatnonzero(joins == join)[0])]))

    assert _grid_minimum(tw, zw, _stop_design, joins, cost) == second
