"""Wall time and peak memory of rebuilding the small campaign with DVC, in a fresh copy.

Usage: python benchmarks/rebuild.py [workdir] [--repo PATH [--repo PATH]] [--set KEY=VALUE ...]
       [--cold]

Copies the files git tracks in ``--repo`` (default: this repository; what a clean clone has)
into ``workdir`` (default: a temporary folder, removed at the end), sets
``synthesize.campaign: small`` and each ``--set`` (a dotted params key, a YAML value), then
measures, one after the other:

1. a full `dvc repro` from clean (targets: at most 150 s on the 2-core machine),
2. `dvc repro` after editing `smoothing.width_fraction` (at most 30 s), three times, to three
   values (0.03, 0.035, 0.04) so that the load of the machine at one moment does not decide,
3. a no-op `dvc repro` (at most 2 s), three times,

and prints each with the peak RSS of the process tree and the stages that ran, with seconds.
The stages start warm as scripts/rebuild.sh starts them (``pipeline.warm_start``; ``--cold``:
each stage a fresh interpreter). Two ``--repo`` (old code, new code) are measured side by side:
each measurement is taken of both in turn, so that they share the machine's load, and the
edits' ratios are printed. Last, the fixed cost of one cold notebook stage: papermill running
a notebook whose one cell imports what a figure stage imports, and does nothing else.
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
TARGETS_S = {"full rebuild": 150.0, "smoothing edit": 30.0, "no-op": 2.0}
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


def environment(workdir: Path, warm: bool = True) -> dict[str, str]:
    """This interpreter's tools first on PATH, the copy's library first on PYTHONPATH, and the
    stages' warm start as scripts/rebuild.sh sets it (its servers in the copy), or none."""
    return os.environ | {
        "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}",
        "PYTHONPATH": str(workdir / "src"),
        "SOURCE_DATE_EPOCH": "0",
        "FORCE_SOURCE_DATE": "1",
        "GI_WARM_START": str(workdir / ".warm") if warm else "",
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


def prepare(repo: Path, workdir: Path, settings: list[str]) -> str:
    """A clean copy of ``repo`` in ``workdir`` on the small campaign; its label."""
    checkout(repo.resolve(), workdir)
    set_params(workdir, ["synthesize.campaign=small", *settings])
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], cwd=repo, capture_output=True, text=True
    ).stdout.strip()
    return f"{repo} at {commit}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("workdir", nargs="?", type=Path, help="kept after the run when given")
    parser.add_argument(
        "--repo",
        type=Path,
        action="append",
        help="a checkout to measure (default: this one); given twice, both side by side",
    )
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    parser.add_argument("--cold", action="store_true", help="every stage without a warm start")
    args = parser.parse_args()
    base = args.workdir or Path(tempfile.mkdtemp(prefix="rebuild-"))
    repos = args.repo or [ROOT]
    copies = [base / f"copy{i}" for i in range(len(repos))] if len(repos) > 1 else [base]
    labels = [prepare(r, c, args.set) for r, c in zip(repos, copies, strict=True)]
    envs = [environment(c, warm=not args.cold) for c in copies]
    print(
        f"small campaign, workdir {base}, warm start {'off' if args.cold else 'on'}, "
        f"load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores"
    )
    for i, label in enumerate(labels):
        print(f"[{i}] {label}")
    print(f"{'build':<26}{'wall s':>8}{'target':>9}{'peak GiB':>9}  stages run (s)", flush=True)
    # Each measurement taken for every copy in turn, so that the machine's load is shared.
    for i, (copy, env) in enumerate(zip(copies, envs, strict=True)):
        report("full rebuild", f"[{i}] full rebuild", *repro(copy, env=env))
    edits: list[list[float]] = [[] for _ in copies]
    # Widths not built before: DVC's run cache would restore a value it has seen.
    for width in EDIT_WIDTHS:
        for i, (copy, env) in enumerate(zip(copies, envs, strict=True)):
            edit_smoothing(copy, width)
            measured = repro(copy, env=env)
            edits[i].append(measured[0])
            report("smoothing edit", f"[{i}] smoothing edit (-> {width})", *measured)
    for _ in range(3):
        for i, (copy, env) in enumerate(zip(copies, envs, strict=True)):
            report("no-op", f"[{i}] no-op", *repro(copy, env=env))
    for i, walls in enumerate(edits):
        walls.sort()
        fastest, median = walls[0], walls[len(walls) // 2]
        print(
            f"[{i}] smoothing edit: fastest {fastest:.1f} s, median {median:.1f} s "
            f"(target {TARGETS_S['smoothing edit']:.0f} s)"
        )
    if len(edits) > 1:
        ratios = [m / n for m, n in zip(edits[1], edits[0], strict=True)]
        print("edit wall [1] / [0], per width: " + ", ".join(f"{r:.2f}" for r in ratios))
    floor = stage_floor(copies[-1])
    print(f"fixed cost of one cold notebook stage (papermill, figure imports): {floor:.1f} s")
    if args.workdir is None:
        shutil.rmtree(base, ignore_errors=True)


if __name__ == "__main__":
    main()
