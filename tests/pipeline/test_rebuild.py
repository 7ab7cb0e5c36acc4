"""Two builds of the small campaign from clean, made the two ways a reader can make them.

Build A is `dvc repro` (the session's ``built_repo``, notebooks run in papermill's process by the
``inprocess`` engine). Build B runs every stage's notebook top to bottom in a Jupyter kernel of
the project (``granular-impact``), as a reviewer would, in the stages' order, given only the
output paths that dvc.yaml passes (without them a hand run writes into scratch/). Every DVC
output of the two (executed notebooks aside) must be byte-identical: the notebooks read the
params.yaml values, and nothing depends on the engine or the run.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import nbformat
import pytest
import yaml
from nbclient import NotebookClient

from tests.helpers import copy_repository, outputs_digest


@pytest.mark.skipif(shutil.which("latexmk") is None, reason="needs TeX (scripts/install-tex.sh)")
def test_hand_run_notebooks_rebuild_the_same_bytes(built_repo: Path, tmp_path: Path) -> None:
    by_hand = copy_repository(tmp_path / "hand")
    shutil.copy2(built_repo / "dvc.lock", by_hand / "dvc.lock")  # the lock a checkout carries
    stages = yaml.safe_load((by_hand / "dvc.yaml").read_text())["stages"]
    for name, stage in stages.items():
        notebook = by_hand / "notebooks" / f"{name}.ipynb"
        nb = nbformat.read(notebook, as_version=4)
        # The output paths dvc.yaml passes, in a cell after the parameters cell (papermill's way).
        passed = re.findall(r"-p (\w+) (\S+)", stage["cmd"])
        cell = nbformat.v4.new_code_cell("\n".join(f"{k} = {v!r}" for k, v in passed))
        at = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
        nb.cells.insert(at + 1, cell)
        NotebookClient(nb, kernel_name="granular-impact", timeout=600).execute(
            cwd=str(notebook.parent)
        )
    executed = "reports/notebooks/"  # papermill and a kernel stamp them differently
    built = {k: v for k, v in outputs_digest(built_repo).items() if not k.startswith(executed)}
    hand = {k: v for k, v in outputs_digest(by_hand).items() if not k.startswith(executed)}
    assert built.keys() == hand.keys()
    differing = [path for path in built if built[path] != hand[path]]
    assert not differing, f"the notebooks run by hand differ from dvc repro in {differing}"
