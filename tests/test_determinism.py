"""Two builds from clean give the same bytes, and a build right after a full one does nothing.

Both on a copy of the repository running the small campaign through every stage of dvc.yaml,
so a stage added later (figures, manuscript) is covered without editing this test. The executed
notebooks (reports/notebooks) are not DVC outputs and carry timestamps; they are not compared.
"""

from __future__ import annotations

import json
from pathlib import Path

from .conftest import copy_repository, dvc, outputs_digest


def test_two_clean_builds_are_byte_identical(built_repo: Path, tmp_path: Path) -> None:
    second = copy_repository(tmp_path / "second")
    dvc(second, "repro")
    first_digest, second_digest = outputs_digest(built_repo), outputs_digest(second)
    assert first_digest.keys() == second_digest.keys()
    differing = [p for p in first_digest if first_digest[p] != second_digest[p]]
    assert not differing, f"outputs differ between two clean builds: {differing}"
    assert (built_repo / "dvc.lock").read_text() == (second / "dvc.lock").read_text()
    assert not list(second.glob("data/.*.partial")), "staging folders left behind"


def test_repro_after_a_full_build_does_nothing(built_repo: Path) -> None:
    lock = (built_repo / "dvc.lock").read_bytes()
    done = dvc(built_repo, "repro")
    assert "Running stage" not in done.stdout, done.stdout
    assert json.loads(dvc(built_repo, "status", "--json").stdout) == {}
    assert (built_repo / "dvc.lock").read_bytes() == lock
