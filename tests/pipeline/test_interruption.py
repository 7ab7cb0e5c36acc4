"""A pipeline interrupted mid-stage leaves nothing a later stage could take for whole, and the
next ``dvc repro`` completes with the same bytes as an uninterrupted build.

The interruption reaches the whole process group, as Ctrl-C (SIGINT) in a terminal or a killed
job (SIGKILL) does: dvc, papermill and what they started.
"""

from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import time
from pathlib import Path

import psutil
import pytest

from granular_impact.io.outputs import MARKER, staging_pattern
from tests.helpers import DVC, REBUILD_ENV, dvc, linked_repository, outputs_digest

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full


def _digest(folder: Path) -> dict[str, str]:
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest() for p in sorted(folder.iterdir())}


def _interrupt_tracking(repo: Path, sig: signal.Signals) -> None:
    """Start the track stage and send ``sig`` once it has begun writing its output.

    The staging folder appears before the first video is tracked: waiting for a written track
    instead lets the stage finish first on an idle machine (six videos take half a second). The
    wait is for its marker: a writer killed between creating the folder and marking it leaves
    an empty folder that no later writer may take for its own.
    """
    process = subprocess.Popen(
        [DVC, "repro", "--force", "--single-item", "track"],
        cwd=repo,
        env=REBUILD_ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
        # A background job of a non-interactive shell (as CI runners start tests) inherits
        # SIGINT ignored; give dvc the disposition it has in a terminal.
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    marked = f"{staging_pattern(repo / 'data' / 'tracks')}/{MARKER}"
    while not list((repo / "data").glob(marked)) and time.monotonic() < deadline:
        time.sleep(0.005)
    assert process.poll() is None, "the stage ended before it could be interrupted"
    started = psutil.Process(process.pid).children(recursive=True)  # the kernel and its workers
    os.killpg(process.pid, sig)
    assert process.wait(timeout=60) != 0
    # The kernel runs in its own session: it must notice that papermill is gone and stop, with
    # its workers, rather than finish the stage behind dvc's back.
    _, alive = psutil.wait_procs(started, timeout=30)
    assert not alive, f"processes outlived the interruption: {alive}"


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGKILL], ids=["SIGINT", "SIGKILL"])
def test_interrupted_stage_then_repro(built_repo: Path, tmp_path: Path, sig) -> None:
    repo = tmp_path / "repo"
    linked_repository(built_repo, repo)
    _interrupt_tracking(repo, sig)
    tracks = repo / "data" / "tracks"
    if tracks.exists():
        # Killed papermill leaves the kernel up to a second before it notices; it may finish the
        # stage in that time, and then only a whole output may appear.
        assert sig == signal.SIGKILL, "an interrupted stage left its output folder"
        assert _digest(tracks) == _digest(built_repo / "data" / "tracks"), "a partial output"
    else:
        status = json.loads(dvc(repo, "status", "--json").stdout)
        assert "track" in status, "dvc must not take the interrupted stage for up to date"
    # A plain repro would restore the tracks from the cache; forced, the stage really runs again
    # over whatever the interruption left, and must give the bytes the lock records.
    done = dvc(repo, "repro", "--force", "--single-item", "track")
    assert "Running stage 'track'" in done.stdout
    assert json.loads(dvc(repo, "status", "--json").stdout) == {}
    assert outputs_digest(repo) == outputs_digest(built_repo)
    for lock in ("dvc.lock", "virtual/dvc.lock"):
        assert (repo / lock).read_bytes() == (built_repo / lock).read_bytes(), lock
    assert not list((repo / "data").glob(".*.partial")), "staging left after the re-run"
