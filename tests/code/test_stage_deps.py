"""Every stage lists as dependencies exactly the library modules its notebook runs.

A module missing from a stage's deps means an edit to it leaves stale outputs that `dvc repro`
calls up to date; a module listed but not used re-runs the stage for nothing. The imports are
read from the source (the notebooks' code cells, then each module's imports, those inside
functions included), so the check costs no import and covers code paths a run may not take.
The package ``__init__`` files are not listed: the subpackages' hold only a docstring, and the
top-level one only the lazy public API, which no stage uses (``test_layout`` checks both).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import yaml

from tests.code.imports import closure, imported, notebook_imports
from tests.helpers import ROOT

STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def test_the_import_reader_follows_relative_and_function_imports() -> None:
    code = (
        "import numpy\ndef f():\n    from ...io.runs import group_label\n    from . import style\n"
    )
    names = imported(ast.parse(code), "granular_impact.manuscript.figures")
    assert names == {
        "granular_impact.io.runs",
        "granular_impact.manuscript.figures",
        "granular_impact.manuscript.figures.style",
    }
    files = closure({"granular_impact.manuscript.figures.selection"})
    assert Path("src/granular_impact/io/runs.py") in files  # reached through an absolute import
    assert not any(f.name == "__init__.py" for f in files)


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_stage_lists_the_modules_it_runs(stage: str) -> None:
    notebook = ROOT / "notebooks" / f"{stage}.ipynb"
    assert f"notebooks/{stage}.ipynb" in STAGES[stage]["cmd"], f"{stage} does not run {notebook}"
    deps = {Path(d) for d in STAGES[stage]["deps"] if d.startswith("src/")}
    used = closure(notebook_imports(notebook))
    assert not used - deps, f"{stage}: imported but not in deps: {sorted(map(str, used - deps))}"
    assert not deps - used, f"{stage}: in deps but not imported: {sorted(map(str, deps - used))}"
