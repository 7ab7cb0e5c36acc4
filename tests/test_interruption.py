"""A stage killed mid-way leaves nothing a later stage could take for whole, and a re-run
gives the same bytes as an uninterrupted run."""

from __future__ import annotations

import hashlib
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SCRIPT = """
import sys
from granular_impact.tracking import TrackerSettings, track_campaign
track_campaign(sys.argv[1], sys.argv[2], TrackerSettings(), workers=1)
"""


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def _start(raw: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", SCRIPT, str(raw), str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL])
def test_killed_tracking_leaves_no_partial_output(small_campaign, tmp_path: Path, sig) -> None:
    reference = tmp_path / "reference"
    assert (
        subprocess.run(
            [sys.executable, "-c", SCRIPT, str(small_campaign["raw"]), str(reference)], check=False
        ).returncode
        == 0
    )
    out = tmp_path / "tracks"
    process = _start(small_campaign["raw"], out)
    staging = tmp_path / ".tracks.partial"
    deadline = time.monotonic() + 60
    while not any(staging.glob("*.csv")) and time.monotonic() < deadline:
        time.sleep(0.02)  # kill it once some runs are written, before all are
    process.send_signal(sig)
    process.wait(timeout=60)
    assert process.returncode != 0
    assert not out.exists(), "an interrupted stage must not leave its output folder"
    rerun = _start(small_campaign["raw"], out)
    assert rerun.wait(timeout=120) == 0
    assert _digest(out) == _digest(reference)
    assert not staging.exists()
