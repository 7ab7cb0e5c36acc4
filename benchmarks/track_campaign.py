"""Wall time and peak memory of tracking the campaign, against the number of videos.

Usage: python benchmarks/track_campaign.py [data/raw]

Tracks disjoint subsets of the raw folder's videos (shuffled with a fixed seed; sizes m, 2m and
4m, or m and 2m for a small campaign, m a multiple of tracking.workers) with the params.yaml
tracking settings, largest first, and prints time and the peak RSS of the whole process tree.
Disjoint subsets read no video another subset has already brought into the page cache, and
each subset's files are read once before its clock starts, so every subset is timed on the same
footing (from memory) whatever ran before. PASS: the time per video of the largest subset is
within 20 % of the smallest's (no worse than linear), and its peak memory within 20 % + 50 MiB
(memory does not grow with the number of videos).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
from memory import PeakMemory

from granular_impact import params
from granular_impact.stages.track import track_campaign

TIME_GROWTH, MEMORY_GROWTH, MEMORY_SLACK = 1.2, 1.2, 50 * 2**20


def subset_sizes(n_videos: int, workers: int) -> list[int]:
    """m, 2m, 4m (or m, 2m) disjoint subsets fitting in ``n_videos``, m a multiple of workers."""
    for doublings in (3, 2):
        m = workers * (n_videos // ((2**doublings - 1) * workers))
        if m >= workers:
            return [m * 2**i for i in range(doublings)]
    raise SystemExit(f"{n_videos} videos: too few for two subsets of {workers} workers or more")


def _subset(raw: Path, runs: pd.DataFrame, tmp: Path) -> Path:
    """A raw folder holding only ``runs`` (videos linked, not copied), their files read once."""
    (tmp / "videos").mkdir(parents=True)
    (tmp / "calibration").mkdir()
    columns = [c for c in ("video", "contact_video") if c in runs.columns]
    for path in sorted({p for c in columns for p in runs[c].dropna()}):
        for suffix in (".cih", ".mraw"):
            source = (raw / path).with_suffix(suffix)
            target = (tmp / path).with_suffix(suffix)
            target.symlink_to(source.resolve())
            with open(source, "rb") as file:
                while file.read(1 << 24):
                    pass
    runs.to_csv(tmp / "runs.csv", index=False)
    return tmp


def main() -> None:
    raw = Path(sys.argv[1] if len(sys.argv) > 1 else "data/raw")
    config = params.load("params.yaml").tracking
    runs = pd.read_csv(raw / "runs.csv")
    order = np.random.default_rng(0).permutation(len(runs))
    sizes = subset_sizes(len(runs), config.workers)
    starts = np.cumsum([0, *sizes])
    print(f"{'videos':>6} {'MB':>8} {'wall s':>8} {'s/video':>8} {'peak GiB':>9}")
    measured = {}
    for count, start in sorted(zip(sizes, starts, strict=False), reverse=True):
        subset_runs = runs.iloc[order[start : start + count]]
        with tempfile.TemporaryDirectory() as tmp:
            subset = _subset(raw, subset_runs, Path(tmp) / "raw")
            size = sum((raw / v).with_suffix(".mraw").stat().st_size for v in subset_runs.video)
            with PeakMemory() as memory:
                begin = time.perf_counter()
                track_campaign(subset, Path(tmp) / "tracks", config.method, config.workers)
                wall = time.perf_counter() - begin
        measured[count] = (wall / count, memory.peak_bytes)
        print(
            f"{count:>6} {size / 1e6:>8.0f} {wall:>8.1f} {wall / count:>8.3f} "
            f"{memory.peak_bytes / 2**30:>9.2f}"
        )
    (small_time, small_peak), (large_time, large_peak) = measured[min(sizes)], measured[max(sizes)]
    time_ok = large_time <= TIME_GROWTH * small_time
    memory_ok = large_peak <= MEMORY_GROWTH * small_peak + MEMORY_SLACK
    print(f"(load average {os.getloadavg()[0]:.2f})")
    print(
        f"s/video {max(sizes)} videos / {min(sizes)} videos   {large_time / small_time:6.2f}  "
        f"(<= {TIME_GROWTH})   {'PASS' if time_ok else 'FAIL'}"
    )
    print(
        f"peak    {max(sizes)} videos / {min(sizes)} videos   {large_peak / small_peak:6.2f}  "
        f"(<= {MEMORY_GROWTH} + {MEMORY_SLACK / 2**20:.0f} MiB)   {'PASS' if memory_ok else 'FAIL'}"
    )
    print("PASS" if time_ok and memory_ok else "FAIL")


if __name__ == "__main__":
    main()
