"""Kinematics and pair analysis against exact inputs, and the pairing's invariances."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from granular_impact.drag import (
    energy_regression,
    integral_of_drag,
    pair_ratio,
    usable_pairs,
)
from granular_impact.kinematics import (
    KinematicsError,
    kinematics,
    smooth_derivatives,
)
from granular_impact.settings import DragConfig, SmoothingConfig

from .conftest import run_cli

MASS = 0.101
G = 9.81


def _h(z: np.ndarray) -> np.ndarray:
    """A depth-dependent drag (kg/m): a cone-like rise then a plateau."""
    return 2.0 * np.minimum(z / 0.02, 1.0) ** 2 + 0.3


def _f(z: np.ndarray) -> np.ndarray:
    return 120.0 * z


def _exact_energy(k_i: float, z: np.ndarray) -> np.ndarray:
    """K(z) from dK/dz = m g - f - (2/m) h K, integrated to machine precision."""
    sol = solve_ivp(
        lambda zz, k: MASS * G - _f(zz) - 2.0 / MASS * _h(zz) * k,
        (0, z[-1]),
        [k_i],
        t_eval=z,
        rtol=1e-12,
        atol=1e-14,
        method="DOP853",
    )
    return sol.y[0]


def test_integral_of_drag_from_exact_energies() -> None:
    z = np.arange(0, 301) * 2e-4  # 0..6 cm on the 0.02 cm grid
    k_i = np.array([0.4, 0.9, 1.5, 2.0])
    energies = np.array([_exact_energy(k, z) for k in k_i])
    energies[energies <= 0] = np.nan
    table, stats = integral_of_drag(energies, k_i, MASS, DragConfig())
    truth = np.interp(
        table["z_cm"] / 100,
        z,
        np.concatenate([[0], np.cumsum(0.5 * (_h(z[1:]) + _h(z[:-1])) * np.diff(z))]),
    )
    deep = table["z_cm"] > 0.2
    rel = np.abs(table["int_h_kg"][deep] - truth[deep]) / truth[deep]
    assert rel.max() < 1e-3
    assert stats["pairs_used"] == 6 and stats["pairs_dropped_ill_conditioned"] == 0


@settings(max_examples=40, deadline=None)
@given(
    ka=st.floats(0.05, 3.0),
    kb=st.floats(0.05, 3.0),
    scale=st.floats(1e-3, 1e3),
    profile=st.lists(st.floats(0.0, 1.0), min_size=5, max_size=5),
)
def test_pairing_is_symmetric_and_unit_free(ka, kb, scale, profile) -> None:
    if abs(ka - kb) < 1e-3:
        return
    k_a = ka * np.array(profile)
    k_b = kb * np.array(profile[::-1])
    forward = pair_ratio(k_a, ka, k_b, kb)
    assert np.allclose(forward, pair_ratio(k_b, kb, k_a, ka))
    assert np.allclose(forward, pair_ratio(scale * k_a, scale * ka, scale * k_b, scale * kb))


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.05, 3.0), min_size=2, max_size=8), st.floats(1e-2, 1e2))
def test_pair_selection_ignores_energy_unit(k_i, scale) -> None:
    k = np.array(k_i)
    assert usable_pairs(k, 0.2) == usable_pairs(scale * k, 0.2)


def test_equal_impact_energies_are_dropped_and_counted() -> None:
    kept, dropped = usable_pairs(np.array([1.0, 1.01, 2.0]), 0.2)
    assert kept == [(0, 2), (1, 2)] and dropped == 1


def _write_track(path: Path, t: np.ndarray, z_m: np.ndarray, quality=None) -> Path:
    pd.DataFrame(
        {
            "frame": np.arange(t.size),
            "t_s": t,
            "z_px": z_m * 2500,
            "z_cm": z_m * 100,
            "quality": quality if quality is not None else "ok",
        }
    ).to_csv(path, index=False)
    return path


def _constant_drag_track(v_i: float, t_i: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Exact track of constant f and b (eqs. 3 and 4), impact at t_i, 30 kHz."""
    f, b = 6.0, 2.0
    t = np.arange(-0.003, 0.1, 1 / 30000) + 1e-9
    z = np.empty_like(t)
    before = t < t_i
    tau = t[before] - t_i
    z[before] = v_i * tau + 0.5 * G * tau**2
    c = (f - MASS * G) / b
    w = b * np.sqrt(c) / MASS
    t_stop = np.arctan(v_i / np.sqrt(c)) / w
    z_stop = MASS / (2 * b) * np.log(1 + v_i**2 / c)
    tau = np.minimum(t[~before] - t_i, t_stop)
    z[~before] = MASS / b * np.log(np.cos(w * (t_stop - tau)) / np.cos(w * t_stop))
    return t, z, {"t_stop": t_stop, "z_stop": z_stop}


def test_events_from_an_exact_track(tmp_path: Path) -> None:
    t, z, truth = _constant_drag_track(3.0, 1.3e-5)
    path = _write_track(tmp_path / "track.csv", t, z)
    frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
    assert summary["t_impact_s"] == pytest.approx(1.3e-5, abs=1e-7)
    assert summary["v_i_m_s"] == pytest.approx(3.0, rel=1e-6)
    assert summary["t_stop_s"] == pytest.approx(truth["t_stop"], abs=1 / 30000)
    assert summary["z_stop_cm"] == pytest.approx(truth["z_stop"] * 100, abs=1e-4)
    without_contact = kinematics(path, MASS, 0.0, SmoothingConfig(), G)[1]
    assert without_contact["t_impact_s"] == pytest.approx(1.3e-5, abs=1 / 30000)
    assert list(frame.columns) == ["t_s", "z_cm", "v_m_s", "a_m_s2", "quality"]


def test_smoothing_is_exact_on_a_parabola() -> None:
    t = np.arange(3000) / 30000
    z = 0.5 - 2.0 * t + 4.0 * t**2
    z_s, v, a = smooth_derivatives(z, 1 / 30000, 12.0)
    assert np.allclose(v, -2.0 + 8.0 * t, atol=1e-6) and np.allclose(a, 8.0, atol=1e-3)


def test_gaps_are_refused_unless_allowed(tmp_path: Path) -> None:
    t, z, _ = _constant_drag_track(3.0, 0.0)
    quality = np.full(t.size, "ok", dtype=object)
    quality[500:505] = "lost"
    z[500:505] = np.nan
    path = _write_track(tmp_path / "gappy.csv", t, z, quality)
    with pytest.raises(KinematicsError, match=r"gappy.csv: 5 frames without a position"):
        kinematics(path, MASS, 0.0, SmoothingConfig(), G)
    frame, _ = kinematics(path, MASS, 0.0, SmoothingConfig(max_gap_frames=5), G)
    assert (frame["quality"].iloc[500:505] == "bridged").all()


def test_filter_wider_than_the_record_is_refused() -> None:
    with pytest.raises(KinematicsError, match="not shorter than the record"):
        smooth_derivatives(np.zeros(100), 1 / 30000, 100 / 5)


def test_command_line_kinematics_then_drag(tmp_path: Path) -> None:
    outputs, events = [], []
    for v_i in (1.5, 3.0, 4.5):
        t, z, _ = _constant_drag_track(v_i, 0.0)
        track = _write_track(tmp_path / f"track{v_i}.csv", t, z)
        out, event = tmp_path / f"run{v_i}.csv", tmp_path / f"events{v_i}.csv"
        done = run_cli(
            "kinematics", track, "--mass-kg", MASS, "--contact-cm", 0, "-o", out, "--events", event
        )
        assert done.returncode == 0, done.stderr
        outputs.append(out)
        events.append(event)
    drag_out = tmp_path / "drag.csv"
    done = run_cli("drag", *outputs, "--events", *events, "--mass-kg", MASS, "-o", drag_out)
    assert done.returncode == 0, done.stderr
    table = pd.read_csv(drag_out)
    deep = table[table["z_cm"] > 1.0]
    assert np.allclose(deep["int_h_kg"], 2.0 * deep["z_cm"] / 100, rtol=0.02)
    bad = run_cli("drag", *outputs, "--events", events[0], "--mass-kg", MASS, "-o", drag_out)
    assert bad.returncode == 2 and "no events for run(s)" in bad.stderr


def test_energy_regression_band_covers_the_truth() -> None:
    """Nine runs whose K(z) carry a run-to-run relative drag error (as the fluctuating bed gives)
    plus a velocity-noise term: the 2-sigma band holds the true K_p in about 95 % of draws."""
    rng = np.random.default_rng(7)
    k_i = np.array([0.06, 0.1, 0.16, 0.25, 0.4, 0.6, 0.9, 1.4, 2.0])
    kp_true, f_true = 0.5, 0.04
    inside = []
    for _ in range(2000):
        relative = 1.0 + 0.05 * rng.standard_normal(k_i.size)
        k = k_i * kp_true * relative - f_true + 2e-4 * rng.standard_normal(k_i.size)
        kp, error = energy_regression(k, k_i)
        inside.append(abs(kp - kp_true) <= 2.0 * error)
    coverage = float(np.mean(inside))
    print(f"\n2-sigma coverage of the regression band: {coverage:.3f}")
    assert 0.9 <= coverage <= 0.99


def test_energy_regression_is_exact_on_a_line_and_unit_free() -> None:
    k_i = np.array([0.3, 0.8, 1.1, 2.5])
    k = 0.37 * k_i - 0.05
    kp, error = energy_regression(k, k_i)
    assert kp == pytest.approx(0.37, rel=1e-12) and error == pytest.approx(0.0, abs=1e-12)
    assert energy_regression(1e3 * k, 1e3 * k_i)[0] == pytest.approx(kp, rel=1e-12)
    assert np.isnan(energy_regression(k[:2], k_i[:2])[1])
