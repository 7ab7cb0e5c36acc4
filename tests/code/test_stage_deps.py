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
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.code.imports import closure, imported, notebook_imports
from tests.helpers import ROOT

STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
PROBE = ROOT / "tests" / "code" / "params_probe"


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


def test_the_params_probe_records_the_keys_read(tmp_path: Path) -> None:
    """What ``tests/pipeline/test_rebuild.py`` checks each stage's ``params:`` against: the keys
    read after loading, once each, a mapping section whole, the fields a ``replace`` copy carried
    over (not those it changed), a pickled copy's (a worker's); nothing the loader's validation
    reads."""
    code = (
        "import dataclasses\n"
        "from granular_impact import params\n"
        "p = params.load('params.yaml')\n"
        "p.smoothing.width_fraction, p.smoothing.width_fraction, p.targets['sand']\n"
        "p.tracking.method.lost_correlation\n"
        "d = dataclasses.replace(p.drag, dz_cm=0.1, kp_cutoff=0.1)\n"
        "d.dz_cm, d.min_relative_dk\n"
        "import pickle\n"
        "pickle.loads(pickle.dumps(p.camera)).shutter_s\n"
    )
    log = tmp_path / "keys"
    env = {**os.environ, "PYTHONPATH": str(PROBE), "GRANULAR_IMPACT_PARAMS_LOG": str(log)}
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, check=True)
    assert log.read_text().split() == [
        "smoothing.width_fraction",
        "targets",
        "tracking.method.lost_correlation",
        "drag.min_relative_dk",
        "camera.shutter_s",
    ]
