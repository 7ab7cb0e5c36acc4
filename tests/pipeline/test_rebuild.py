"""Two builds of the small campaign from clean, made the two ways a reader can make them.

Build A is `dvc repro` (the session's ``built_repo``). Build B runs every stage's notebook top to
bottom with no injected parameters, as a reviewer would in Jupyter (`jupyter nbconvert
--execute`), in the stages' order. Every DVC output of the two (executed notebooks aside) must be
byte-identical: the notebooks read the params.yaml values, and nothing depends on the run.
"""

from __future__ import annotations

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
    for name in stages:
        notebook = by_hand / "notebooks" / f"{name}.ipynb"
        nb = nbformat.read(notebook, as_version=4)
        NotebookClient(nb, kernel_name="granular-impact", timeout=600).execute(
            cwd=str(notebook.parent)
        )
    built, hand = outputs_digest(built_repo), outputs_digest(by_hand)
    assert built.keys() == hand.keys()
    differing = [path for path in built if built[path] != hand[path]]
    assert not differing, f"the notebooks run by hand differ from dvc repro in {differing}"
