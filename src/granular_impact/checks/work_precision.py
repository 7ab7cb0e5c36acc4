"""Work-precision of the forward model: error of each integrator setting against its cost.

Three problems, all through ``experiment.forces.integrate``:

- constant f = F and h = b, against the closed forms of z_stop and t_stop (eq. 3 and 4);
- f = k z with constant h, against the closed form of v^2(z), its root z_stop and t_stop;
- drops of the virtual experiment (drag table with fluctuations, packing, floor), against a
  high-accuracy reference integration of the same drops.

The cost is the number of force-law evaluations (``Trajectory.rhs_evaluations``): it is
deterministic, so the stage's outputs are reproducible; ``benchmarks/integrators.py`` prints
wall times beside it.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.integrate import quad
from scipy.optimize import brentq

from granular_impact.analysis.collapse import t_stop_law, z_stop_law
from granular_impact.checks.config import CheckParams
from granular_impact.experiment.campaign import plan
from granular_impact.experiment.forces import DepthProfile, Floor, Trajectory, integrate
from granular_impact.experiment.synthesis import (
    force_law,
    realise,
    run_profile,
    run_streams,
    simulate,
)
from granular_impact.geometry import Intruder

#: atol (m) of a grid setting per unit of its rtol: 1e-12 m at the default rtol 1e-8.
ATOL_PER_RTOL_M = 1.0e-4
#: The closed-form problems use the flat 3.8 cm intruder in sand dropped from 2 m.
CLOSED_FORM_INTRUDER = (0.0, 3.8)
CLOSED_FORM_TARGET = "sand"
CLOSED_FORM_HEIGHT_M = 2.0
CONSTANT_F_N = 5.0
#: Times (s after impact) at which trajectories of the full model are compared.
SAMPLE_TIMES_S = np.linspace(0.0, 0.1, 3001)
#: A floor nothing in the closed-form problems reaches (their laws hold at every depth).
NO_FLOOR = Floor(1.0e3, 1.0e7, 200.0)


@dataclass(frozen=True)
class Setting:
    """One integrator configuration."""

    method: str
    rtol: float
    atol_m: float

    @classmethod
    def on_grid(cls, method: str, rtol: float) -> Setting:
        return cls(method, rtol, rtol * ATOL_PER_RTOL_M)


@dataclass(frozen=True)
class Problem:
    """A work-precision problem: ``solve`` integrates its drops, ``error`` scores them."""

    name: str
    error_label: str
    solve: Callable[[Setting], list[Trajectory]]
    error: Callable[[list[Trajectory]], float]


def closed_form_inputs(params: CheckParams) -> tuple[float, float, float, float, float]:
    """(m, g, h, k, v_i) of the flat intruder in sand: h = rho w^2 C, f = k z."""
    mass = params.intruder.mass_kg
    law = force_law(params, Intruder(*CLOSED_FORM_INTRUDER, mass), CLOSED_FORM_TARGET)
    depth = 0.05
    g = params.constants.g_m_s2
    k = float(law.static(depth)) / depth
    return mass, g, float(law.drag(depth)), k, float(np.sqrt(2.0 * g * CLOSED_FORM_HEIGHT_M))


def spring_stop(m: float, g: float, h: float, k: float, v_i: float) -> tuple[float, float]:
    """Closed-form z_stop and t_stop for f = k z and constant h.

    v^2 = alpha + beta z + (v_i^2 - alpha) exp(-2 h z / m) with beta = -k / h and
    alpha = (m / 2h)(2g + k / h); z_stop is its root, t_stop = int_0^z_stop dz / v.
    """
    alpha, beta = m / (2.0 * h) * (2.0 * g + k / h), -k / h

    def v2(z: float) -> float:
        return alpha + beta * z + (v_i**2 - alpha) * np.exp(-2.0 * h * z / m)

    z_hi = (abs(alpha) + abs(v_i**2 - alpha) + v_i**2) / -beta + 1e-3
    if not v_i > 0.0:
        raise ValueError(f"spring_stop needs an impact velocity > 0, got {v_i!r} m/s")
    z_stop = brentq(v2, 0.0, z_hi, xtol=1e-300, rtol=1e-15)
    # z = z_stop (1 - q^2) removes the 1/sqrt singularity of 1/v at the stop.
    t_stop = quad(
        lambda q: 2.0 * z_stop * q / np.sqrt(abs(v2(z_stop * (1.0 - q * q)))),
        0.0,
        1.0,
        epsabs=0.0,
        epsrel=1e-12,
        limit=200,
    )[0]
    return float(z_stop), float(t_stop)


def spring_profile(h: float, k: float, depth_m: float = 1.0, dz_m: float = 0.01) -> DepthProfile:
    """h constant and f = k z, exact under the profile's linear interpolation to ``depth_m``."""
    z = np.arange(int(round(depth_m / dz_m)) + 1) * dz_m
    return DepthProfile(dz_m, np.full(z.size, h), k * z)


def constant_profile(b: float, force: float) -> DepthProfile:
    """h = b and f = force at every depth (the table is flat beyond its end)."""
    return DepthProfile(0.01, np.full(4, b), np.full(4, force))


def stop_error(traj: Trajectory, z_stop: float, t_stop: float) -> float:
    """Largest relative error of z_stop and t_stop."""
    return max(abs(traj.z_stop / z_stop - 1.0), abs(traj.t_stop / t_stop - 1.0))


def closed_form_problem(
    name: str, profile: DepthProfile, params: CheckParams, z_exact: float, t_exact: float
) -> Problem:
    """One drop of the closed-form intruder on ``profile``, scored against its exact stop."""
    m, g, _, _, v_i = closed_form_inputs(params)

    def solve(s: Setting) -> list[Trajectory]:
        return [integrate(profile, m, g, v_i, 1.0, NO_FLOOR, s.rtol, s.atol_m, s.method)]

    return Problem(
        name,
        r"rel. error of $z_{stop}$, $t_{stop}$",
        solve,
        lambda trajs: stop_error(trajs[0], z_exact, t_exact),
    )


def constant_problem(params: CheckParams) -> Problem:
    """Constant f = F and h = b against eq. 3 and 4."""
    m, g, b, _, v_i = closed_form_inputs(params)
    k_i = 0.5 * m * v_i**2
    z_exact = float(z_stop_law(k_i, b, CONSTANT_F_N, m, g))
    t_exact = float(t_stop_law(k_i, b, CONSTANT_F_N, m, g))
    name = f"constant f = {CONSTANT_F_N:g} N, h = {b:.4g} kg/m, v_i = {v_i:.2f} m/s"
    return closed_form_problem(name, constant_profile(b, CONSTANT_F_N), params, z_exact, t_exact)


def spring_problem(params: CheckParams) -> Problem:
    """f = k z with constant h against its closed form."""
    m, g, h, k, v_i = closed_form_inputs(params)
    z_exact, t_exact = spring_stop(m, g, h, k, v_i)
    name = f"f = k z, k = {k:.4g} N/m, h = {h:.4g} kg/m, v_i = {v_i:.2f} m/s"
    return closed_form_problem(name, spring_profile(h, k), params, z_exact, t_exact)


def experiment_problem(params: CheckParams, run_ids: list[str], reference: Setting) -> Problem:
    """Drops of the virtual experiment, each exactly as the synthesis performs it."""
    runs = {run.run_id: run for run in plan(params)}
    missing = [r for r in run_ids if r not in runs]
    if missing:
        raise ValueError(
            f"numerics.runs: {', '.join(missing)} not in campaign {params.synthesize.campaign!r}"
        )
    drops = []
    for run_id in run_ids:
        rng_scatter, rng_field, _, _ = run_streams(params.synthesize.seed, run_id)
        real = realise(runs[run_id], params, rng_scatter)
        drops.append((runs[run_id], real, run_profile(params, runs[run_id], real, rng_field)))

    def solve(s: Setting) -> list[Trajectory]:
        physics = dataclasses.replace(
            params.physics, integrator=s.method, rtol=s.rtol, atol_m=s.atol_m
        )
        with_setting = dataclasses.replace(params, physics=physics)
        return [simulate(with_setting, run, real, prof) for run, real, prof in drops]

    z_ref = [traj.position(SAMPLE_TIMES_S) for traj in solve(reference)]

    def error(trajs: list[Trajectory]) -> float:
        return max(
            float(np.max(np.abs(t.position(SAMPLE_TIMES_S) - zr)))
            for t, zr in zip(trajs, z_ref, strict=True)
        )

    return Problem(
        f"virtual experiment: {', '.join(run_ids)}; reference {reference.method} "
        f"rtol {reference.rtol:g}",
        r"max $|z - z_{ref}|$ (m), 0-0.1 s",
        solve,
        error,
    )


def work_precision(
    problem: Problem, methods: list[str], rtols: list[float], max_evaluations: int
) -> pd.DataFrame:
    """Error and cost of every method at every rtol, loosest first.

    Once a setting costs more than ``max_evaluations``, the tighter rtols of its method are
    skipped (a deterministic budget, unlike a wall-time one).
    """
    rows = []
    for method in methods:
        cost = 0
        for rtol in sorted(rtols, reverse=True):
            setting = Setting.on_grid(method, rtol)
            row = {"method": method, "rtol": rtol, "atol_m": setting.atol_m}
            if cost > max_evaluations:
                rows.append({**row, "evaluations": np.nan, "error": np.nan, "skipped": True})
                continue
            trajs = problem.solve(setting)
            cost = sum(t.rhs_evaluations for t in trajs)
            rows.append(
                {**row, "evaluations": cost, "error": problem.error(trajs), "skipped": False}
            )
    table = pd.DataFrame(rows)
    table["pareto"] = pareto_mask(table["evaluations"].to_numpy(), table["error"].to_numpy())
    return table


def pareto_mask(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """True where no other point is at most as costly and as inaccurate, and better in one."""
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    done = np.isfinite(cost) & np.isfinite(error)
    front = np.zeros(cost.size, dtype=bool)
    for i in np.flatnonzero(done):
        no_worse = done & (cost <= cost[i]) & (error <= error[i])
        better = (cost < cost[i]) | (error < error[i])
        front[i] = not np.any(no_worse & better)
    return front


def default_point(table: pd.DataFrame, default: Setting) -> pd.Series:
    """The row of the params.yaml integrator setting; it must be on the measured grid."""
    hit = table[
        (table["method"] == default.method)
        & np.isclose(table["rtol"], default.rtol, rtol=1e-9, atol=0.0)
        & np.isclose(table["atol_m"], default.atol_m, rtol=1e-9, atol=0.0)
    ]
    if hit.empty or bool(hit["skipped"].iloc[0]):
        raise ValueError(
            f"physics: the default {default.method} rtol {default.rtol:g} atol_m "
            f"{default.atol_m:g} is not on the numerics grid (numerics.methods, numerics.rtols, "
            f"atol_m = rtol * {ATOL_PER_RTOL_M:g})"
        )
    return hit.iloc[0]
