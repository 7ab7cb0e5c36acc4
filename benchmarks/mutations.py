"""Mutations of the science that the test suite must catch, each run against its tests.

Usage: python benchmarks/mutations.py [--baseline] [name ...]

Each mutation replaces one snippet of the library (it must occur exactly once) in a scratch
copy of the working tree (the files git tracks or would track, uncommitted edits included; the
working tree itself is never touched), then runs the tests that should catch it there, with the
copy's ``src`` first on the path. It prints which tests failed; a mutation no test catches is
reported ``NOT CAUGHT`` and the script exits 1. ``--baseline`` first runs each subset on the
unmutated copy, which must pass.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Mutation:
    """One edit of one file, and the tests expected to catch it."""

    name: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]


MUTATIONS = (
    Mutation(
        "synthesis integrated by RK45 at rtol 1e-6",
        "src/granular_impact/experiment/synthesis.py",
        "        params.physics.rtol,\n        params.physics.atol_m,\n"
        "        method=params.physics.integrator,\n",
        '        1e-6,\n        params.physics.atol_m,\n        method="RK45",\n',
        ("tests/unit/test_synthesis.py::test_switches_make_the_mean_model",),
    ),
    Mutation(
        "accelerometer without its low-pass filter",
        "src/granular_impact/experiment/accelerometer.py",
        "    filtered = _one_pole(specific, decay)\n",
        "    filtered = specific\n",
        ("tests/unit/test_instruments.py",),
    ),
    Mutation(
        "tracker without its least-squares refinement (coarse positions kept)",
        "src/granular_impact/analysis/tracking.py",
        "        d, gain, last_step, rms, clipped = refine_positions(profiles, d, template, "
        "marker.window)\n",
        "        _, gain, last_step, rms, clipped = refine_positions(profiles, d, template, "
        "marker.window)\n",
        (
            "tests/unit/test_marker_lock.py::test_real_ball_recording_without_a_region",
            "tests/unit/test_marker_lock.py::test_each_scene_near_the_cramer_rao_bound",
        ),
    ),
    Mutation(
        "contact still at the integer peak of its match (no refinement)",
        "src/granular_impact/analysis/tracking.py",
        "    return float(roi.row_start + tracked.template.centre + d[0])\n",
        "    return float(roi.row_start + tracked.template.centre + best - top)\n",
        ("tests/unit/test_marker_lock.py::test_contact_still_measured_with_the_runs_template",),
    ),
    Mutation(
        "drag: the plain mean of the pairs' K_p instead of the regression over the runs",
        "src/granular_impact/analysis/drag.py",
        "    kp, dof = energy_regression(energies, k_i, weights)\n",
        "    kp, dof = np.nanmean(pairs, axis=0), energy_regression(energies, k_i, weights)[1]\n",
        ("tests/unit/test_drag.py",),
    ),
    Mutation(
        "the 2-sigma band of int h dz widened 1.25x",
        "src/granular_impact/analysis/drag.py",
        "    band = np.fmax.accumulate(widen * t_factor * std)\n",
        "    band = np.fmax.accumulate(1.25 * widen * t_factor * std)\n",
        ("tests/unit/test_drag.py::test_a_one_depth_band_is_students_t_on_the_jackknife_error",),
    ),
    Mutation(
        "the impact split of the smoothing moved one frame later",
        "src/granular_impact/analysis/kinematics.py",
        '    split = int(np.searchsorted(t, t_impact, "right"))\n',
        '    split = int(np.searchsorted(t, t_impact, "right")) + 1\n',
        ("tests/unit/test_kinematics.py",),
    ),
    Mutation(
        "(1 + s^2) dropped from the scaled int h dz curves",
        "src/granular_impact/analysis/collapse.py",
        "        scaled.append((z, y * (1 + s * s)))\n",
        "        scaled.append((z, y))\n",
        ("tests/unit/test_collapse.py",),
    ),
    Mutation(
        "rho_g in place of rho_g^(1/2) in the reference's t_stop scaling",
        "src/granular_impact/analysis/collapse.py",
        "        t_scaled.append(np.mean(high) * np.sqrt(density[target]))\n",
        "        t_scaled.append(np.mean(high) * density[target])\n",
        ("tests/unit/test_collapse.py",),
    ),
    Mutation(
        "collapse spread with a sample's std (ddof = 1)",
        "src/granular_impact/analysis/collapse.py",
        "    return float(np.mean(values.std(axis=0)[inside] / mean[inside]))\n",
        "    return float(np.mean(values.std(axis=0, ddof=1)[inside] / mean[inside]))\n",
        ("tests/unit/test_collapse.py",),
    ),
    Mutation(
        "the bed's width exponent ignored (h always grows as w^2)",
        "src/granular_impact/experiment/forces.py",
        "        half = 0.5 * bed.width_exponent\n",
        "        half = 1.0\n",
        ("tests/unit/test_forces.py",),
    ),
    Mutation(
        "exponent error without the lever arm of ln x",
        "src/granular_impact/analysis/collapse.py",
        "    err = float(np.sqrt(1.0 / np.sum(weight * centred**2))) if weighted",
        "    err = float(np.sqrt(1.0 / np.sum(weight))) if weighted",
        ("tests/unit/test_collapse.py",),
    ),
    Mutation(
        "a 2-3 sigma pull called consistent",
        "src/granular_impact/analysis/collapse.py",
        "    elif abs(pull) <= CONSISTENT_SIGMA:\n",
        "    elif abs(pull) <= REJECT_SIGMA:\n",
        ("tests/unit/test_collapse.py",),
    ),
    Mutation(
        "t_stop fit window halved",
        "src/granular_impact/analysis/kinematics.py",
        "    first = max(guess - int(round(stop_fit_s / dt)),",
        "    first = max(guess - int(round(0.5 * stop_fit_s / dt)),",
        ("tests/unit/test_kinematics.py",),
    ),
)


def scratch_copy(dest: Path) -> Path:
    """The working tree's own files (tracked or not ignored) copied under ``dest``."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    return dest


def run_tests(copy: Path, tests: tuple[str, ...]) -> tuple[int, list[str]]:
    """pytest on ``tests`` in the copy: its exit status and the ids that failed or erred."""
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join(
            filter(None, [str(copy / "src"), os.environ.get("PYTHONPATH")])
        ),
    }
    done = subprocess.run(
        [
            sys.executable,
            "-m",
            "pytest",
            *tests,
            "-q",
            "-rfE",
            "-p",
            "no:cacheprovider",
            f"--basetemp={copy.parent / 'pytest'}",
        ],
        cwd=copy,
        env=env,
        capture_output=True,
        text=True,
        check=False,
    )
    failed = re.findall(r"^(?:FAILED|ERROR) (\S+)", done.stdout, flags=re.MULTILINE)
    if done.returncode not in (0, 1):  # an interrupted or broken run catches nothing
        failed = [f"(pytest exit {done.returncode}) {done.stdout[-500:]}"]
    return done.returncode, failed


def main(argv: list[str]) -> int:
    baseline = "--baseline" in argv
    chosen = [a for a in argv if a != "--baseline"]
    mutations = [m for m in MUTATIONS if not chosen or any(c in m.name for c in chosen)]
    missed = 0
    for mutation in mutations:
        with tempfile.TemporaryDirectory(prefix="mutation-") as tmp:
            copy = scratch_copy(Path(tmp) / "repo")
            if baseline:
                status, failed = run_tests(copy, mutation.tests)
                if status != 0:
                    print(f"{mutation.name}: the unmutated copy fails {failed}")
                    return 2
            target = copy / mutation.path
            text = target.read_text()
            if text.count(mutation.old) != 1:
                print(f"{mutation.name}: the snippet to mutate is not once in {mutation.path}")
                return 2
            target.write_text(text.replace(mutation.old, mutation.new))
            status, failed = run_tests(copy, mutation.tests)
        caught = status == 1 and failed
        missed += not caught
        print(f"{mutation.name}: {'caught by' if caught else 'NOT CAUGHT'}")
        for test in failed:
            print(f"    {test}")
    return 1 if missed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
