"""The small campaign's validation and numerics reports stay within their science gates.

CI checks the paper campaign's against the same file after its rebuild (.ci/run); here the
small campaign, built once per session by ``dvc repro``, is held to the gates of its own
section, so a change that worsens the recovered science fails the suite with the number; the
paper campaign's committed collapse report is held to the paper's gates.
"""

from __future__ import annotations

from pathlib import Path

from granular_impact.checks.gates import check, load_gates

GATES = Path(__file__).parents[1] / "science_gates.yaml"


def test_small_campaign_within_its_science_gates(built_repo: Path) -> None:
    failures = check(load_gates(GATES, "small"), built_repo / "reports" / "stages")
    assert not failures, "\n".join(failures)


def test_committed_paper_reports_within_their_gates() -> None:
    """The paper campaign's reports that git carries (collapse.json; the others are DVC outputs,
    checked by CI after the paper build) are within every paper gate on them."""
    committed = Path(__file__).parents[2] / "reports" / "stages"
    gates = [g for g in load_gates(GATES, "paper") if (committed / f"{g.path[0]}.json").is_file()]
    assert {g.path[0] for g in gates} >= {"collapse"} and len(gates) >= 30
    failures = check(gates, committed)
    assert not failures, "\n".join(failures)
