"""The reviewer's loop end to end (``scripts/review.sh``'s module): on a copy of the session's
small build, committed, a baseline and a two-value sweep of the smoothing window as named DVC
experiments, and the table; no committed file is left modified."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

from granular_impact.pipeline import review
from tests.helpers import REBUILD_ENV, linked_repository

pytestmark = [
    pytest.mark.full,
    pytest.mark.skipif(
        shutil.which("latexmk") is None, reason="needs TeX (scripts/install-tex.sh)"
    ),
]


def _git(repo: Path, *args: str) -> str:
    identity = ["-c", "user.name=review", "-c", "user.email=review@example.org"]
    return subprocess.run(
        ["git", *identity, *args], cwd=repo, check=True, capture_output=True, text=True
    ).stdout


def test_a_two_value_sweep_against_its_own_baseline(
    built_repo: Path, tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys
) -> None:
    repo = linked_repository(built_repo, tmp_path / "repo")
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "the small campaign, built")
    before = _git(repo, "status", "--porcelain")
    for name, value in REBUILD_ENV.items():
        monkeypatch.setenv(name, value)
    monkeypatch.chdir(repo)
    assert review.main(["smoothing.width_fraction=0.02,0.03", "--jobs", "2"]) == 0
    lines = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert lines[0] == ["experiment", "baseline", "review-1", "review-2"]
    assert lines[1] == ["smoothing.width_fraction", "(committed)", "0.02", "0.03"]
    assert len(lines) > 3  # a headline metric at least moves with the window
    figures = next(line for line in lines if line[:2] == ["figures", "changed"])
    assert "fig2" in figures  # z(t), v(t), a(t)
    assert lines[-1] == ["before", "and", "after:", str(repo / "scratch/review/review/index.html")]
    page = (repo / "scratch/review/review/index.html").read_text()
    assert 'src="baseline/figure-2.png"' in page and 'src="review-1/figure-2.png"' in page
    assert (repo / "scratch/review/review/review-2/figure-2.png").is_file()
    assert _git(repo, "status", "--porcelain") == before
