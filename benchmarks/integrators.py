"""Error against wall time of the solve_ivp methods on the penetration equation.

    PYTHONPATH=src python benchmarks/integrators.py [virtual/params.yaml params.yaml]

The problems, the grid (``numerics`` in virtual/params.yaml) and the scoring are those of the
``numerics`` stage (``granular_impact.checks.work_precision``), which plots error against force-law
evaluations because those are reproducible; this script adds what the stage cannot record, the
median wall time of 3 repeats on this machine, and marks the Pareto front in both costs.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
import pandas as pd

from granular_impact.checks import work_precision
from granular_impact.checks.config import load

REPEATS = 3


def wall_times(problem: work_precision.Problem, table: pd.DataFrame) -> np.ndarray:
    """Median wall time (s) of each measured setting of ``table``."""
    times = []
    for row in table.itertuples():
        if row.skipped:
            times.append(np.nan)
            continue
        setting = work_precision.Setting(row.method, row.rtol, row.atol_m)
        runs = []
        for _ in range(REPEATS):
            start = time.perf_counter()
            problem.solve(setting)
            runs.append(time.perf_counter() - start)
        times.append(statistics.median(runs))
    return np.array(times)


def main(argv: list[str]) -> None:
    params = load(*(argv[1:3] or ["virtual/params.yaml", "params.yaml"]))
    num, ph = params.numerics, params.physics
    default = work_precision.Setting(ph.integrator, ph.rtol, ph.atol_m)
    reference = work_precision.Setting.on_grid(num.reference_method, num.reference_rtol)
    start = time.perf_counter()
    problems = [
        work_precision.constant_problem(params),
        work_precision.spring_problem(params),
        work_precision.experiment_problem(params, params.numerics_runs(), reference),
    ]
    for problem in problems:
        table = work_precision.work_precision(problem, num.methods, num.rtols, num.max_evaluations)
        table["time_ms"] = wall_times(problem, table) * 1e3
        table["front_time"] = work_precision.pareto_mask(table["time_ms"], table["error"])
        point = work_precision.default_point(table, default)
        print(f"\n{problem.name}\nerror: {problem.error_label}")
        print(table.drop(columns="atol_m").to_string(index=False, float_format="%.3g"))
        print(
            f"default {default.method} rtol {default.rtol:g}: {point['evaluations']:.0f} "
            f"evaluations, {point['time_ms']:.1f} ms, error {point['error']:.2e}; on the front "
            f"in evaluations: {point['pareto']}, in wall time: {point['front_time']}"
        )
    print(f"\ntotal {time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main(sys.argv)
