"""Error against run time of the solve_ivp methods on the penetration equation.

    PYTHONPATH=src python benchmarks/integrators.py [params.yaml]

m z'' = m g - f(z) - h(z) z'^2 is integrated with RK45, DOP853, Radau, BDF and LSODA at
rtol 1e-6 ... 1e-12 (atol_m = rtol * 1e-4 m) on three cases:

(a) constant f = F and h = b, closed-form z_stop and t_stop;
(b) f = k z and constant h, closed-form v^2(z), its root z_stop and t_stop by quadrature;
(c) two runs of the virtual experiment (scatter and drag fluctuations included), against
    DOP853 at rtol 1e-13: max |z| difference over 3000 times in [0, 0.1] s.

Each table gives the median wall time of 3 repeats and the error, marks the Pareto front (no other
point is both faster and more accurate) and where the params.yaml default sits. A setting whose
first run takes more than 5 s is timed once and the tighter rtols of its method are skipped, as is
one whose cost, extrapolated from the looser rtols, exceeds 15 s. In (c) the reference agrees with
LSODA and DOP853 at rtol 1e-12 to ~1e-10 m: errors below that are the reference's own.
"""

from __future__ import annotations

import dataclasses
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from granular_impact.campaign import plan
from granular_impact.geometry import Intruder
from granular_impact.params import Params, load
from granular_impact.physics import DepthProfile, Floor, Trajectory, integrate
from granular_impact.synthesis import force_law, realise, run_profile, run_streams, simulate

METHODS = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
RTOLS = (1e-6, 1e-8, 1e-10, 1e-12)
ATOL_PER_RTOL_M = 1e-4
REPEATS = 3
SKIP_S = 5.0
PREDICT_SKIP_S = 3.0 * SKIP_S
REFERENCE = ("DOP853", 1e-13)
RUN_IDS = ("sand_s0_w3.8_h200_1", "sand_s2.1_w3.8_h90_1")
SAMPLES = np.linspace(0.0, 0.1, 3000)
#: Closed-form cases use the flat 3.8 cm intruder in sand dropped from 200 cm.
CLOSED_FORM_SLOPE, CLOSED_FORM_WIDTH_CM, CLOSED_FORM_HEIGHT_CM = 0.0, 3.8, 200.0
CONSTANT_F_N = 5.0


@dataclass(frozen=True)
class Setting:
    """One integrator configuration."""

    method: str
    rtol: float
    atol_m: float


@dataclass
class Point:
    """A measured (or skipped) setting of one case."""

    setting: Setting
    time_s: float = float("nan")
    error: float = float("nan")
    extras: dict[str, float] = field(default_factory=dict)
    note: str = ""
    slowest_s: float = float("nan")

    @property
    def measured(self) -> bool:
        return np.isfinite(self.time_s) and np.isfinite(self.error)


@dataclass
class Case:
    """A benchmark problem: ``solve`` is timed, ``score`` turns its result into errors."""

    name: str
    error_label: str
    extra_labels: dict[str, str]
    solve: Callable[[Setting], Any]
    score: Callable[[Any], tuple[float, dict[str, float]]]
    points: list[Point] = field(default_factory=list)


def grid_setting(method: str, rtol: float) -> Setting:
    return Setting(method, rtol, rtol * ATOL_PER_RTOL_M)


def closed_form_inputs(params: Params) -> tuple[float, float, float, float, float]:
    """(m, g, h, k, v_i) of the flat intruder in sand: h = rho w^2 C, f = k z."""
    mass = params.intruder.mass_kg
    law = force_law(params, Intruder(CLOSED_FORM_SLOPE, CLOSED_FORM_WIDTH_CM, mass), "sand")
    z = 0.05
    h = float(law.drag(z))
    k = float(law.static(z)) / z
    g = params.physics.g_m_s2
    return mass, g, h, k, float(np.sqrt(2.0 * g * CLOSED_FORM_HEIGHT_CM / 100.0))


def case_constant(params: Params) -> Case:
    """(a) f = F, h = b: z_stop = (m/2b) ln(1 + b v_i^2/(F - m g)), t_stop by atan."""
    m, g, b, _, v_i = closed_form_inputs(params)
    force = CONSTANT_F_N
    ratio = 2.0 * b * (0.5 * m * v_i**2) / (m * (force - m * g))
    z_exact = m / (2.0 * b) * np.log1p(ratio)
    t_exact = np.arctan(np.sqrt(ratio)) / np.sqrt(b * (force / m**2 - g / m))
    profile = DepthProfile(0.01, np.full(4, b), np.full(4, force))
    floor = Floor(1.0e3, 1.0e7, 200.0)

    def solve(s: Setting) -> Trajectory:
        return integrate(profile, m, g, v_i, 1.0, floor, s.rtol, s.atol_m, method=s.method)

    def score(traj: Trajectory) -> tuple[float, dict[str, float]]:
        ez, et = abs(traj.z_stop / z_exact - 1.0), abs(traj.t_stop / t_exact - 1.0)
        return max(ez, et), {"z": ez, "t": et}

    return Case(
        f"(a) constant F = {force:g} N, b = {b:.4g} kg/m, v_i = {v_i:.3f} m/s",
        "max rel err",
        {"z": "rel z_stop", "t": "rel t_stop"},
        solve,
        score,
    )


def case_spring(params: Params) -> Case:
    """(b) f = k z, constant h: v^2 = alpha + beta z + (v_i^2 - alpha) exp(-2 h z / m)."""
    m, g, h, k, v_i = closed_form_inputs(params)
    alpha, beta = m / (2.0 * h) * (2.0 * g + k / h), -k / h

    def v2(z: np.ndarray | float) -> np.ndarray:
        return alpha + beta * z + (v_i**2 - alpha) * np.exp(-2.0 * h * z / m)

    z_hi = (abs(alpha) + abs(v_i**2 - alpha) + v_i**2) / -beta + 1e-3
    z_exact = brentq(v2, 0.0, z_hi, xtol=1e-16, rtol=1e-15)
    # t_stop = int dz / v; z = z_stop (1 - q^2) removes the 1/sqrt singularity at the stop
    t_exact = quad(
        lambda q: 2.0 * z_exact * q / np.sqrt(abs(v2(z_exact * (1.0 - q * q)))),
        0.0,
        1.0,
        epsabs=0.0,
        epsrel=1e-13,
        limit=200,
    )[0]
    dz = 0.01
    depth = np.arange(int(round(1.0 / dz)) + 1) * dz
    profile = DepthProfile(dz, np.full(depth.size, h), k * depth)
    floor = Floor(1.0e3, 1.0e7, 200.0)

    def solve(s: Setting) -> Trajectory:
        return integrate(profile, m, g, v_i, 1.0, floor, s.rtol, s.atol_m, method=s.method)

    def score(traj: Trajectory) -> tuple[float, dict[str, float]]:
        ez, et = abs(traj.z_stop / z_exact - 1.0), abs(traj.t_stop / t_exact - 1.0)
        z, v, _ = traj.state(np.linspace(0.0, traj.t_stop, 2000))
        ev = float(np.max(np.abs(v**2 - v2(z)))) / v_i**2
        return max(ez, et), {"z": ez, "t": et, "v2": ev}

    return Case(
        f"(b) f = k z, k = {k:.4g} N/m, h = {h:.4g} kg/m, v_i = {v_i:.3f} m/s",
        "max rel err",
        {"z": "rel z_stop", "t": "rel t_stop", "v2": "|dv^2|/v_i^2"},
        solve,
        score,
    )


def case_experiment(params: Params) -> Case:
    """(c) the virtual experiment's own integration of two drops, against DOP853 at 1e-13."""
    runs = {run.run_id: run for run in plan(params)}
    drops = []
    for run_id in RUN_IDS:
        run = runs[run_id]
        rng_scatter, rng_field, _, _ = run_streams(params.synthesize.seed, run_id)
        real = realise(run, params, rng_scatter)
        drops.append((run, real, run_profile(params, run, real, rng_field)))

    def solve(s: Setting) -> list[Trajectory]:
        physics = dataclasses.replace(
            params.physics, integrator=s.method, rtol=s.rtol, atol_m=s.atol_m
        )
        with_setting = dataclasses.replace(params, physics=physics)
        return [simulate(with_setting, run, real, prof)[0] for run, real, prof in drops]

    ref_setting = grid_setting(*REFERENCE)
    print(f"(c) reference: {ref_setting.method} rtol {ref_setting.rtol:g} ...", flush=True)
    start = time.perf_counter()
    reference = solve(ref_setting)
    print(f"    done in {time.perf_counter() - start:.1f} s", flush=True)
    z_ref = [traj.position(SAMPLES) for traj in reference]

    def score(trajs: list[Trajectory]) -> tuple[float, dict[str, float]]:
        dz = [
            float(np.max(np.abs(t.position(SAMPLES) - zr)))
            for t, zr in zip(trajs, z_ref, strict=True)
        ]
        dt = max(abs(t.t_stop / r.t_stop - 1.0) for t, r in zip(trajs, reference, strict=True))
        return max(dz), {"dz0": dz[0], "dz1": dz[1], "t": dt}

    stops = ", ".join(
        f"{rid}: z_stop {r.z_stop * 100:.2f} cm, t_stop {r.t_stop * 1e3:.2f} ms"
        for rid, r in zip(RUN_IDS, reference, strict=True)
    )
    return Case(
        f"(c) virtual experiment, runs {' + '.join(RUN_IDS)} ({stops})",
        "max|dz| (m)",
        {
            "dz0": f"|dz| {RUN_IDS[0].split('_')[1]}",
            "dz1": f"|dz| {RUN_IDS[1].split('_')[1]}",
            "t": "rel t_stop",
        },
        solve,
        score,
    )


def measure(case: Case, setting: Setting) -> Point:
    """Median wall time of REPEATS solves (fewer once one exceeds SKIP_S) and the errors."""
    times, result = [], None
    for _ in range(REPEATS):
        start = time.perf_counter()
        result = case.solve(setting)
        times.append(time.perf_counter() - start)
        if times[-1] > SKIP_S:
            break
    error, extras = case.score(result)
    note = ""
    if len(times) < REPEATS:
        note = f"{len(times)} run(s) only: took {times[-1]:.1f} s > {SKIP_S:g} s"
    return Point(setting, statistics.median(times), error, extras, note, max(times))


def run_case(case: Case, default: Setting) -> None:
    """Measure the grid of one case, loosest rtol first; add the default if it is off-grid.

    Once a setting took more than SKIP_S, the tighter rtols of its method are skipped; so is one
    whose cost, extrapolated from the two looser rtols, exceeds PREDICT_SKIP_S.
    """
    case.solve(grid_setting("RK45", 1e-6))  # warm-up
    for method in METHODS:
        history: list[float] = []
        for rtol in RTOLS:
            setting = grid_setting(method, rtol)
            if history and history[-1] > SKIP_S:
                case.points.append(Point(setting, note=f"skipped: looser rtol took > {SKIP_S:g} s"))
                history.append(history[-1])
                continue
            if len(history) > 1:
                predicted = history[-1] * max(history[-1] / history[-2], 2.0)
                if predicted > PREDICT_SKIP_S:
                    note = f"skipped: predicted {predicted:.0f} s"
                    case.points.append(Point(setting, note=note))
                    history.append(predicted)
                    continue
            point = measure(case, setting)
            case.points.append(point)
            history.append(point.slowest_s)
    if all(p.setting != default for p in case.points):
        case.points.append(measure(case, default))


def pareto(points: list[Point]) -> list[Point]:
    """Points that no other measured point beats in both time and error."""
    done = [p for p in points if p.measured]
    return [p for p in done if not any(q.time_s < p.time_s and q.error < p.error for q in done)]


def report(case: Case, default: Setting, px_m: float | None = None) -> None:
    """Print one case's table, its Pareto front and where the default sits."""
    front = pareto(case.points)
    labels = list(case.extra_labels.values())
    header = (
        f"{'method':<7} {'rtol':>6} {'time ms':>9} {case.error_label:>12} "
        + " ".join(f"{lab:>13}" for lab in labels)
        + "  front  note"
    )
    print()
    print(case.name)
    print(header)
    print("-" * len(header))
    for p in case.points:
        s = p.setting
        if not p.measured:
            cells = f"{'-':>9} {'-':>12} " + " ".join(f"{'-':>13}" for _ in labels)
        else:
            cells = f"{p.time_s * 1e3:9.1f} {p.error:12.2e} " + " ".join(
                f"{p.extras[key]:13.2e}" for key in case.extra_labels
            )
        mark = "*" if p in front else ""
        note = p.note + (" <- params.yaml default" if s == default else "")
        if s.atol_m != s.rtol * ATOL_PER_RTOL_M:
            note += f" (atol_m {s.atol_m:g})"
        print(f"{s.method:<7} {s.rtol:6.0e} {cells}  {mark:^5}  {note}".rstrip())
    chosen = next(p for p in case.points if p.setting == default)
    where = "ON" if chosen in front else "NOT on"
    line = (
        f"default {default.method} rtol {default.rtol:g}: {chosen.time_s * 1e3:.1f} ms, "
        f"error {chosen.error:.2e}, {where} the Pareto front"
    )
    if px_m is not None:
        line += f"; max |dz| = {chosen.error / px_m:.2e} px (1 px = {px_m * 100:g} cm)"
    if chosen not in front:
        better = [
            p
            for p in case.points
            if p.measured and p.time_s < chosen.time_s and p.error < chosen.error
        ]
        line += "; dominated by " + ", ".join(
            f"{p.setting.method} {p.setting.rtol:g}" for p in better
        )
    print(line)


def main(argv: list[str]) -> None:
    params = load(argv[1] if len(argv) > 1 else "params.yaml")
    ph = params.physics
    default = Setting(ph.integrator, ph.rtol, ph.atol_m)
    start = time.perf_counter()
    print(
        f"atol_m = rtol * {ATOL_PER_RTOL_M:g} m; median of {REPEATS} repeats; a setting "
        f"taking > {SKIP_S:g} s is run once and the tighter rtols of its method skipped"
    )
    cases = [case_constant(params), case_spring(params), case_experiment(params)]
    for case in cases:
        run_case(case, default)
        report(case, default, params.camera.cm_per_px / 100.0 if case is cases[-1] else None)
    print(f"\ntotal {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main(sys.argv)
