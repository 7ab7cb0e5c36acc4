"""Wall time and peak memory of synthesising the paper campaign (issue target: 60 s, 2 GiB).

Usage: python benchmarks/synthesis.py [params.yaml]
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

from memory import PeakMemory

from granular_impact import params
from granular_impact.experiment.synthesis import synthesize_campaign


def main() -> None:
    config = params.load(sys.argv[1] if len(sys.argv) > 1 else "params.yaml")
    with tempfile.TemporaryDirectory() as tmp, PeakMemory() as memory:
        start = time.perf_counter()
        summary = synthesize_campaign(config, Path(tmp) / "raw", Path(tmp) / "truth")
        wall = time.perf_counter() - start
        size = sum(p.stat().st_size for p in Path(tmp).rglob("*") if p.is_file())
    print(
        f"campaign {config.synthesize.campaign!r}: {len(summary)} runs, "
        f"{config.synthesize.workers} workers"
    )
    print(f"wall time      {wall:8.1f} s   (target 60 s)")
    print(f"peak memory    {memory.peak_bytes / 2**30:8.2f} GiB (target 2 GiB, process tree RSS)")
    print(f"data written   {size / 2**30:8.2f} GiB")


if __name__ == "__main__":
    main()
