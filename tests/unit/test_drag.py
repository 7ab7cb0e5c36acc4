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
from scipy.ndimage import gaussian_filter1d
from scipy.stats import norm
from scipy.stats import t as student_t

from granular_impact.analysis.config import DragConfig, SmoothingConfig
from granular_impact.analysis.drag import (
    energies_on_grid,
    energy_regression,
    fade_out,
    group_drag,
    integral_of_drag,
    pair_ratio,
    pair_table,
    usable_pairs,
    whole_curve_factor,
)
from granular_impact.analysis.kinematics import kinematics, track_kinematics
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
            "kinematics",
            track,
            "--mass-kg",
            MASS,
            "--contact-row-px",
            0,
            "-o",
            out,
            "--events",
            event,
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


def _fluctuating_group(
    rng: np.random.Generator, k_i: np.ndarray, z: np.ndarray, kp_true: np.ndarray, f: float
) -> np.ndarray:
    """K(z) of runs whose drag integral carries its own accumulated fluctuation (a random walk
    in depth, as the bed's collisions give) and a little velocity noise."""
    walk = np.cumsum(rng.standard_normal((k_i.size, z.size)), axis=1) * 2e-3
    return (
        k_i[:, None] * kp_true * np.exp(walk)
        - f * z / z[-1]
        + 2e-5 * rng.standard_normal((k_i.size, z.size))
    )


def test_int_h_band_holds_the_truth_at_the_gaussian_two_sigma_rate() -> None:
    """Nine runs as in the paper campaign: Student's t on the effective degrees of freedom
    (the band's pointwise part) holds the true int h dz at least as often as +-2 sigma would
    (95.45 %); the plain +-2 jackknife errors, on about 5.7 degrees of freedom, less often. The
    band, for the whole curve, is no narrower than its pointwise part."""
    rng = np.random.default_rng(7)
    k_i = np.array([0.06, 0.1, 0.16, 0.25, 0.4, 0.6, 0.9, 1.4, 2.0])
    z = np.arange(60) * 2e-4
    kp_true = np.exp(-2.0 * 2.0 * z / MASS)
    config = DragConfig(max_band_fraction=1e9)
    inside, inside_plain = [], []
    for _ in range(400):
        table, _ = integral_of_drag(
            _fluctuating_group(rng, k_i, z, kp_true, 0.02), k_i, MASS, config
        )
        last = table.iloc[-1]
        pointwise = student_t.ppf(norm.cdf(2.0), last["dof"]) * last["int_h_std_kg"]
        assert last["int_h_band_kg"] >= pointwise * (1.0 - 1e-12)
        error = abs(last["int_h_kg"] - 2.0 * z[table.index[-1]])
        inside.append(error <= pointwise)
        inside_plain.append(error <= 2.0 * last["int_h_std_kg"])
    coverage, plain = float(np.mean(inside)), float(np.mean(inside_plain))
    print(f"\n2-sigma coverage: {coverage:.3f} (plain 2 x jackknife error: {plain:.3f})")
    # The nominal 95.45 % at least (conservative here: the runs' scatter in y is homoscedastic,
    # where a jackknife overstates the error), the plain band below it.
    assert 0.95 <= coverage <= 0.998
    assert plain < coverage


def test_a_one_depth_band_is_students_t_on_the_jackknife_error() -> None:
    """With one depth past the surface the whole-curve factor is 1, so the band is exactly the
    pointwise 2-sigma interval: Student's t at 95.45 % on the effective degrees of freedom times
    the jackknife error (to the factor's quadrature, 1 %). A band widened or narrowed by a
    constant factor fails here, where a coverage rate over random groups barely moves."""
    rng = np.random.default_rng(11)
    k_i = np.array([0.06, 0.1, 0.16, 0.25, 0.4, 0.6, 0.9, 1.4, 2.0])
    z = np.array([0.0, 2e-4])
    energies = (
        k_i[:, None]
        * np.exp(-2.0 * 2.0 * z / MASS)
        * (1.0 + [0.0, 0.02] * rng.standard_normal((k_i.size, 2)))
    )
    config = DragConfig(max_band_fraction=1e9, taper_cm=0.0)  # no fade: both depths weighed
    table, _ = integral_of_drag(energies, k_i, MASS, config)
    deep = table.iloc[1]
    pointwise = student_t.ppf(norm.cdf(2.0), deep["dof"]) * deep["int_h_std_kg"]
    assert deep["int_h_band_kg"] == pytest.approx(pointwise, rel=0.01)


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
    energies = np.column_stack([0.37 * k_i - 0.05, 0.2 * k_i - 0.01])
    weights = np.ones_like(energies)
    kp, dof = energy_regression(energies, k_i, weights)
    assert kp == pytest.approx([0.37, 0.2], rel=1e-12)
    assert np.all(dof > 1.0) and np.all(dof < k_i.size - 2 + 1e-9)
    assert energy_regression(1e3 * energies, 1e3 * k_i, weights)[0] == pytest.approx(kp, rel=1e-12)
    two = energy_regression(energies[:2], k_i[:2], weights[:2])
    assert two[0] == pytest.approx(kp, rel=1e-12) and np.isnan(two[1]).all()


def _staggered_group(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Eight runs stopping one after another, with a drag noisy enough that -(m/2) ln K_p
    decreases in places; returns K_i, K(z) and the number of runs still moving at each depth."""
    rng = np.random.default_rng(seed)
    k_i = np.geomspace(0.1, 2.0, 8)
    z = np.arange(400) * 2e-4
    energies = _fluctuating_group(rng, k_i, z, np.exp(-2.0 * 1.0 * z / MASS), 0.01)
    stops = np.linspace(100, 399, k_i.size).astype(int)
    for run, stop in enumerate(stops):
        energies[run, stop:] = np.nan
    return k_i, energies, (np.isfinite(energies)).sum(axis=0)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_int_h_never_decreases_and_ends_where_too_few_runs_remain(seed: int) -> None:
    k_i, energies, _ = _staggered_group(seed)
    config = DragConfig(min_runs=5, max_band_fraction=1e9, taper_cm=0.0)
    raw = -0.5 * MASS * np.log(energy_regression(energies, k_i, np.isfinite(energies) * 1.0)[0])
    assert (np.diff(raw[np.isfinite(raw)]) < 0).any()  # the estimate itself decreases in places
    table, stats = integral_of_drag(energies, k_i, MASS, config)
    assert (np.diff(table["int_h_kg"]) >= 0).all() and (table["h_kg_m"] >= 0).all()
    # It ends at the first depth where only four runs move.
    moving = (np.isfinite(energies)).sum(axis=0)
    assert len(table) == int(np.argmax(moving < 5)) and table["n_runs"].min() == 5
    assert "drag.min_runs" in stats["ends_at"]


def test_int_h_ends_where_its_band_is_too_wide() -> None:
    k_i, energies, _ = _staggered_group(4)
    loose = integral_of_drag(energies, k_i, MASS, DragConfig(min_runs=3, max_band_fraction=1e9))[0]
    relative = loose["int_h_band_kg"] / loose["int_h_kg"]
    table, stats = integral_of_drag(
        energies, k_i, MASS, DragConfig(min_runs=3, max_band_fraction=0.2)
    )
    end = len(table)
    assert end < len(loose) and relative.iloc[end] > 0.2
    assert (relative.iloc[int(np.nanargmin(relative)) : end] <= 0.2).all()
    assert "drag.max_band_fraction" in stats["ends_at"]


def test_flat_intruder_h_does_not_dip_at_the_surface() -> None:
    """A constant h from z = 0 (the flat intruder) stays constant to the first grid point."""
    z = np.arange(0, 301) * 2e-4
    k_i = np.array([0.4, 0.9, 1.5, 2.0])
    phi = 0.02  # J
    energies = (k_i[:, None] + phi) * np.exp(-2.0 * 2.0 * z / MASS) - phi
    table, _ = integral_of_drag(energies, k_i, MASS, DragConfig())
    assert np.allclose(table["h_kg_m"], 2.0, rtol=1e-3)


def test_h_at_the_surface_from_exact_flat_drops() -> None:
    """h(z = 0) through kinematics and drag, from four exact drops of constant b = 2 kg/m (the
    impact between frames): within 0.5 kg/m of b (achieved 2.26; a window across the impact, or
    a free parabola at the penetration's start, gave 2.93)."""
    tables, rows = [], []
    for v_i in (1.5, 3.0, 4.5, 6.0):
        t, z, _ = constant_drag_track(v_i, 1.1e-5)
        frame, summary = track_kinematics(
            t, z, np.zeros(t.size, dtype=bool), MASS, 0.0, SmoothingConfig(), G, 0.0, "exact"
        )
        tables.append(frame)
        rows.append(summary)
    table, _ = group_drag(tables, pd.DataFrame(rows), MASS, DragConfig())
    assert table["z_cm"].iloc[0] == 0.0
    assert table["h_kg_m"].iloc[0] == pytest.approx(2.0, abs=0.5)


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
    assert worst_k < 5e-3 and worst < 3e-3


#: Nine impact energies of the paper campaign's drops (6 cm to 2 m) and a cone of slope 1 and
#: width 3.8 cm in sand: h = C rho w_eff^2 / (1 + s^2) with w_eff = min(2 z / s, w), a static
#: force saturating over 2.5 cm; the tip ends at 1.9 cm.
_TIP_K_I = MASS * G * np.array([6, 10, 16, 25, 40, 60, 90, 140, 200]) / 100.0
_TIP_DZ = 1e-4
_TIP_Z = np.arange(701) * _TIP_DZ
_TIP_W = np.minimum(2.0 * _TIP_Z, 0.038)
_TIP_H = 2100.0 * 0.8 / 2.0 * _TIP_W**2
_TIP_F = 8.8 * 2100.0 * G * 0.025 * 1.6 * _TIP_W**2 * -np.expm1(-_TIP_Z / 0.025)


def _cumulative(y: np.ndarray) -> np.ndarray:
    return np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * _TIP_DZ)])


def _tip_group(
    rng: np.random.Generator, fluctuation: float, packing: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact K(z) of nine runs on the 0.02 cm grid (NaN past each stop) and the factor
    exp(-(2/m) int h_run dz) of the drag each run met. Each run has its own packing (scaling h
    and f) and its own log-normal drag field of relative std ``fluctuation`` with a 3 mm
    (ten grains) correlation, the virtual bed's sporadic collisions."""
    energies, decays = [], []
    sigma = np.sqrt(np.log1p(fluctuation**2))
    for k_i in _TIP_K_I:
        density = 1.0 + packing * rng.standard_normal()
        # A unit-variance Gaussian field correlated as exp(-dz^2 / (2 (3 mm)^2)), made log-normal.
        cells = 3e-3 / _TIP_DZ / 2**0.5
        gauss = gaussian_filter1d(rng.standard_normal(_TIP_Z.size), cells, mode="wrap")
        gauss *= np.sqrt(2.0 * np.sqrt(np.pi) * cells)
        drag = density * _TIP_H * np.exp(sigma * gauss - 0.5 * sigma**2)
        decay = np.exp(-2.0 / MASS * _cumulative(drag))
        energy = decay * (k_i - _cumulative((density * _TIP_F - MASS * G) / decay))
        if (energy <= 0).any():
            energy[np.argmax(energy <= 0) :] = np.nan
        energies.append(energy[::2])
        decays.append(decay[::2])
    return np.array(energies), np.array(decays)


def test_a_cone_tip_group_recovers_the_drag_its_runs_met_without_bias() -> None:
    """The paper campaign's tip misses in sand, s = 1, w = 3.8 cm (int h dz 12-22 % low at 1-2 cm,
    from the truth's exact trajectories as from the tracks) are the drag fields of its nine
    runs, not a bias of the pair method.

    Without fluctuations the method is exact in the tip, and the packing scatter alone (f no
    longer cancels exactly in a pair) moves int h dz by under 3 %. With each run's drag field,
    int h dz is, within 3 % of itself, the regression's own weighted mean of the drag the nine
    runs met (the intercept weights favour the fast runs: about 4.7 effective runs of nine), so
    a group can sit 15-25 % off the mean law; over a hundred groups the error has no mean
    beyond its standard error (no Jensen bias from ln), and the band holds the truth at a depth
    at least as often as +-2 sigma would. One group's errors are correlated over the length of
    its drag fields' accumulated deficit, so its depths are not independent trials: a pointwise
    band kept the truth on fewer than 90 % of the depths of 6-9 % of such groups, the
    whole-curve band (``whole_curve_factor``) of about 1 %.
    """
    rng = np.random.default_rng(3)
    truth = _cumulative(_TIP_H)[::2]
    tip = slice(50, 101)  # 1-2 cm
    config = DragConfig()
    exact = integral_of_drag(_tip_group(rng, 0.0, 0.0)[0], _TIP_K_I, MASS, config)[0]
    assert np.abs(exact["int_h_kg"][tip] / truth[tip] - 1.0).max() < 1e-3
    packed = integral_of_drag(_tip_group(rng, 0.0, 0.01)[0], _TIP_K_I, MASS, config)[0]
    assert np.abs(packed["int_h_kg"][tip] / truth[tip] - 1.0).max() < 0.03

    errors, inside, coverage, whole, worst = [], [], [], [], 0.0
    for _ in range(100):
        energies, decays = _tip_group(rng, 0.25, 0.01)
        table, _ = integral_of_drag(energies, _TIP_K_I, MASS, config)
        n = len(table)
        if n <= tip.stop:  # a band too wide near the surface ends the curve there (1 in 100)
            continue
        recovered, band = table["int_h_kg"].to_numpy(), table["int_h_band_kg"].to_numpy()
        weights = fade_out(energies[:, :n], config.taper_cm / config.dz_cm)
        met = (
            -0.5
            * MASS
            * np.log(energy_regression(_TIP_K_I[:, None] * decays[:, :n], _TIP_K_I, weights)[0])
        )
        assert np.abs(recovered[tip] / met[tip] - 1.0).max() < 0.03
        error = recovered - truth[:n]
        errors.append(error[tip] / truth[tip])
        inside.append(np.abs(error[tip]) <= band[tip])
        deep = table["z_cm"].to_numpy() >= 1.0  # as validation.drag_errors scores it
        coverage.append(np.mean(np.abs(error[deep]) <= band[deep]))
        whole.append(np.all(np.abs(error[1:]) <= band[1:]))
        worst = min(worst, float(np.min(errors[-1])))
    errors, coverage = np.array(errors), np.array(coverage)
    standard_error = errors.std(axis=0) / np.sqrt(len(errors))
    assert np.all(np.abs(errors.mean(axis=0)) < 3.0 * standard_error + 0.005)
    assert np.mean(inside) >= 0.94 and worst < -0.15
    print(
        f"\ngroups below 90 % of depths: {np.mean(coverage < 0.9):.3f}, whole curve held in "
        f"{np.mean(whole):.3f}"
    )
    # Achieved: 1.1 % of the groups below 90 %, the whole curve held in 96.6 % (nominal 95.45 %);
    # the pointwise band: 7.0 % and 81 %.
    assert np.mean(coverage < 0.9) <= 0.03 and np.mean(whole) >= 0.88


def test_whole_curve_factor_between_one_depth_and_independent_depths() -> None:
    """The sup-t factor: 1 for one depth or for depths whose errors are one (the pointwise band),
    Sidak's for k independent depths ((2 Phi(c) - 1)^k = 95.45 %, c / 2 = 1.26 for k = 4)."""
    dof = np.full(4, 5.7)
    one = np.zeros((9, 4))
    one[0] = 1.0
    assert whole_curve_factor(one[:, :1], dof[:1]) == 1.0
    assert whole_curve_factor(one * np.array([1.0, 2.0, 3.0, 4.0]), dof) == 1.0
    independent = np.zeros((9, 4))
    independent[[0, 2, 4, 6], [0, 1, 2, 3]] = 0.3  # orthogonal: uncorrelated depths
    sidak = norm.ppf(0.5 + 0.5 * (2.0 * norm.cdf(2.0) - 1.0) ** 0.25) / 2.0
    assert whole_curve_factor(independent, dof) == pytest.approx(sidak, rel=0.02)
    # Depths without a band (no degrees of freedom, no error) are not counted.
    assert whole_curve_factor(independent, np.array([5.7, np.nan, np.nan, np.nan])) == 1.0
