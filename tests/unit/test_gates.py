"""The science gates refuse a report that crosses a bound, with the number and the bound."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granular_impact.checks.gates import GateError, check, load_gates, main


def write(tmp_path: Path, gates: str, report: dict) -> tuple[Path, Path]:
    (tmp_path / "gates.yaml").write_text(gates)
    (tmp_path / "reports").mkdir()
    (tmp_path / "reports" / "validation.json").write_text(json.dumps(report))
    return tmp_path / "gates.yaml", tmp_path / "reports"


REPORT = {
    "stops": {"v_i_max_abs_error_rel": 0.004},
    "drag": {"a_s1": {"coverage_2_sigma": 0.95}, "b_s0.5": {"coverage_2_sigma": 0.85}},
}


def test_every_group_is_checked_and_a_crossing_is_named(tmp_path: Path) -> None:
    gates, reports = write(
        tmp_path,
        "paper:\n"
        "  - {path: [validation, stops, v_i_max_abs_error_rel], max: 0.005}\n"
        "  - {path: [validation, drag, '*', coverage_2_sigma], min: 0.9}\n",
        REPORT,
    )
    failures = check(load_gates(gates, "paper"), reports)
    assert failures == ["validation.drag.b_s0.5.coverage_2_sigma = 0.85 is below its gate 0.9"]
    assert main([str(gates), str(reports), "--campaign", "paper"]) == 1


def test_within_the_gates_passes(tmp_path: Path, capsys) -> None:
    gates, reports = write(
        tmp_path,
        "small:\n  - {path: [validation, drag, '*', coverage_2_sigma], min: 0.8}\n",
        REPORT,
    )
    assert main([str(gates), str(reports), "--campaign", "small"]) == 0
    assert "1 gates, 0 crossed" in capsys.readouterr().out


@pytest.mark.parametrize("value", [None, "0.9", float("nan"), False])
def test_a_missing_or_non_numeric_value_fails(tmp_path: Path, value) -> None:
    gates, reports = write(
        tmp_path,
        "paper:\n  - {path: [validation, stops, v_i_max_abs_error_rel], min: 0.5, max: 1}\n",
        {"stops": {"v_i_max_abs_error_rel": value}},
    )
    assert len(check(load_gates(gates, "paper"), reports)) == 1


@pytest.mark.parametrize(
    "text",
    [
        "paper:\n  - {path: [validation, stops, nowhere], max: 1}\n",
        "paper:\n  - {path: [validation, stops], maximum: 1}\n",
        "paper:\n  - {path: validation.stops, max: 1}\n",
        "paper:\n  - {path: [validation, stops, v_i_max_abs_error_rel]}\n",
        "small: []\n",
    ],
    ids=["missing-key", "unknown-bound", "path-not-a-list", "no-bound", "no-campaign"],
)
def test_a_bad_gates_file_is_refused(tmp_path: Path, text: str) -> None:
    gates, reports = write(tmp_path, text, REPORT)
    with pytest.raises(GateError):
        check(load_gates(gates, "paper"), reports)
    assert main([str(gates), str(reports), "--campaign", "paper"]) == 2
