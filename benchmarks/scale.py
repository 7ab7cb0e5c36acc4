"""Synthesis and tracking of a campaign 4 times the paper's, against the paper campaign.

Usage: python benchmarks/scale.py [virtual/params.yaml] [--factor 4] [--rounds 2]

The large campaign repeats every run of the paper campaign ``factor`` times (each series'
``repeats`` multiplied), written as its own params file in a temporary folder; the repository's
params.yaml is not touched. Prints wall time and peak memory (RSS of the process tree) of both
campaigns: memory must not grow with the number of runs, time no faster than linearly, and
tracking with 2 workers must be at least 1.6 times faster than with 1.

This machine's speed drifts by tens of per cent within minutes (other tenants of the host), so
figures that are compared are measured side by side:

- synthesis is timed until its videos are on disk (``os.sync`` inside the timing); otherwise
  the paper campaign's 2 GiB would stay in the page cache's dirty limit and the large
  campaign's 8 GiB would not, and the two would measure different things;
- both campaigns stay on disk (and in the page cache) while they are tracked in ``rounds``
  rounds, each tracking the paper and the large campaign with 1 and with 2 workers, beside
  CPU-only tasks through the same scheduler (the ceiling the machine allows at that moment);
  the fastest of each is compared and every time is printed.

All data go under the system temporary folder and are deleted afterwards.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import yaml
from memory import PeakMemory

from granular_impact.checks import config as checks
from granular_impact.checks.config import CheckParams
from granular_impact.experiment.synthesis import synthesize_campaign
from granular_impact.stages.track import track_campaign
from granular_impact.workers import map_runs


@dataclasses.dataclass(frozen=True)
class Measure:
    wall_s: float
    peak_gib: float
    load: tuple[float, float, float]


def measure(work: Callable[[], Any]) -> tuple[Any, Measure]:
    """``work()`` with its wall time, peak process-tree memory and the load average after it."""
    with PeakMemory() as memory:
        start = time.perf_counter()
        result = work()
        wall = time.perf_counter() - start
    return result, Measure(wall, memory.peak_bytes / 2**30, os.getloadavg())


def burn(_: object) -> int:
    """Pure CPU work with no I/O or memory traffic: what the cores themselves allow."""
    return sum(range(4_000_000))


def scaled_params(source: Path, factor: int, folder: Path) -> CheckParams:
    """The paper campaign with every series' repeats multiplied by ``factor``, as a params file."""
    raw = yaml.safe_load(source.read_text())
    name = f"paper_x{factor}"
    series = {k: dict(v) for k, v in raw["campaigns"]["paper"].items()}
    for cfg in series.values():
        cfg["repeats"] = cfg.get("repeats", 1) * factor
    raw["campaigns"][name] = series
    raw["synthesize"]["campaign"] = name
    path = folder / "params.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return checks.load(path)


def synthesize_to_disk(config: CheckParams, folder: Path) -> int:
    """Synthesise a campaign under ``folder`` and wait until its files are on disk; its runs."""
    summary = synthesize_campaign(config, folder / "raw", folder / "truth")
    os.sync()
    return len(summary)


def _line(label: str, runs: int, m: Measure, base: Measure | None, base_runs: int) -> str:
    text = f"{label:<22} {runs:>5} {m.wall_s:>8.1f} {m.wall_s / runs:>8.3f} {m.peak_gib:>9.2f}"
    if base is not None:
        text += f" {m.wall_s / base.wall_s:>7.2f}x time for {runs / base_runs:.0f}x runs,"
        text += f" {m.peak_gib / base.peak_gib:.2f}x memory"
    return text + f"   load {m.load[0]:.2f}"


def track_rounds(folders: dict[str, Path], method, rounds: int) -> dict[tuple[str, int], list]:
    """Every campaign tracked with 1 and 2 workers, and the CPU-only tasks, ``rounds`` times."""
    times: dict[tuple[str, int], list[Measure]] = {}
    for _ in range(rounds):
        for workers in (1, 2):
            cpu = measure(lambda w=workers: map_runs(burn, range(16), workers=w, desc="cpu"))
            times.setdefault(("cpu", workers), []).append(cpu[1])
        for name, folder in folders.items():
            for workers in (1, 2):
                out = folder / f"tracks-{workers}"
                track = measure(
                    lambda f=folder, o=out, w=workers: track_campaign(f / "raw", o, method, w)
                )
                times.setdefault((name, workers), []).append(track[1])
    return times


def fastest(measures: list[Measure]) -> Measure:
    return min(measures, key=lambda m: m.wall_s)


def speedup_line(name: str, times: dict[tuple[str, int], list[Measure]]) -> str:
    """1-worker over 2-worker time (fastest of each) and every time measured."""
    one, two = fastest(times[(name, 1)]), fastest(times[(name, 2)])
    ratio = one.wall_s / two.wall_s
    verdict = "" if name == "cpu" else (" meets 1.6x" if ratio >= 1.6 else " MISSES 1.6x")
    every = "; ".join(
        f"{w} worker(s) " + " ".join(f"{m.wall_s:.1f}" for m in times[(name, w)]) for w in (1, 2)
    )
    return f"{name:<6} speedup {ratio:.2f}x{verdict}   (every run, s: {every})"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("params", nargs="?", default="virtual/params.yaml", type=Path)
    parser.add_argument("--factor", type=int, default=4)
    parser.add_argument("--rounds", type=int, default=2, help="tracking rounds")
    args = parser.parse_args()
    paper = checks.load(args.params)
    paper = dataclasses.replace(
        paper, synthesize=dataclasses.replace(paper.synthesize, campaign="paper")
    )
    large_name = f"x{args.factor}"
    print(f"cores {os.cpu_count()}, load average at start {os.getloadavg()}")
    with (
        tempfile.TemporaryDirectory(prefix="scale-paper-") as small_tmp,
        tempfile.TemporaryDirectory(prefix="scale-large-") as large_tmp,
    ):
        folders = {"paper": Path(small_tmp), large_name: Path(large_tmp)}
        large = scaled_params(args.params, args.factor, folders[large_name])
        runs, synth = measure(lambda: synthesize_to_disk(paper, folders["paper"]))
        big_runs, big_synth = measure(lambda: synthesize_to_disk(large, folders[large_name]))
        times = track_rounds(folders, paper.tracking.method, args.rounds)
    print(f"{'':<22} {'runs':>5} {'wall s':>8} {'s/run':>8} {'peak GiB':>9}")
    print(_line("paper synthesis", runs, synth, None, runs))
    print(_line(f"{large_name} synthesis", big_runs, big_synth, synth, runs))
    for workers in (1, 2):
        base = fastest(times[("paper", workers)])
        print(_line(f"paper tracking, {workers}w", runs, base, None, runs))
        big = fastest(times[(large_name, workers)])
        print(_line(f"{large_name} tracking, {workers}w", big_runs, big, base, runs))
    print("2 workers against 1 (fastest of each; cpu: CPU-only tasks, the machine's ceiling now):")
    for name in ("paper", large_name, "cpu"):
        print(f"  {speedup_line(name, times)}")
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
