"""The whole pipeline on the small campaign, built twice from clean in two ways.

Build A is `dvc repro` (papermill injects nothing that is not in params.yaml). Build B runs every
stage's notebook top to bottom with no injected parameters, as a reviewer would in Jupyter
(`jupyter nbconvert --execute`). Every DVC output of the two builds must be byte-identical
(executed notebooks aside), and a `dvc repro` right after A must have nothing to do.
"""

from __future__ import annotations

import filecmp
import os
import shutil
import subprocess
import sys
from pathlib import Path

import nbformat
import pytest
import yaml
from nbclient import NotebookClient

from .conftest import ROOT, write_params

# Keep the numerics report cheap here: the test is about reproducibility, not about its numbers.
SMALL = {
    "synthesize": {"campaign": "small"},
    "numerics": {
        "methods": ["RK45", "DOP853"],
        "rtols": [1.0e-6, 1.0e-8],
        "runs": ["sand_s0_w3.8_h90_1", "sand_s1_w2.2_h90_1"],
        "groups": ["sand_s0_w3.8"],
        "width_fractions": [0.02, 0.025],
        "subsets": 2,
    },
}


def _checkout(destination: Path) -> Path:
    """The tracked files of the repository (as a fresh clone has them) with the small params."""
    files = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True
    ).stdout.split(b"\0")
    for name in filter(None, files):
        source = ROOT / name.decode()
        if source.is_file():
            target = destination / name.decode()
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, target)
    write_params(destination / "params.yaml", **SMALL)
    return destination


def _stages() -> dict:
    return yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def _outputs() -> list[str]:
    """Every output and metrics file the pipeline declares."""
    paths = []
    for stage in _stages().values():
        for entry in stage.get("outs", []) + stage.get("metrics", []):
            paths.append(entry if isinstance(entry, str) else next(iter(entry)))
    return paths


def _run(command: list[str], cwd: Path) -> str:
    # dvc and papermill from this interpreter's environment, as the README's commands set it up
    path = f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"
    env = os.environ | {"PATH": path}
    done = subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True)
    assert done.returncode == 0, (
        f"{' '.join(command)} failed:\n{done.stdout[-3000:]}\n{done.stderr[-3000:]}"
    )
    return done.stdout


def _same_tree(a: Path, b: Path) -> list[str]:
    """Relative paths of the files that differ (or exist on one side only) under a and b."""
    if a.is_file() or b.is_file():
        return [] if a.is_file() and b.is_file() and filecmp.cmp(a, b, shallow=False) else [a.name]
    names = {p.relative_to(a) for p in a.rglob("*") if p.is_file()}
    names |= {p.relative_to(b) for p in b.rglob("*") if p.is_file()}
    return sorted(
        str(n)
        for n in names
        if not (
            (a / n).is_file() and (b / n).is_file() and filecmp.cmp(a / n, b / n, shallow=False)
        )
    )


@pytest.mark.skipif(shutil.which("latexmk") is None, reason="needs TeX (scripts/install-tex.sh)")
def test_repro_and_hand_run_notebooks_give_the_same_bytes(tmp_path: Path) -> None:
    built = _checkout(tmp_path / "dvc")
    _run(["git", "init", "-q"], built)
    _run(
        [sys.executable, "-m", "dvc", "config", "--local", "cache.dir", str(tmp_path / "c")], built
    )
    _run([sys.executable, "-m", "dvc", "repro"], built)
    assert "up to date" in _run([sys.executable, "-m", "dvc", "status"], built)

    by_hand = _checkout(tmp_path / "hand")
    shutil.copy2(built / "dvc.lock", by_hand / "dvc.lock")  # the lock a checkout carries
    for name in _stages():
        notebook = by_hand / "notebooks" / f"{name}.ipynb"
        nb = nbformat.read(notebook, as_version=4)
        NotebookClient(nb, kernel_name="python3", timeout=600).execute(cwd=str(notebook.parent))

    differing = {out: _same_tree(built / out, by_hand / out) for out in _outputs()}
    assert not {k: v for k, v in differing.items() if v}, differing
