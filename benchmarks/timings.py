"""Wall times of the work-precision settings and of the trackers, written as data for the
numerics stage.

Usage: PYTHONPATH=src python benchmarks/timings.py [--write benchmarks/results/timings.json]
           [--virtual-params virtual/params.yaml] [--params params.yaml] [--campaigns paper small]

The ``numerics`` stage counts the cost of an integrator setting in force-law evaluations, which
are the same on every machine; a wall time is not, so the stage never measures one. This script
measures them once, on this machine, and writes them (with the machine, the date and the
software versions) to a file that is committed and that the stage reads as a dependency: the
build stays byte-for-byte reproducible, and a new measurement is a new commit of the file.

* Integrators: every setting of the stage's grid (``numerics`` in params.yaml) on its three
  problems (``granular_impact.checks.work_precision``, with the settings the stage reads:
  ``virtual/params.yaml`` and the lab's ``params.yaml``), the shortest wall time of 5 repeats
  beside the evaluations and the error (the full model once per campaign of ``--campaigns``,
  since its drops are the campaign's ``numerics.runs``).
* Trackers: ours and its peers of ``benchmarks/tracking.py`` (plain read, OpenCV matchTemplate,
  phase correlation whitened and not) on the real falling-ball recording that the repository
  holds (``tests/data/photron-samples/ball_12bit.cihx``), wall time per frame (best of 3; phase
  correlation 1) against the RMS residual about each method's own parabola.

Without ``--write`` it prints the tables only.
"""

from __future__ import annotations

import os

for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import argparse  # noqa: E402
import dataclasses  # noqa: E402
import datetime  # noqa: E402
import importlib.metadata  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import tracking  # noqa: E402

from granular_impact.checks import config as checks  # noqa: E402
from granular_impact.checks import work_precision  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
BALL = Path("tests/data/photron-samples/ball_12bit.cihx")
#: Digits kept in the file: timings scatter by far more than this from run to run.
DIGITS = 4
#: Solves per integrator setting; the shortest counts.
REPEATS = 5
VERSIONS = ("numpy", "scipy", "pandas", "opencv-python-headless", "scikit-image")


def machine() -> dict:
    """What the timings were measured on."""
    model = ""
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        for line in cpuinfo.read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    versions = {}
    for name in VERSIONS:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            continue
    return {
        "cpu": model or platform.processor(),
        "cores": os.cpu_count(),
        "platform": platform.platform(),
        "python": platform.python_version(),
        "versions": versions,
        "threads": "BLAS and OpenCV on 1 thread",
    }


def best_wall_times(problem: work_precision.Problem, table: pd.DataFrame) -> np.ndarray:
    """Shortest wall time (s) of REPEATS solves of each measured setting of ``table``: on a
    shared machine the other processes only ever add time, so the minimum is the estimate."""
    times = []
    for row in table.itertuples():
        if row.skipped:
            times.append(np.nan)
            continue
        setting = work_precision.Setting(row.method, row.rtol, row.atol_m)
        wall, _ = tracking.best_time(lambda s=setting: problem.solve(s), REPEATS)
        times.append(wall)
    return np.array(times)


def integrator_rows(virtual_path: Path, params_path: Path, campaigns: list[str]) -> list[dict]:
    """Evaluations, error and median wall time of every setting on every problem, with the
    numerics stage's settings (``virtual_path`` and the lab's ``params_path``)."""
    rows = []
    for campaign in campaigns:
        params = checks.load(virtual_path, params_path)
        params = dataclasses.replace(
            params, synthesize=dataclasses.replace(params.synthesize, campaign=campaign)
        )
        num = params.numerics
        reference = work_precision.Setting.on_grid(num.reference_method, num.reference_rtol)
        problems = {
            "full_model": work_precision.experiment_problem(
                params, params.numerics_runs(), reference
            )
        }
        if campaign == campaigns[0]:  # the closed-form problems do not depend on the campaign
            problems = {
                "constant_f_h": work_precision.constant_problem(params),
                "linear_f_constant_h": work_precision.spring_problem(params),
                **problems,
            }
        for key, problem in problems.items():
            start = time.perf_counter()
            table = work_precision.work_precision(
                problem, num.methods, num.rtols, num.max_evaluations
            )
            table["wall_ms"] = best_wall_times(problem, table) * 1e3
            print(f"{key} ({campaign}): {time.perf_counter() - start:.0f} s", flush=True)
            for row in table[~table["skipped"]].itertuples():
                rows.append(
                    {
                        "problem": key,
                        "campaign": None if key != "full_model" else campaign,
                        "name": problem.name,
                        "method": row.method,
                        "rtol": row.rtol,
                        "evaluations": int(row.evaluations),
                        "error": row.error,
                        "wall_ms": row.wall_ms,
                    }
                )
    return rows


def tracker_rows(header: Path) -> list[dict]:
    """Wall time per frame and RMS residual about the own parabola of each tracker."""
    import cv2

    cv2.setNumThreads(1)
    video = tracking.Video(header)
    n = len(video)
    tracking.run_plain_read(video)  # warm the page cache
    lock = tracking.lock_and_track(header, 1.0)
    results = []
    wall, track = tracking.best_time(lambda: tracking.run_ours(header, 1.0), tracking.REPEATS)
    results.append(("ours", wall, track["z_px"].to_numpy(float), n))
    wall, _ = tracking.best_time(lambda: tracking.run_plain_read(video), tracking.REPEATS)
    results.append(("plain read", wall, None, n))
    wall, (z, _) = tracking.best_time(
        lambda: tracking.run_match_template(video, lock), tracking.REPEATS
    )
    results.append(("OpenCV matchTemplate", wall, z, n))
    for method, normalization in tracking.PCC_VARIANTS.items():
        start = time.perf_counter()
        done, z = tracking.run_phase_correlation(video, 1, normalization, lock)
        results.append((method, time.perf_counter() - start, z, len(done)))
    rows = []
    for method, wall, z, frames in results:
        rms = np.nan
        if z is not None:
            residual = tracking.parabola_residuals(z)
            rms = float(np.sqrt(np.nanmean(residual**2)))
        rows.append(
            {
                "method": method,
                "frames": frames,
                "wall_ms_per_frame": wall / frames * 1e3,
                "rms_px": rms,
            }
        )
    return rows


def rounded(value: object) -> object:
    """Floats to DIGITS significant digits, NaN as None, recursively."""
    if isinstance(value, dict):
        return {k: rounded(v) for k, v in value.items()}
    if isinstance(value, list):
        return [rounded(v) for v in value]
    if isinstance(value, float | np.floating):
        return None if not np.isfinite(value) else float(f"{float(value):.{DIGITS}g}")
    if isinstance(value, np.integer):
        return int(value)
    return value


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--write", type=Path, metavar="JSON", help="write the result file")
    parser.add_argument("--virtual-params", type=Path, default=Path("virtual/params.yaml"))
    parser.add_argument("--params", type=Path, default=Path("params.yaml"))
    parser.add_argument("--campaigns", nargs="+", default=["paper", "small"])
    args = parser.parse_args()
    date = datetime.datetime.now(datetime.UTC).replace(microsecond=0).isoformat()
    load_before = os.getloadavg()[0]
    start = time.perf_counter()
    integrator = integrator_rows(args.virtual_params, args.params, args.campaigns)
    tracker = tracker_rows(BALL)
    result = {
        "command": "python benchmarks/timings.py " + " ".join(sys.argv[1:]),
        "date_utc": date,
        "machine": machine(),
        "load_average": [load_before, os.getloadavg()[0]],
        "seconds": time.perf_counter() - start,
        "integrators": {
            "repeats": REPEATS,
            "statistic": "shortest wall time of the repeats, ms per setting (all its drops)",
            "rows": integrator,
        },
        "trackers": {
            "video": str(BALL),
            "statistic": "best of 3 wall times (phase correlation: 1 run), ms per frame; "
            "RMS residual about the method's own parabola (px)",
            "rows": tracker,
        },
    }
    result = rounded(result)
    table = pd.DataFrame(result["integrators"]["rows"]).drop(columns="name")
    print(table.to_string(index=False))
    print(pd.DataFrame(result["trackers"]["rows"]).to_string(index=False))
    print(f"{result['seconds']:.0f} s, load average {load_before:.1f} -> {os.getloadavg()[0]:.1f}")
    if args.write:
        args.write.parent.mkdir(parents=True, exist_ok=True)
        args.write.write_text(json.dumps(result, indent=1) + "\n")
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
