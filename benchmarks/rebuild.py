"""Wall time and peak memory of rebuilding the small campaign with DVC, in a fresh copy.

Usage: python benchmarks/rebuild.py [workdir] [--repo PATH] [--set KEY=VALUE ...]

Copies the files git tracks in ``--repo`` (default: this repository; what a clean clone has)
into ``workdir`` (default: a temporary folder, removed at the end), sets
``synthesize.campaign: small`` and each ``--set`` (a dotted params key, a YAML value), then
measures, one after the other:

1. a full `dvc repro` from clean (targets: at most 3 min on the 2-core machine),
2. `dvc repro` after editing `smoothing.width_fraction` (at most 45 s), three times, to three
   values (0.03, 0.035, 0.04) so that the load of the machine at one moment does not decide,
3. a no-op `dvc repro` (at most 5 s), three times,

and prints each with the peak RSS of the process tree and the stages that ran, with seconds.
Last, the fixed cost of one notebook stage: papermill running a notebook whose one cell imports
what a figure stage imports, and does nothing else. Times the number of stages the smoothing
edit ran, it is the part of that rebuild that no change to the analysis code can remove.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml
from memory import PeakMemory

ROOT = Path(__file__).resolve().parents[1]
TARGETS_S = {"full rebuild": 180.0, "smoothing edit": 45.0, "no-op": 5.0}
EDIT_WIDTHS = (0.03, 0.035, 0.04)


def checkout(repo: Path, destination: Path) -> None:
    """The files git tracks in ``repo``, copied (no data, no DVC cache: a clean build)."""
    names = subprocess.run(
        ["git", "ls-files", "-z"], cwd=repo, capture_output=True, check=True
    ).stdout.split(b"\0")
    for name in filter(None, names):
        source = repo / name.decode()
        if source.is_file():
            target = destination / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    subprocess.run(["git", "init", "-q"], cwd=destination, check=True)


def set_params(workdir: Path, settings: list[str]) -> None:
    """Apply ``KEY=VALUE`` settings (dotted key, YAML value) to the copy's params file that has
    the key's section: virtual/params.yaml, or params.yaml (also a copy of the layout before the
    virtual experiment had its own file)."""
    candidates = (workdir / "virtual" / "params.yaml", workdir / "params.yaml")
    files = [path for path in candidates if path.exists()]
    raws = {path: yaml.safe_load(path.read_text()) for path in files}
    for setting in settings:
        key, sep, value = setting.partition("=")
        *parents, leaf = key.split(".")
        path = next((p for p in files if parents and parents[0] in raws[p]), files[-1])
        section = raws[path]
        for name in parents:
            section = section.get(name) if isinstance(section, dict) else None
        if not sep or not isinstance(section, dict) or leaf not in section:
            sys.exit(f"{path}: --set {setting!r}: no such key")
        section[leaf] = yaml.safe_load(value)
    for path, raw in raws.items():
        path.write_text(yaml.safe_dump(raw, sort_keys=False))


def environment(workdir: Path) -> dict[str, str]:
    """This interpreter's tools first on PATH, the copy's library first on PYTHONPATH."""
    return os.environ | {
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
        "PYTHONPATH": str(workdir / "src"),
        "SOURCE_DATE_EPOCH": "0",
        "FORCE_SOURCE_DATE": "1",
    }


def repro(
    workdir: Path,
    *options: str,
    python: tuple[str, ...] = (sys.executable,),
    env: dict[str, str] | None = None,
    lines: list[str] | None = None,
) -> tuple[float, float, dict[str, float]]:
    """Wall seconds, peak GiB and the seconds of each stage run by one `dvc repro`.

    A stage's time runs from DVC's "Running stage" line to the next one (or to the end), so it
    includes DVC's own hashing and caching of that stage's outputs. ``options`` go to `dvc
    repro`, ``python`` runs DVC (e.g. under cProfile), ``env`` replaces ``environment(workdir)``
    and ``lines``, when given, receives DVC's output.
    """
    marks: list[tuple[str, float]] = []
    lines = [] if lines is None else lines
    start = time.perf_counter()
    with (
        PeakMemory() as memory,
        subprocess.Popen(
            [*python, "-m", "dvc", "repro", *options],
            cwd=workdir,
            env=environment(workdir) if env is None else env,
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
        ) as process,
    ):
        for line in process.stdout:
            lines.append(line)
            if found := re.search(r"Running stage '([^']+)'", line):
                marks.append((found.group(1), time.perf_counter()))
    wall = time.perf_counter() - start
    if process.returncode != 0:
        sys.exit(f"dvc repro failed in {workdir}:\n{''.join(lines)[-4000:]}")
    ends = [t for _, t in marks[1:]] + [start + wall] if marks else []
    stages = {name: end - begin for (name, begin), end in zip(marks, ends, strict=True)}
    return wall, memory.peak_bytes / 2**30, stages


def stage_floor(workdir: Path, repeats: int = 3) -> float:
    """Fastest of ``repeats`` papermill runs of a notebook that only imports the figure code,
    with the engine and kernel of the stages' command (dvc.yaml's first)."""
    found = re.findall(r"(--engine|-k) (\S+)", (workdir / "dvc.yaml").read_text())
    options = list(dict(found).items())
    source = workdir / "floor.ipynb"
    cell = {"cell_type": "code", "metadata": {}, "outputs": [], "execution_count": None}
    cell["source"] = "import granular_impact.manuscript.figures.style"
    notebook = {"cells": [cell], "metadata": {}, "nbformat": 4, "nbformat_minor": 5}
    source.write_text(json.dumps(notebook))
    command = [sys.executable, "-m", "papermill", *(word for pair in options for word in pair)]
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        subprocess.run(
            [*command, source, workdir / "floor-out.ipynb"],
            check=True,
            capture_output=True,
            cwd=workdir,
            env=environment(workdir),
        )
        times.append(time.perf_counter() - start)
    return min(times)


def edit_smoothing(workdir: Path, width: float) -> None:
    """Set smoothing.width_fraction to ``width``, as a student would in an editor."""
    path = workdir / "params.yaml"
    text = path.read_text()
    edited = re.sub(r"(\n  width_fraction: )[0-9.]+", rf"\g<1>{width}", text, count=1)
    if edited == text:
        sys.exit(f"{path}: smoothing.width_fraction not found")
    path.write_text(edited)


def report(build: str, label: str, wall: float, peak: float, stages: dict[str, float]) -> None:
    """One line: ``label``, the wall time against the target of ``build``, peak memory, stages."""
    ran = ", ".join(f"{n} {t:.1f}" for n, t in stages.items()) if stages else "none"
    print(f"{label:<22}{wall:>8.1f}{TARGETS_S[build]:>9.0f}{peak:>9.2f}  {ran}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("workdir", nargs="?", type=Path, help="kept after the run when given")
    parser.add_argument("--repo", type=Path, default=ROOT, help="the checkout to measure")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="rebuild-"))
    checkout(args.repo.resolve(), workdir)
    set_params(workdir, ["synthesize.campaign=small", *args.set])
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=args.repo, capture_output=True, text=True
    ).stdout.strip()
    print(
        f"{args.repo} at {commit}, small campaign, workdir {workdir}, "
        f"load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores"
    )
    print(f"{'build':<22}{'wall s':>8}{'target':>9}{'peak GiB':>9}  stages run (s)", flush=True)
    report("full rebuild", "full rebuild", *repro(workdir))
    # Widths not built before: DVC's run cache would restore a value it has seen.
    edits = []
    for width in EDIT_WIDTHS:
        edit_smoothing(workdir, width)
        edits.append(repro(workdir))
        report("smoothing edit", f"smoothing edit (-> {width})", *edits[-1])
    for _ in range(3):
        report("no-op", "no-op", *repro(workdir))
    walls = sorted(wall for wall, _, _ in edits)
    floor = stage_floor(workdir)
    ran = len(edits[0][2])
    print(
        f"smoothing edit: fastest {walls[0]:.1f} s, median {walls[len(walls) // 2]:.1f} s "
        f"(target {TARGETS_S['smoothing edit']:.0f} s)\n"
        f"fixed cost of one notebook stage (papermill, kernel, figure imports): {floor:.1f} s; "
        f"x {ran} stages of the smoothing edit = {floor * ran:.0f} s"
    )
    if args.workdir is None:
        shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
