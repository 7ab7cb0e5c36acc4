"""Wall time and peak memory of synthesising a campaign, against the issue's target for the
paper campaign (60 s, 2 GiB) scaled to the campaign's runs.

Usage: python benchmarks/synthesis.py [params.yaml]

Dirty pages are flushed (``os.sync``) before the clock starts, so that writing back what an
earlier command left in the page cache is not charged to this one, and again before it stops, so
that the data written are on disk as a camera's would be: the time is the same work every run.
"""

from __future__ import annotations

import dataclasses
import os
import sys
import tempfile
import time
from pathlib import Path

from memory import PeakMemory

from granular_impact import params
from granular_impact.experiment.campaign import plan
from granular_impact.experiment.synthesis import synthesize_campaign

#: The issue's targets for the paper campaign.
TARGET_S, TARGET_GIB = 60.0, 2.0


def main() -> None:
    config = params.load(sys.argv[1] if len(sys.argv) > 1 else "params.yaml")
    paper_runs = len(
        plan(
            dataclasses.replace(
                config, synthesize=dataclasses.replace(config.synthesize, campaign="paper")
            )
        )
    )
    with tempfile.TemporaryDirectory() as tmp, PeakMemory() as memory:
        os.sync()
        start = time.perf_counter()
        summary = synthesize_campaign(config, Path(tmp) / "raw", Path(tmp) / "truth")
        os.sync()
        wall = time.perf_counter() - start
        size = sum(p.stat().st_size for p in Path(tmp).rglob("*") if p.is_file())
    target_s = TARGET_S * len(summary) / paper_runs
    time_ok, memory_ok = wall <= target_s, memory.peak_bytes <= TARGET_GIB * 2**30
    print(
        f"campaign {config.synthesize.campaign!r}: {len(summary)} runs, "
        f"{config.synthesize.workers} workers (load average {os.getloadavg()[0]:.2f})"
    )
    print(
        f"wall time      {wall:8.1f} s   (target {target_s:.1f} s: {TARGET_S:g} s for the "
        f"{paper_runs} paper runs, pro rata)   {'PASS' if time_ok else 'FAIL'}"
    )
    print(
        f"peak memory    {memory.peak_bytes / 2**30:8.2f} GiB (target {TARGET_GIB:g} GiB, process "
        f"tree RSS)   {'PASS' if memory_ok else 'FAIL'}"
    )
    print(f"data written   {size / 2**30:8.2f} GiB")
    print("PASS" if time_ok and memory_ok else "FAIL")


if __name__ == "__main__":
    main()
