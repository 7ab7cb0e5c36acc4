"""The manuscript's mode is ``manuscript.validation``, checked against the virtual experiment's
reports that ``reports/stages/`` holds: a missing check, or a stale one in a lab's build, stops
it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granular_impact.manuscript.build import ManuscriptError
from granular_impact.manuscript.values import VIRTUAL_METRICS, virtual_metrics, write_values


def _metrics(folder: Path, names: tuple[str, ...]) -> Path:
    folder.mkdir()
    (folder / "collapse.json").write_text("{}")
    for name in names:
        (folder / f"{name}.json").write_text(json.dumps({"from": name}))
    return folder


def test_virtual_mode_reads_every_check(tmp_path: Path) -> None:
    metrics = virtual_metrics(_metrics(tmp_path / "m", VIRTUAL_METRICS), validation=True)
    assert metrics == {name: {"from": name} for name in VIRTUAL_METRICS}


def test_lab_mode_reads_none(tmp_path: Path) -> None:
    assert virtual_metrics(_metrics(tmp_path / "m", ()), validation=False) == {}


def test_a_missing_check_stops_the_virtual_build(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", ("virtual_experiment", "validation"))
    with pytest.raises(ManuscriptError, match=r"numerics\.json, \S+stability\.json are missing"):
        virtual_metrics(folder, validation=True)


def test_a_stale_check_stops_the_lab_build(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", ("validation",))
    with pytest.raises(ManuscriptError, match=r"lab mode.*validation\.json is there"):
        virtual_metrics(folder, validation=False)


@pytest.mark.parametrize(
    ("virtual", "switch"), [(True, "\\virtualtrue"), (False, "\\virtualfalse")]
)
def test_values_tex_sets_the_mode_before_the_macros(tmp_path: Path, virtual, switch) -> None:
    path = tmp_path / "values.tex"
    write_values({"NRuns": "13", "KiMax": "4.1"}, path, virtual)
    assert path.read_text().splitlines()[1:] == [
        switch,
        "\\newcommand{\\KiMax}{4.1}",
        "\\newcommand{\\NRuns}{13}",
    ]
