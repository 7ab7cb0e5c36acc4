"""Inertial drag from pairs of runs: K(z), the pair ratio K_p, the integral of h dz and h(z).

With m z'' = m g - f(z) - h(z) z'^2, the kinetic energy K = m v^2 / 2 obeys the linear equation
dK/dz = m g - f(z) - (2 / m) h(z) K. Two runs of one intruder in one target share f and h, so
their difference decays as K_b - K_a = (K_b,i - K_a,i) exp(-(2/m) int_0^z h dz'): the ratio
K_p = (K_b - K_a) / (K_b,i - K_a,i) gives int h dz = -(m / 2) ln K_p without knowing f.
All runs of a group are combined at each depth by one least-squares line (``energy_regression``)
of which every pair's K_p is the two-run case.
"""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.ndimage import gaussian_filter1d
from scipy.optimize import isotonic_regression
from scipy.stats import norm, qmc
from scipy.stats import t as student_t

from granular_impact.analysis.config import DragConfig
from granular_impact.io.tables import check_numbers, read_table

#: The columns drag reads from each run's events and kinematics tables.
EVENT_COLUMNS = ("K_i_J", "v_i_m_s", "t_stop_s", "z_stop_cm")
KINEMATICS_COLUMNS = ("t_s", "z_cm", "v_m_s")
#: Two numbers that stand for one value (a group's masses, K_i_J and m v_i^2 / 2) agree to this
#: relative difference: the tables keep 10 significant digits (``io.outputs.write_csv``), which
#: moves m v_i^2 / 2 by at most 2e-9, while a typo in a mass's third digit moves it by 1e-2.
SAME_RTOL = 1.0e-6
#: A stop may lie this far (cm) beyond the deepest smoothed position of its run (the stop fit
#: reads the raw track; the two agree to a small fraction of a pixel).
STOP_REACH_CM = 1.0
#: What the bands hold: the coverage of +-2 sigma of a Gaussian.
TWO_SIGMA = 2.0 * norm.cdf(2.0) - 1.0
#: The whole-curve critical value is integrated over 2^12 - 1 points of a Sobol' net (not
#: random: no seed), which fixes it to about 1 %.
BAND_POINTS_LOG2 = 12


class DragError(ValueError):
    """Runs that cannot be paired; the message names the group or the file."""


def read_kinematics(path: str | Path) -> pd.DataFrame:
    """A run's kinematics table, its ``t_s``, ``z_cm`` and ``v_m_s`` checked finite."""
    path = Path(path)
    table = read_table(path, KINEMATICS_COLUMNS, DragError, "kinematics table")
    for column in KINEMATICS_COLUMNS:
        check_numbers(path, table, column, "finite", DragError)
    return table


def read_events(paths: list[Path], runs: list[str]) -> pd.DataFrame:
    """The events of ``runs`` from events tables (``run`` and EVENT_COLUMNS), indexed by run,
    in that order; each run must appear once, with K_i_J > 0, v_i_m_s > 0, z_stop_cm >= 0 and
    t_stop_s >= 0 or empty (still moving)."""
    tables = [read_table(p, ("run", *EVENT_COLUMNS), DragError, "events table") for p in paths]
    events = pd.concat(tables, ignore_index=True)
    events["run"] = events["run"].astype(str)
    where = ", ".join(map(str, paths))
    repeated = events["run"][events["run"].duplicated()]
    if len(repeated):
        raise DragError(f"{where}: run {repeated.iloc[0]!r} appears more than once")
    missing = [run for run in runs if run not in set(events["run"])]
    if missing:
        raise DragError(f"{where}: no events for run(s) {', '.join(missing)}")
    events = events.set_index("run").loc[runs].reset_index()
    check_numbers(Path(where), events, "K_i_J", ">", DragError)
    check_numbers(Path(where), events, "v_i_m_s", ">", DragError)
    check_numbers(Path(where), events, "z_stop_cm", ">=", DragError)
    check_numbers(Path(where), events[events["t_stop_s"].notna()], "t_stop_s", ">=", DragError)
    return events.set_index("run")


def check_impact_energies(
    events: pd.DataFrame, mass_kg: float | np.ndarray, where: str | Path, mass_key: str
) -> None:
    """Refuse events (indexed by run, from ``where``) whose K_i_J is not m v_i^2 / 2 within
    SAME_RTOL, with the mass ``mass_kg`` (one, or one per run) that ``mass_key`` gave.

    int h dz compares K_i with the m v^2 / 2 of each run's kinematics: a K_i from another mass,
    or edited, bends K_p, and int h dz comes out negative or tenfold without any other sign.
    """
    k_i = events["K_i_J"].to_numpy(dtype=float)
    v_i = events["v_i_m_s"].to_numpy(dtype=float)
    mass = np.broadcast_to(np.asarray(mass_kg, dtype=float), k_i.shape)
    expected = 0.5 * mass * v_i**2
    off = ~(np.abs(k_i - expected) <= SAME_RTOL * expected)
    if off.any():
        r = int(np.argmax(off))
        raise DragError(
            f"{where}: run {events.index[r]!r} has K_i_J = {k_i[r]:.10g} J, but m v_i^2 / 2 = "
            f"{expected[r]:.10g} J with its v_i_m_s = {v_i[r]:.10g} m/s and m = {mass[r]:.10g} kg "
            f"({mass_key}): K_i_J gives m = {2.0 * k_i[r] / v_i[r] ** 2:.6g} kg. Likely: "
            f"{mass_key} is not the mass the kinematics used, or K_i_J was edited"
        )


def energy_on_grid(
    kin: pd.DataFrame, mass_kg: float, k_i: float, t_stop: float, z_grid: np.ndarray
) -> np.ndarray:
    """K(z) = m v(z)^2 / 2 of one run on ``z_grid`` (m), from K_i at the surface; NaN past its
    stop or its record."""
    moving = (kin["t_s"] > 0.0) & ((kin["t_s"] <= t_stop) if np.isfinite(t_stop) else True)
    z = np.concatenate([[0.0], kin.loc[moving, "z_cm"].to_numpy() / 100.0])
    v = np.clip(kin.loc[moving, "v_m_s"].to_numpy(), 0.0, None)
    energy = np.concatenate([[k_i], 0.5 * mass_kg * v**2])
    z = np.maximum.accumulate(z)  # the smoothed track is monotonic while moving; make it so
    return np.interp(z_grid, z, energy, left=np.nan, right=np.nan)


def pair_ratio(k_a: np.ndarray, k_ai: float, k_b: np.ndarray, k_bi: float) -> np.ndarray:
    """K_p = (K_b - K_a) / (K_b,i - K_a,i): symmetric in the pair, free of the energy unit."""
    return (k_b - k_a) / (k_bi - k_ai)


def usable_pairs(k_i: np.ndarray, min_relative_dk: float) -> tuple[list[tuple[int, int]], int]:
    """Pairs whose impact energies differ enough to condition K_p, and how many were dropped.

    The error of K_p scales as 1 / |K_b,i - K_a,i|: pairs closer than ``min_relative_dk`` of
    their mean energy (and pairs of equal energy) are dropped from the pair curves; the
    regression weighs every run by itself.
    """
    kept, dropped = [], 0
    for a, b in combinations(range(k_i.size), 2):
        difference = abs(k_i[b] - k_i[a])
        # Equal energies leave K_p = 0 / 0 at every depth, even when min_relative_dk = 0.
        if difference > 0.0 and difference >= min_relative_dk * 0.5 * (k_i[a] + k_i[b]):
            kept.append((a, b))
        else:
            dropped += 1
    return kept, dropped


def energy_regression(
    energies: np.ndarray, k_i: np.ndarray, weights: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """K_p at every depth (column) from the runs that reach it, and the effective degrees of
    freedom of its scatter.

    Dividing K = K_i K_p - F by K_i gives y = K / K_i = K_p - F / K_i: a straight line in
    x = 1 / K_i whose intercept is K_p. The line through two runs is that pair's K_p, so the fit
    over all runs is the least-squares combination of the pairs. The drag fluctuations of a run
    shift its y by K_p times a relative error that does not grow with K_i, so the runs are
    equally weighted in y, apart from ``weights`` (runs, grid; 0 where a run is absent), which
    let a run fade out near its stop instead of leaving the fit at once. The degrees of freedom
    are Bell and McCaffrey's (Satterthwaite's for a leverage-corrected variance of the
    intercept): with nine runs about 5.7, not 7, because the slowest runs' leverage is high.
    K_p is NaN where fewer than two distinct K_i carry weight, the degrees of freedom where
    fewer than three do.
    """
    x = (1.0 / k_i)[:, None]
    y = np.where(weights > 0, energies / k_i[:, None], 0.0)
    s0 = weights.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        x_mean = (weights * x).sum(axis=0) / s0
        dx = x - x_mean
        sxx = (weights * dx**2).sum(axis=0)
        line = sxx > 1e-12 * s0 * (weights * x**2).sum(axis=0)  # two distinct x at least
        y_mean = (weights * y).sum(axis=0) / s0
        slope = (weights * dx * (y - y_mean)).sum(axis=0) / sxx
        kp = np.where(line, y_mean - slope * x_mean, np.nan)
        # Hat matrix of the weighted design and each run's weight on the intercept.
        root_w = np.sqrt(weights)
        hat = root_w[:, None] * root_w[None, :] * (1.0 / s0 + dx[:, None] * dx[None, :] / sxx)
        on_intercept = root_w * (1.0 / s0 - x_mean * dx / sxx)
        residual_maker = np.eye(k_i.size)[:, :, None] - hat
        leverage = np.einsum("iij->ij", hat)
        c = on_intercept / np.sqrt(1.0 - leverage)
        gram = c[:, None] * residual_maker * c[None, :]
        dof = np.einsum("iij->j", gram) ** 2 / (gram**2).sum(axis=(0, 1))
    enough = line & ((weights > 0).sum(axis=0) >= 3) & np.isfinite(dof)
    return kp, np.where(enough, dof, np.nan)


def pair_curves(
    energies: np.ndarray, k_i: np.ndarray, config: DragConfig
) -> tuple[list[tuple[int, int]], np.ndarray, int]:
    """The usable pairs (run indices), their K_p(z) (pairs, grid), NaN past each pair's first
    unusable depth, and how many ill-conditioned pairs were dropped."""
    pairs, dropped = usable_pairs(k_i, config.min_relative_dk)
    curves = np.full((len(pairs), energies.shape[1]), np.nan)
    for p, (a, b) in enumerate(pairs):
        ratio = pair_ratio(energies[a], k_i[a], energies[b], k_i[b])
        valid = np.isfinite(ratio) & (ratio > config.kp_cutoff)
        first_bad = np.argmin(valid) if not valid.all() else ratio.size  # K_p only decreases
        curves[p, :first_bad] = ratio[:first_bad]
    return pairs, curves, dropped


def fade_out(energies: np.ndarray, taper_cells: float) -> np.ndarray:
    """Weight of each run at each depth: 1, falling as (distance to its last depth / taper)^2
    to 0 there. A run leaving the fit at once would make int h dz jump; near its stop the
    smoothed velocity is also least accurate."""
    cells = np.arange(energies.shape[1])
    last = np.array([np.flatnonzero(np.isfinite(row)).max(initial=-1) for row in energies])
    if taper_cells <= 0:
        return np.where(cells[None, :] <= last[:, None], 1.0, 0.0)
    return np.clip((last[:, None] - cells[None, :]) / taper_cells, 0.0, 1.0) ** 2


def jackknife_deviations(replicates: np.ndarray, present: np.ndarray) -> np.ndarray:
    """Each run's delete-one deviation at each depth (runs, grid), scaled so that their squares
    sum to the jackknife variance; 0 where a run is absent, NaN where fewer than two runs are
    present. ``replicates`` (runs, grid) holds the estimate without each run, ``present``
    which runs the estimate used there."""
    use = present & np.isfinite(replicates)
    n = use.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(use, replicates, 0.0).sum(axis=0) / n
        deviation = np.where(use, replicates - mean, 0.0) * np.sqrt((n - 1) / n)
    return np.where(n >= 2, deviation, np.nan)


def whole_curve_factor(deviations: np.ndarray, dof: np.ndarray) -> float:
    """How much wider than a pointwise band a band must be to hold a whole curve (sup-t).

    ``deviations`` (runs, grid) are the curve's jackknife deviations (``jackknife_deviations``),
    ``dof`` its degrees of freedom: the depths with a band are those with both. One group's
    errors are correlated in depth, and a pointwise band misses somewhere on a curve far more
    often than at one depth. The curve's error is drawn as the Gaussian process
    sum_r xi_r deviation_r(z) / se(z) (xi ~ N(0, 1) per run: each depth N(0, 1), the depths
    correlated as the jackknife says), and the TWO_SIGMA quantile c of its largest |value| over
    the depths is the whole curve's critical value; the factor is c / 2. Scaling Student's t
    band by it keeps the small-sample factor of each depth, and gives back the pointwise band
    on one depth. On simulated nine-run cone groups (tests/unit/test_drag.py) the factor is
    about 1.4; the band holds the whole curve in 92-97 % of them (nominal 95.45 %: t's heavier
    tails beyond 2 sigma are left out; taking t at c's level instead gives 98 %, with a band
    1.8 times the pointwise one) and at least 90 % of the depths in 99 %, against 74-81 % and
    91-94 % for the pointwise band.
    """
    se = np.sqrt((deviations**2).sum(axis=0))
    over = np.isfinite(se) & (se > 0.0) & np.isfinite(dof)
    if not over.any():
        return 1.0
    unit = deviations[:, over] / se[over]
    # A deterministic quadrature over the runs' multipliers; the net's first point (0) is dropped.
    net = qmc.Sobol(unit.shape[0], scramble=False).random_base2(BAND_POINTS_LOG2)[1:]
    largest = np.abs(norm.ppf(net) @ unit).max(axis=1)
    pointwise = float(norm.ppf(0.5 + 0.5 * TWO_SIGMA))
    # The largest |value| is at least any one depth's: the floor removes the quadrature's error
    # where the curve has one depth.
    return max(float(np.quantile(largest, TWO_SIGMA)) / pointwise, 1.0)


def drag_from_integral(int_h: np.ndarray, config: DragConfig) -> np.ndarray:
    """h(z) (kg/m): the depth derivative of int h dz, smoothed by a Gaussian of
    ``h_smoothing_cm``. The derivative is taken first and the ends held at their values, so a
    non-decreasing int h dz gives h >= 0 and the flat intruder's h does not dip at z = 0."""
    if int_h.size < 2:
        return np.full(int_h.size, np.nan)
    slope = np.gradient(int_h) / (config.dz_cm / 100.0)
    return gaussian_filter1d(slope, config.h_smoothing_cm / config.dz_cm, mode="nearest")


def curve_end(
    kp: np.ndarray, int_h: np.ndarray, band: np.ndarray, n_runs: np.ndarray, config: DragConfig
) -> tuple[int, str]:
    """Where int h dz ends (the number of depths kept) and why.

    It ends at the first depth where K_p is not above ``kp_cutoff``, where fewer than
    ``min_runs`` runs remain (a group smaller than that: where its first run leaves), or where
    the 2-sigma ``band`` exceeds ``max_band_fraction`` of int h dz, deeper than where the band
    is narrowest relative to it.
    """
    needed = min(config.min_runs, int(n_runs.max(initial=0)))
    with np.errstate(invalid="ignore"):
        tests = [
            (~(kp > config.kp_cutoff), f"K_p at drag.kp_cutoff = {config.kp_cutoff:g}"),
            (n_runs < needed, f"fewer than {needed} runs (drag.min_runs = {config.min_runs})"),
        ]
        relative = np.where(int_h > 0, band / int_h, np.nan)  # NaN band (two runs): no test
    # Near the surface a cone's int h dz is still ~0 while its band is not: the test starts where
    # the band is narrowest relative to int h dz.
    if np.isfinite(relative).any():
        past_best = np.arange(kp.size) >= np.nanargmin(relative)
        tests.append(
            (
                past_best & (relative > config.max_band_fraction),
                f"band above drag.max_band_fraction = {config.max_band_fraction:g}",
            )
        )
    end, why = kp.size, "the last run's stop"
    for failed, reason in tests:
        first = int(np.argmax(failed)) if failed.any() else kp.size
        if first < end:
            end, why = first, reason
    return end, why


def integral_of_drag(
    energies: np.ndarray, k_i: np.ndarray, mass_kg: float, config: DragConfig
) -> tuple[pd.DataFrame, dict]:
    """int h dz = -(m/2) ln K_p on the common grid with its band, h(z) with its band, and the
    pairs' K_p mean and spread (the reference's way of showing them).

    ``energies`` is (runs, grid) K(z), NaN where a run has stopped; ``k_i`` the impact
    energies. K_p comes from :func:`energy_regression` over the runs at each depth. int h dz is
    the non-decreasing least-squares fit (isotonic regression) to -(m/2) ln K_p, since h >= 0;
    h(z) its smoothed derivative. Their standard errors are jackknifed over runs (each run left
    out in turn, the whole curve redone). The 2-sigma bands hold the whole curve, not a depth
    at a time: Student's t on the effective degrees of freedom (the pointwise interval that
    holds the truth as often as +-2 sigma of a Gaussian, t = 2.55 at 5.7 for nine runs),
    widened by :func:`whole_curve_factor`. int h dz's band does not narrow with depth: its
    error accumulates what the shallower depths left. The curve ends as :func:`curve_end` says.

    What the band is: an interval for the mean law. Each run meets its own drag (the bed's
    collisions), and K_p is the regression's weighted mean of exp(-(2/m) int h_run dz) over the
    group's runs, the fast runs weighted most (nine runs from 6 cm to 2 m count as about 4.7).
    A group therefore recovers the drag its own runs met, which near a cone's tip (few
    correlation lengths integrated) can lie 15-25 % off the mean law over a centimetre. That
    is not a bias (exact trajectories of a cone, 200 groups of nine: mean error below 1 % at
    0.5-4 cm), but one group's errors are correlated in depth: a pointwise band left about 6 %
    of such groups with the truth inside on fewer than 90 % of their depths, hence a band for
    the whole curve.
    """
    _, pairs, dropped = pair_curves(energies, k_i, config)
    if not pairs.size:
        raise DragError(
            f"no usable pair among {k_i.size} runs (K_i = {np.round(k_i, 3)} J): a pair needs "
            f"impact energies that differ by at least drag.min_relative_dk = "
            f"{config.min_relative_dk:g} of their mean"
        )
    weights = fade_out(energies, config.taper_cm / config.dz_cm)
    present = weights > 0
    kp, dof = energy_regression(energies, k_i, weights)
    # Each run left out in turn; where a run is absent its replicate is the full estimate.
    left_out = np.array(
        [
            energy_regression(
                energies, k_i, np.where(np.arange(k_i.size)[:, None] == r, 0, weights)
            )[0]
            for r in range(k_i.size)
        ]
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        raw = -0.5 * mass_kg * np.log(kp)
        raw_left_out = -0.5 * mass_kg * np.log(left_out)
    deviations = jackknife_deviations(raw_left_out, present)
    std = np.sqrt((deviations**2).sum(axis=0))
    n_runs = present.sum(axis=0)
    # The band holds every depth the curve can reach whatever its band (K_p above the cutoff,
    # enough runs): the depths a band-fraction end then cuts off are held too.
    reach, _ = curve_end(kp, raw, np.full(kp.size, np.nan), n_runs, config)
    t_factor = student_t.ppf(0.5 + 0.5 * TWO_SIGMA, dof)
    widen = whole_curve_factor(deviations[:, :reach], dof[:reach])
    band = np.fmax.accumulate(widen * t_factor * std)
    end, why = curve_end(kp, raw, band, n_runs, config)
    if end < 2:
        raise DragError(f"int h dz ends at the surface ({why}): no curve among {k_i.size} runs")
    int_h = isotonic_regression(raw[:end]).x
    h = drag_from_integral(int_h, config)
    h_left_out = np.array([drag_from_integral(curve[:end], config) for curve in raw_left_out])
    # h's errors decorrelate over its smoothing length, faster than int h dz's: its own factor.
    h_deviations = jackknife_deviations(h_left_out, present[:, :end])
    h_std = np.sqrt((h_deviations**2).sum(axis=0))
    h_band = whole_curve_factor(h_deviations, dof[:end]) * t_factor[:end] * h_std
    live = pairs[:, :end]
    table = pd.DataFrame(
        {
            "z_cm": np.arange(end) * config.dz_cm,
            "int_h_kg": int_h,
            "int_h_std_kg": std[:end],
            "int_h_band_kg": band[:end],
            "n_runs": n_runs[:end],
            "dof": dof[:end],
            "h_kg_m": h,
            "h_std_kg_m": h_std,
            "h_band_kg_m": h_band,
            "kp": kp[:end],
            "kp_pairs_mean": _column_stat(live, np.nanmean),
            "kp_pairs_std": _column_stat(live, np.nanstd),
            "n_pairs": np.isfinite(live).sum(axis=0),
        }
    )
    stats = {
        "runs": int(k_i.size),
        "pairs": len(pairs) + dropped,
        "pairs_used": len(pairs),
        "pairs_dropped_ill_conditioned": dropped,
        "ends_at": why,
        "band_widening": widen,
    }
    return table, stats


def _column_stat(values: np.ndarray, stat) -> np.ndarray:
    """``stat`` over the rows of each column, NaN for an all-NaN column (without a warning)."""
    out = np.full(values.shape[1], np.nan)
    some = np.isfinite(values).any(axis=0)
    out[some] = stat(values[:, some], axis=0)
    return out


def group_drag(
    kinematics: list[pd.DataFrame], events: pd.DataFrame, mass_kg: float, config: DragConfig
) -> tuple[pd.DataFrame, dict]:
    """int h dz and h(z) of the runs of one intruder in one target.

    Parameters
    ----------
    kinematics
        Each run's kinematics table (``t_s``, ``z_cm``, ``v_m_s``, from impact), as the
        kinematics stage writes it.
    events
        One row per table, in the same order: ``K_i_J``, ``t_stop_s`` and ``z_stop_cm``.
    mass_kg
        The intruder's mass.
    config
        The ``drag`` section: depth grid, K_p cutoff, pair selection, h smoothing, fade-out.

    Returns
    -------
    table : pandas.DataFrame
        On the common depth grid: ``z_cm, int_h_kg, int_h_std_kg, n_runs, h_kg_m, kp,
        kp_pairs_mean, kp_pairs_std, n_pairs``.
    stats : dict
        How many runs and pairs there were, and how many pairs were dropped as ill-conditioned.

    Raises
    ------
    DragError
        No two runs have impact energies far enough apart to form a pair.
    """
    _, energies = energies_on_grid(kinematics, events, mass_kg, config.dz_cm)
    return integral_of_drag(energies, events["K_i_J"].to_numpy(), mass_kg, config)


def pair_table(
    z_grid: np.ndarray, energies: np.ndarray, events: pd.DataFrame, config: DragConfig
) -> pd.DataFrame:
    """What the int h dz of a group is made of: every run's K(z) and every usable pair's
    K_p(z) on the common depth grid (figure 5 draws them).

    ``z_grid`` and ``energies`` come from :func:`energies_on_grid`; ``events`` holds the runs'
    ``K_i_J``, indexed by run id. Returns ``z_cm``, a column ``K_J <run>`` per run and
    ``K_p <run a> <run b>`` per usable pair (empty where the run has stopped or the pair's K_p
    is below the cutoff).
    """
    runs = [str(run) for run in events.index]
    pairs, curves, _ = pair_curves(energies, events["K_i_J"].to_numpy(), config)
    columns = {"z_cm": 100.0 * z_grid}
    columns |= {f"K_J {run}": energy for run, energy in zip(runs, energies, strict=True)}
    columns |= {
        f"K_p {runs[a]} {runs[b]}": curve for (a, b), curve in zip(pairs, curves, strict=True)
    }
    return pd.DataFrame(columns)


def energies_on_grid(
    kinematics: list[pd.DataFrame], events: pd.DataFrame, mass_kg: float, dz_cm: float
) -> tuple[np.ndarray, np.ndarray]:
    """The common depth grid (m) down to the deepest stop and every run's K(z) on it (runs,
    grid), from the kinematics tables and their events (one row per table, in the same order)."""
    for run, frame, z_stop_cm in zip(events.index, kinematics, events["z_stop_cm"], strict=True):
        # The grid reaches the deepest stop: a stop beyond the run's own track is an error, and
        # would size the grid by it.
        reach = float(frame["z_cm"].max())
        if not z_stop_cm <= reach + STOP_REACH_CM:
            raise DragError(
                f"run {run!r}: z_stop_cm = {z_stop_cm:g} is deeper than its kinematics reach "
                f"({reach:g} cm)"
            )
    z_max_cm = float(np.nanmax(events["z_stop_cm"]))
    z_grid = np.arange(int(np.floor(z_max_cm / dz_cm)) + 1) * dz_cm / 100.0
    energies = np.array(
        [
            energy_on_grid(frame, mass_kg, float(row.K_i_J), float(row.t_stop_s), z_grid)
            for frame, row in zip(kinematics, events.itertuples(), strict=True)
        ]
    )
    return z_grid, energies
