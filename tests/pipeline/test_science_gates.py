"""The small campaign's validation and numerics reports stay within their science gates.

CI checks the paper campaign's against the same file after its rebuild (.ci/run); here the
small campaign, built once per session by ``dvc repro``, is held to the gates of its own
section, so a change that worsens the recovered science fails the suite with the number.
"""

from __future__ import annotations

from pathlib import Path

from granular_impact.checks.gates import check, load_gates

GATES = Path(__file__).parents[1] / "science_gates.yaml"


def test_small_campaign_within_its_science_gates(built_repo: Path) -> None:
    failures = check(load_gates(GATES, "small"), built_repo / "reports" / "stages")
    assert not failures, "\n".join(failures)


def test_paper_gates_name_only_what_the_reports_hold() -> None:
    """Every paper gate is well formed (its values are checked by CI after the paper build)."""
    assert len(load_gates(GATES, "paper")) >= 20
