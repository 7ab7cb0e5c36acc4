"""Wall time and peak memory of tracking the campaign, against the number of videos.

Usage: python benchmarks/track_campaign.py [data/raw]

Tracks the first 24, 48 and all videos of the raw folder (linked into a temporary folder) with
the params.yaml tracking settings and prints time and the peak RSS of the whole process tree:
memory must not grow with the number of videos, time no faster than linearly.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import pandas as pd
from memory import PeakMemory

from granular_impact import params
from granular_impact.analysis.tracking import track_campaign


def _subset(raw: Path, runs: pd.DataFrame, tmp: Path) -> Path:
    """A raw folder holding only ``runs`` (videos linked, not copied)."""
    (tmp / "videos").mkdir(parents=True)
    for video in runs["video"]:
        for suffix in (".cih", ".mraw"):
            source = (raw / video).with_suffix(suffix)
            (tmp / video).with_suffix(suffix).symlink_to(source.resolve())
    runs.to_csv(tmp / "runs.csv", index=False)
    return tmp


def main() -> None:
    raw = Path(sys.argv[1] if len(sys.argv) > 1 else "data/raw")
    config = params.load("params.yaml").tracking
    runs = pd.read_csv(raw / "runs.csv")
    print(f"{'videos':>6} {'MB':>8} {'wall s':>8} {'s/video':>8} {'peak GiB':>9}")
    for count in sorted({min(24, len(runs)), min(48, len(runs)), len(runs)}):
        with tempfile.TemporaryDirectory() as tmp:
            subset = _subset(raw, runs.head(count), Path(tmp) / "raw")
            size = sum(
                (raw / v).with_suffix(".mraw").stat().st_size for v in runs.head(count).video
            )
            with PeakMemory() as memory:
                start = time.perf_counter()
                track_campaign(subset, Path(tmp) / "tracks", config.method, config.workers)
                wall = time.perf_counter() - start
        print(
            f"{count:>6} {size / 1e6:>8.0f} {wall:>8.1f} {wall / count:>8.3f} "
            f"{memory.peak_bytes / 2**30:>9.2f}"
        )


if __name__ == "__main__":
    main()
