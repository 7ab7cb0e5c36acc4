"""The manuscript's mode is whether the virtual experiment's reports are in ``reports/stages/``:
all of them (the virtual build), none (a lab's); a partial set stops it."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from granular_impact.manuscript.build import ManuscriptError
from granular_impact.manuscript.values import (
    VIRTUAL_METRICS,
    is_virtual,
    virtual_metrics,
    write_values,
)


def _metrics(folder: Path, names: tuple[str, ...]) -> Path:
    folder.mkdir()
    (folder / "collapse.json").write_text("{}")
    for name in names:
        (folder / f"{name}.json").write_text(json.dumps({"from": name}))
    return folder


def test_virtual_mode_reads_every_check(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", VIRTUAL_METRICS)
    assert is_virtual(folder)
    assert virtual_metrics(folder) == {name: {"from": name} for name in VIRTUAL_METRICS}


def test_lab_mode_reads_none(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", ())
    assert not is_virtual(folder)
    assert virtual_metrics(folder) == {}


@pytest.mark.parametrize(
    ("present", "missing"),
    [
        (("virtual_experiment", "validation"), r"numerics\.json, \S+stability\.json are missing"),
        (("validation",), r"virtual_experiment\.json, .*stability\.json are missing"),
    ],
)
def test_a_partial_set_stops_the_build(tmp_path: Path, present, missing) -> None:
    folder = _metrics(tmp_path / "m", present)
    with pytest.raises(ManuscriptError, match=missing):
        virtual_metrics(folder)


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
