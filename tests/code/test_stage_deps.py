"""Every stage depends on the code it runs, derived from the imports, and the params probe works.

A stage lists its notebook and its manifest, ``data/code/<lab|virtual>/<notebook>.txt``, which
the stage ``code`` (``virtual-code`` for virtual/) writes from the notebook's imports
(``granular_impact.pipeline.code_deps``): a module missing from it would leave stale outputs
that `dvc repro` calls up to date; one in it but not used would re-run the stage for nothing.
The imports are read from the source (the notebooks' code cells, then each module's imports,
those inside functions included), so the check costs no import and covers code paths a run may
not take.
"""

from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granular_impact.pipeline.code_deps import (
    closure,
    imported,
    manifest,
    module_manifest,
    write_manifests,
)
from tests.helpers import ROOT, notebook_stages

STAGES = notebook_stages()
PROBE = ROOT / "tests" / "code" / "params_probe"
#: The notebooks' folder -> the folder of their manifests, and the stage that writes them.
ROOMS = {
    "notebooks": ("data/code/lab", ROOT / "dvc.yaml", "code"),
    "virtual/notebooks": ("data/code/virtual", ROOT / "virtual" / "dvc.yaml", "virtual-code"),
}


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


@pytest.mark.parametrize("stage", STAGES, ids=lambda s: s.name)
def test_stage_depends_on_its_notebook_and_its_manifest(stage) -> None:
    folder, notebook = stage.notebook.rsplit("/", 1)
    manifests = ROOMS[folder][0]
    assert stage.notebook in stage.deps
    assert f"{manifests}/{Path(notebook).stem}.txt" in stage.deps
    assert not [d for d in stage.deps if d.startswith("src/")], "modules go through the manifest"


@pytest.mark.parametrize("folder", ROOMS)
def test_the_code_stage_writes_every_manifest_from_the_source(folder: str) -> None:
    manifests, dvc_yaml, name = ROOMS[folder]
    stage = yaml.safe_load(dvc_yaml.read_text())["stages"][name]
    assert stage["deps"] == ["src/granular_impact", folder]
    assert stage["outs"] == [manifests]
    assert f"code_deps {folder} {manifests}" in stage["cmd"]


def test_the_site_stage_depends_on_its_module_manifest() -> None:
    """The one stage that runs a module, not a notebook: its manifest holds that module and
    what it imports (not the notebook engine), and the code stage writes it."""
    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    module = "granular_impact.manuscript.site"
    assert stages["site"]["cmd"].startswith(f"python -m {module} ")
    assert "data/code" in stages["site"]["deps"]  # data/code/lab/site.txt, and the hashes it quotes
    assert not [d for d in stages["site"]["deps"] if d.startswith("src/")]
    assert module in stages["code"]["cmd"].split()
    text = module_manifest(module)
    assert "src/granular_impact/manuscript/tex_html.py" in text
    assert "notebook_engine" not in text


@pytest.mark.parametrize("dvc_yaml", ["dvc.yaml", "virtual/dvc.yaml"])
def test_every_module_stage_depends_on_its_module_manifest(dvc_yaml: str) -> None:
    """A stage that runs a module of the package (``python -m granular_impact.X``), not a
    notebook, depends on ``<manifests>/<X's last name>.txt``, which its code stage writes."""
    stages = yaml.safe_load((ROOT / dvc_yaml).read_text())["stages"]
    room = "virtual" if dvc_yaml.startswith("virtual") else "lab"
    manifests, code = f"data/code/{room}", {"virtual": "virtual-code", "lab": "code"}[room]
    found = 0
    for name, stage in stages.items():
        for cmd in [stage["cmd"]] if isinstance(stage["cmd"], str) else stage["cmd"]:
            module = re.match(r"python -m (granular_impact\.\S+)", cmd)
            if module and name != code:
                found += 1
                manifest = f"{manifests}/{module[1].rsplit('.', 1)[1]}.txt"
                # The site depends on all of data/code (it quotes the manifests' hashes).
                assert any(f"{manifest}/".startswith(f"{d}/") for d in stage["deps"]), name
                assert module[1] in stages[code]["cmd"].split(), name
    assert found >= 2


@pytest.mark.parametrize(
    ("dvc_yaml", "check", "files"),
    [("dvc.yaml", "params", ["params.yaml"]),
     ("virtual/dvc.yaml", "virtual-params", ["params.yaml", "virtual/params.yaml"])],
)  # fmt: skip
def test_every_stage_that_reads_params_depends_on_their_check(
    dvc_yaml: str, check: str, files: list[str]
) -> None:
    """The check stage of each dvc.yaml runs check-params on its files, depends on them and on
    the command line's manifest, and writes a stamp (git-tracked) that every stage with
    ``params:`` depends on, so that DVC runs the check before any of them empties its outputs."""
    stages = yaml.safe_load((ROOT / dvc_yaml).read_text())["stages"]
    manifests = "data/code/" + ("virtual" if dvc_yaml.startswith("virtual") else "lab")
    (out,) = stages[check]["outs"]
    ((stamp, options),) = out.items()
    assert options == {"cache": False}
    assert stages[check]["cmd"].split() == [
        "python", "-m", "granular_impact.pipeline.cli", "check-params", *files, "--stamp", stamp
    ]  # fmt: skip
    assert stages[check]["deps"] == [*files, f"{manifests}/cli.txt"]
    code = "code" if manifests.endswith("lab") else "virtual-code"
    assert "granular_impact.pipeline.cli" in stages[code]["cmd"].split()
    readers = [name for name, stage in stages.items() if "params" in stage]
    assert len(readers) >= 6
    assert [name for name in readers if stamp not in stages[name]["deps"]] == []


def test_a_manifest_lists_exactly_what_the_notebook_runs(tmp_path: Path) -> None:
    """The drag notebook's manifest holds the drag modules and the engine, not the tracker's;
    an edit to the tracker changes the track manifest only."""
    src = tmp_path / "src"
    shutil.copytree(ROOT / "src" / "granular_impact", src / "granular_impact")
    before = write_manifests(ROOT / "notebooks", tmp_path / "before", src)
    drag = (tmp_path / "before" / "drag.txt").read_text()
    assert "src/granular_impact/analysis/drag.py" in drag
    assert "src/granular_impact/stages/drag.py" in drag
    assert "src/granular_impact/pipeline/notebook_engine.py" in drag
    assert "analysis/tracking.py" not in drag and "experiment/" not in drag
    with (src / "granular_impact" / "analysis" / "tracking.py").open("a") as module:
        module.write("\n# an edit\n")
    after = write_manifests(ROOT / "notebooks", tmp_path / "after", src)
    changed = [a.stem for a, b in zip(before, after, strict=True) if a.read_text() != b.read_text()]
    assert changed == ["track"]
    assert manifest(ROOT / "notebooks" / "drag.ipynb", src) == drag


def test_the_params_probe_records_the_keys_read(tmp_path: Path) -> None:
    """What ``tests/pipeline/test_rebuild.py`` checks each stage's ``params:`` against: the keys
    read after loading, once each, with their file; a mapping section whole, the fields a
    ``replace`` copy carried over (not those it changed), a pickled copy's (a worker's); nothing
    the loader's checks read."""
    code = (
        "import dataclasses\n"
        "from granular_impact import params\n"
        "from granular_impact.analysis.config import DragConfig, SmoothingConfig\n"
        "from granular_impact.checks import config\n"
        "p = config.load('virtual/params.yaml', 'params.yaml')\n"
        "p.smoothing.width_fraction, p.smoothing.width_fraction, p.targets['sand']\n"
        "p.tracking.method.lost_correlation\n"
        "d = dataclasses.replace(p.drag, dz_cm=0.1, kp_cutoff=0.1)\n"
        "d.dz_cm, d.min_relative_dk\n"
        "import pickle\n"
        "pickle.loads(pickle.dumps(p.camera)).shutter_s\n"
        "params.section('params.yaml', 'drag', DragConfig).taper_cm\n"
    )
    log = tmp_path / "keys"
    env = {**os.environ, "PYTHONPATH": str(PROBE), "GRANULAR_IMPACT_PARAMS_LOG": str(log)}
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, check=True)
    lab, virtual = str(ROOT / "params.yaml"), str(ROOT / "virtual" / "params.yaml")
    assert [tuple(line.split("\t")) for line in log.read_text().splitlines()] == [
        (lab, "smoothing.width_fraction"),
        (virtual, "targets"),
        (lab, "tracking.method.lost_correlation"),
        (lab, "drag.min_relative_dk"),
        (virtual, "camera.shutter_s"),
        (lab, "drag.taper_cm"),
    ]
