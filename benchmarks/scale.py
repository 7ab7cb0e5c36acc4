"""Synthesis and tracking of a campaign 4 times the paper's, against the paper campaign.

Usage: python benchmarks/scale.py [params.yaml] [--factor 4] [--repeats 2]

The large campaign repeats every run of the paper campaign ``factor`` times (each series'
``repeats`` multiplied), written as its own params file in a temporary folder; the repository's
params.yaml is not touched. Prints wall time and peak memory (RSS of the process tree) of both
campaigns: memory must not grow with the number of runs, time no faster than linearly.

Synthesis is timed until its videos are on disk (``os.sync`` inside the timing): otherwise the
paper campaign's 2 GiB would fit in the page cache's dirty limit and the large campaign's 8 GiB
would not, and the two would measure different things. Tracking then reads from the page cache.
Each campaign is tracked ``repeats`` times with 1 worker and with 2, alternately, so that a
change of load hits both; the speedup is the ratio of the fastest of each, and every time is
printed. 2 workers must be at least 1.6 times faster than 1. CPU-only tasks through the same
scheduler give the ceiling that other work on the machine leaves (the load average is printed
with every figure). All data go under the system temporary folder and are deleted afterwards.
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

from granular_impact import params
from granular_impact.parallel import map_runs
from granular_impact.synthesis import synthesize_campaign
from granular_impact.tracking import track_campaign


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


def machine_speedup() -> float:
    """1-worker over 2-worker time of CPU-only tasks through the same map_runs: the ceiling that
    other work on the machine leaves for the tracking speedup."""
    one = measure(lambda: map_runs(burn, range(16), workers=1, desc="cpu"))[1]
    two = measure(lambda: map_runs(burn, range(16), workers=2, desc="cpu"))[1]
    return one.wall_s / two.wall_s


def scaled_params(source: Path, factor: int, folder: Path) -> params.Params:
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
    return params.load(path)


def synthesize_to_disk(config: params.Params, folder: Path) -> int:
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


def track_alternately(raw: Path, out: Path, method, repeats: int) -> dict[int, list[Measure]]:
    """Track ``raw`` ``repeats`` times with 1 worker and with 2, alternately."""
    times: dict[int, list[Measure]] = {1: [], 2: []}
    for _ in range(repeats):
        for workers in (1, 2):
            times[workers].append(
                measure(lambda w=workers: track_campaign(raw, out / f"w{w}", method, w))[1]
            )
    return times


def fastest(measures: list[Measure]) -> Measure:
    return min(measures, key=lambda m: m.wall_s)


def speedup_line(label: str, times: dict[int, list[Measure]]) -> str:
    """1-worker over 2-worker time (fastest of each), every time, and the machine's ceiling."""
    ceiling = machine_speedup()
    one, two = fastest(times[1]), fastest(times[2])
    ratio = one.wall_s / two.wall_s
    verdict = "meets" if ratio >= 1.6 else "MISSES"
    every = "; ".join(
        f"{w} worker(s) " + " ".join(f"{m.wall_s:.1f}" for m in times[w]) for w in (1, 2)
    )
    return (
        f"{label}: 1 worker {one.wall_s:.1f} s, 2 workers {two.wall_s:.1f} s, speedup "
        f"{ratio:.2f}x ({verdict} the 1.6x target; CPU-only tasks reach {ceiling:.2f}x on this "
        f"machine now, load {os.getloadavg()[0]:.2f}); every run: {every}"
    )


def campaign(
    label: str, config: params.Params, folder: Path, repeats: int
) -> tuple[int, Measure, Measure, str]:
    """Synthesise and track one campaign: (runs, synthesis, 2-worker tracking, speedup line)."""
    runs, synth = measure(lambda: synthesize_to_disk(config, folder))
    times = track_alternately(folder / "raw", folder / "tracks", config.tracking.method, repeats)
    return runs, synth, fastest(times[2]), speedup_line(label, times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("params", nargs="?", default="params.yaml", type=Path)
    parser.add_argument("--factor", type=int, default=4)
    parser.add_argument("--repeats", type=int, default=2, help="tracking runs per worker count")
    args = parser.parse_args()
    paper = params.load(args.params)
    paper = dataclasses.replace(
        paper, synthesize=dataclasses.replace(paper.synthesize, campaign="paper")
    )
    print(f"cores {os.cpu_count()}, load average at start {os.getloadavg()}")
    print(f"{'':<22} {'runs':>5} {'wall s':>8} {'s/run':>8} {'peak GiB':>9}")
    with tempfile.TemporaryDirectory(prefix="scale-paper-") as tmp:
        runs, synth, track, paper_speedup = campaign("paper", paper, Path(tmp), args.repeats)
        print(_line("paper synthesis", runs, synth, None, runs))
        print(_line("paper tracking", runs, track, None, runs))
    with tempfile.TemporaryDirectory(prefix="scale-large-") as tmp:
        folder = Path(tmp)
        large = scaled_params(args.params, args.factor, folder)
        big = campaign(f"x{args.factor}", large, folder, args.repeats)
        print(_line(f"x{args.factor} synthesis", big[0], big[1], synth, runs))
        print(_line(f"x{args.factor} tracking", big[0], big[2], track, runs))
    print("tracking with 2 workers against 1 (fastest of each):")
    print(f"  {paper_speedup}")
    print(f"  {big[3]}")
    print(f"load average at end {os.getloadavg()}")


if __name__ == "__main__":
    main()
