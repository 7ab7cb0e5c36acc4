"""Wall time and peak memory of rebuilding the paper with DVC, in a fresh copy of the repository.

Usage: python benchmarks/rebuild.py [workdir]

Copies the tracked files (what a clean clone has) into ``workdir`` (default: a temporary
folder), then measures, one after the other:

1. a full `dvc repro` from clean (targets: at most 3 min on the 2-core machine),
2. `dvc repro` after editing `smoothing.width_fraction` (at most 45 s),
3. a no-op `dvc repro` (at most 5 s),

and prints each with the stages that ran and the peak RSS of the process tree.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from memory import PeakMemory

ROOT = Path(__file__).resolve().parents[1]
TARGETS_S = {"full rebuild": 180.0, "smoothing edit": 45.0, "no-op": 5.0}


def checkout(destination: Path) -> None:
    """The files git tracks, copied (no data, no DVC cache: a clean build)."""
    names = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.split(b"\0")
    for name in filter(None, names):
        source = ROOT / name.decode()
        if source.is_file():
            target = destination / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    subprocess.run(["git", "init", "-q"], cwd=destination, check=True)


def repro(workdir: Path) -> tuple[float, float, list[str]]:
    """Wall seconds, peak GiB and the stages run by one `dvc repro`."""
    env = os.environ | {"PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    start = time.perf_counter()
    with PeakMemory() as memory:
        done = subprocess.run(
            [sys.executable, "-m", "dvc", "repro"],
            cwd=workdir,
            env=env,
            capture_output=True,
            text=True,
        )
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"dvc repro failed in {workdir}:\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}")
    stages = re.findall(r"Running stage '([^']+)'", done.stdout)
    return wall, memory.peak_bytes / 2**30, stages


def edit_smoothing(workdir: Path) -> None:
    """smoothing.width_fraction 0.025 -> 0.03, as a student would in an editor."""
    path = workdir / "params.yaml"
    text = path.read_text()
    edited = re.sub(r"(\n  width_fraction: )0\.025", r"\g<1>0.03", text, count=1)
    if edited == text:
        sys.exit(f"{path}: smoothing.width_fraction 0.025 not found")
    path.write_text(edited)


def main() -> None:
    workdir = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tempfile.mkdtemp(prefix="rebuild-"))
    checkout(workdir)
    print(f"workdir {workdir}, load average {os.getloadavg()[0]:.1f}, {os.cpu_count()} cores")
    results = {}
    results["full rebuild"] = repro(workdir)
    edit_smoothing(workdir)
    results["smoothing edit"] = repro(workdir)
    results["no-op"] = repro(workdir)
    print(f"{'build':<16}{'wall s':>9}{'target s':>10}{'peak GiB':>10}  stages run")
    for name, (wall, peak, stages) in results.items():
        ran = ", ".join(stages) if stages else "none"
        print(f"{name:<16}{wall:>9.1f}{TARGETS_S[name]:>10.0f}{peak:>10.2f}  {ran}")
    if len(sys.argv) <= 1:
        shutil.rmtree(workdir, ignore_errors=True)


if __name__ == "__main__":
    main()
