"""A build right after a full one does nothing (two clean builds giving the same bytes is
tests/test_rebuild.py, and CI rebuilds the paper campaign against the committed dvc.lock).

On a copy of the repository running the small campaign through every stage of dvc.yaml, so a
stage added later is covered without editing this test.
"""

from __future__ import annotations

import json
from pathlib import Path

from tests.helpers import dvc


def test_repro_after_a_full_build_does_nothing(built_repo: Path) -> None:
    lock = (built_repo / "dvc.lock").read_bytes()
    done = dvc(built_repo, "repro")
    assert "Running stage" not in done.stdout, done.stdout
    assert json.loads(dvc(built_repo, "status", "--json").stdout) == {}
    assert (built_repo / "dvc.lock").read_bytes() == lock
