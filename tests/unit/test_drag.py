"""The pair analysis against exact energies, the pairing's invariances, and the command line's
kinematics-then-drag chain on exact tracks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from granular_impact.analysis.config import DragConfig, SmoothingConfig
from granular_impact.analysis.drag import (
    energies_on_grid,
    energy_regression,
    group_drag,
    integral_of_drag,
    pair_ratio,
    pair_table,
    usable_pairs,
)
from granular_impact.analysis.kinematics import kinematics
from tests.helpers import MASS, G, constant_drag_track, run_cli, write_track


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
    assert rel.max() < 5e-4  # achieved 1.1e-4
    assert stats["pairs_used"] == 6 and stats["pairs_dropped_ill_conditioned"] == 0


@settings(max_examples=40, deadline=None)
@given(
    ka=st.floats(0.05, 3.0),
    kb=st.floats(0.05, 3.0),
    b=st.floats(0.2, 5.0),
    force=st.floats(1.5, 20.0),
)
def test_pair_ratio_cancels_the_static_force(ka, kb, b, force) -> None:
    """For a constant drag b, K(z) = (K_i + c) exp(-2 b z / m) - c whatever the static force
    f (c = m (f - m g) / 2 b): the pair ratio is exp(-2 b z / m), f and K_i gone."""
    if abs(ka - kb) < 0.05:
        return
    z = np.linspace(0.0, 0.05, 26)
    c = MASS * (force - MASS * G) / (2.0 * b)
    decay = np.exp(-2.0 * b * z / MASS)
    ratio = pair_ratio((ka + c) * decay - c, ka, (kb + c) * decay - c, kb)
    # Rounding of K_b - K_a over K_bi - K_ai at least 0.05 J apart: achieved 2.1e-14.
    np.testing.assert_allclose(ratio, decay, rtol=1e-13)


@settings(max_examples=30, deadline=None)
@given(st.lists(st.floats(0.05, 3.0), min_size=2, max_size=8), st.floats(1e-2, 1e2))
def test_pair_selection_ignores_energy_unit(k_i, scale) -> None:
    k = np.array(k_i)
    assert usable_pairs(k, 0.2) == usable_pairs(scale * k, 0.2)


def test_equal_impact_energies_are_dropped_and_counted() -> None:
    kept, dropped = usable_pairs(np.array([1.0, 1.01, 2.0]), 0.2)
    assert kept == [(0, 2), (1, 2)] and dropped == 1


def test_command_line_kinematics_then_drag(tmp_path: Path) -> None:
    outputs, events = [], []
    for v_i in (1.5, 3.0, 4.5):
        t, z, _ = constant_drag_track(v_i, 0.0)
        track = write_track(tmp_path / f"track{v_i}.csv", t, z)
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
    rel = np.abs(deep["int_h_kg"] / (2.0 * deep["z_cm"] / 100) - 1)
    print(f"\nworst relative error of int h dz below 1 cm: {rel.max():.2e}")
    assert rel.max() < 0.01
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


def test_int_h_band_covers_the_truth() -> None:
    """``integral_of_drag`` on nine runs of a constant drag b, each run's b off by 5 % (the
    fluctuating bed) plus 2e-4 J of noise: the 2-sigma band of int h dz holds b z in about 95 %
    of draws at 0.5 and 1 cm. Achieved 0.933; the plain mean of the pairs' K_p gives 0.998 with
    their spread as its error and 0.75 with its standard error (the pairs share runs)."""
    rng = np.random.default_rng(3)
    b, force = 2.0, 6.0
    z = np.arange(0, 201) * 2e-4  # 0-4 cm on the 0.02 cm grid
    k_i = np.array([0.06, 0.1, 0.16, 0.25, 0.4, 0.6, 0.9, 1.4, 2.0])
    inside = []
    for _ in range(150):
        drag = b * (1.0 + 0.05 * rng.standard_normal(k_i.size))
        c = MASS * (force - MASS * G) / (2.0 * drag)
        energies = (k_i + c)[:, None] * np.exp(-2.0 * drag[:, None] * z / MASS) - c[:, None]
        energies += 2e-4 * rng.standard_normal(energies.shape)
        energies[energies <= 0] = np.nan
        table, _ = integral_of_drag(energies, k_i, MASS, DragConfig())
        for depth_cm in (0.5, 1.0):
            row = table.iloc[int(round(depth_cm / 0.02))]
            inside.append(abs(row["int_h_kg"] - b * depth_cm / 100) <= 2 * row["int_h_std_kg"])
    coverage = float(np.mean(inside))
    print(f"\n2-sigma coverage of int h dz: {coverage:.3f}")
    assert 0.88 <= coverage <= 0.985  # 300 samples: the coverage scatters by 1.4 %


def test_energy_regression_is_exact_on_a_line_and_unit_free() -> None:
    k_i = np.array([0.3, 0.8, 1.1, 2.5])
    k = 0.37 * k_i - 0.05
    kp, error = energy_regression(k, k_i)
    assert kp == pytest.approx(0.37, rel=1e-12) and error == pytest.approx(0.0, abs=1e-12)
    assert energy_regression(1e3 * k, 1e3 * k_i)[0] == pytest.approx(kp, rel=1e-12)
    assert np.isnan(energy_regression(k[:2], k_i[:2])[1])


def test_pair_table_holds_every_run_and_every_usable_pair(tmp_path: Path) -> None:
    """The table figure 5 draws: K(z) of each run from its K_i, and the K_p of each pair kept,
    which for a constant drag b is exp(-2 b z / m) whatever f is (here b = 2 kg/m)."""
    tables, rows = [], []
    for v_i in (1.5, 1.55, 3.0, 4.5):
        t, z, _ = constant_drag_track(v_i, 0.0)
        path = write_track(tmp_path / f"run{v_i}.csv", t, z)
        frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
        tables.append(frame)
        rows.append({"run": f"run{v_i}", **summary})
    events = pd.DataFrame(rows).set_index("run")
    config = DragConfig()
    z_grid, energies = energies_on_grid(tables, events, MASS, config.dz_cm)
    pairs = pair_table(z_grid, energies, events, config)
    energies = [column for column in pairs if column.startswith("K_J ")]
    assert energies == [f"K_J {run}" for run in events.index]
    # K = (K_i + c) exp(-2 b z / m) - c with c = m (f - m g) / (2 b), f = 6 N: away from the
    # surface, where the smoothing window still straddles the impact.
    f, b, z = 6.0, 2.0, pairs["z_cm"].to_numpy() / 100
    c = MASS * (f - MASS * G) / (2 * b)
    worst_k = 0.0
    for run, k_i in events["K_i_J"].items():
        energy = pairs[f"K_J {run}"].to_numpy()
        exact = (k_i + c) * np.exp(-2 * b * z / MASS) - c
        deep = (z > 0.003) & np.isfinite(energy) & (exact > 0.05 * k_i)
        worst_k = max(worst_k, float(np.max(np.abs(energy[deep] / exact[deep] - 1))))
    print(f"\nlargest relative error of K(z) from 0.3 cm on: {worst_k:.2e}")
    kp = [column for column in pairs if column.startswith("K_p ")]
    _, stats = group_drag(tables, events, MASS, config)
    assert len(kp) == stats["pairs_used"] == 5  # 1.5 and 1.55 m/s are too close to pair
    worst = 0.0
    for column in kp:
        run_a, run_b = column.split()[1:]
        k_a, k_b = pairs[f"K_J {run_a}"], pairs[f"K_J {run_b}"]
        ratio = pair_ratio(k_a, events.loc[run_a, "K_i_J"], k_b, events.loc[run_b, "K_i_J"])
        kept = pairs[column].notna().to_numpy()
        assert kept[:50].all() and (pairs[column][kept] > config.kp_cutoff).all()
        assert np.allclose(pairs[column][kept], ratio[kept], rtol=1e-12)
        deep = kept & (z > 0.003)
        exact = np.exp(-2 * b * z[deep] / MASS)
        worst = max(worst, float(np.max(np.abs(pairs[column][deep] / exact - 1))))
    print(f"largest relative error of K_p against exp(-2 b z / m), same depths: {worst:.2e}")
    # Achieved 3.8e-3 and 1.6e-3 (the smoothing window straddling the stop).
    assert worst_k < 0.015 and worst < 8e-3
