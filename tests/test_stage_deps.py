"""Every stage lists as dependencies exactly the library modules its notebook runs.

A module missing from a stage's deps means an edit to it leaves stale outputs that `dvc repro`
calls up to date; a module listed but not used re-runs the stage for nothing. The imports are
read from the source (the notebooks' code cells, then each module's imports, those inside
functions included), so the check costs no import and covers code paths a run may not take.
The package ``__init__`` files hold no code and are not listed.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest
import yaml

from .conftest import ROOT

SRC = ROOT / "src"
PACKAGE = "granular_impact"
STAGES = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]


def module_file(name: str) -> Path | None:
    """The source file of module ``name`` of the package, if it is one."""
    base = SRC.joinpath(*name.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def imported(tree: ast.AST, package: str) -> set[str]:
    """Package modules named by the imports of ``tree``, relative ones resolved in ``package``."""
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            parts = package.split(".")
            base = ".".join(parts[: len(parts) - node.level + 1]) if node.level else ""
            origin = ".".join(filter(None, [base, node.module or ""]))
            names.add(origin)
            # ``from pkg import module`` names a module too.
            names.update(f"{origin}.{alias.name}" for alias in node.names)
    return {n for n in names if n.split(".")[0] == PACKAGE and module_file(n) is not None}


def closure(roots: set[str]) -> set[Path]:
    """The files of ``roots`` and of every package module they import, transitively."""
    seen: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = module_file(name)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        todo.extend(imported(ast.parse(path.read_text()), package))
    files = {module_file(n) for n in seen}
    return {f.relative_to(ROOT) for f in files if f.name != "__init__.py"}


def notebook_imports(notebook: Path) -> set[str]:
    cells = json.loads(notebook.read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    return imported(ast.parse(code), "")


def test_the_import_reader_follows_relative_and_function_imports() -> None:
    code = "import numpy\ndef f():\n    from ..runs import group_label\n    from . import common\n"
    names = imported(ast.parse(code), "granular_impact.figures")
    assert names == {
        "granular_impact.runs",
        "granular_impact.figures",
        "granular_impact.figures.common",
    }
    files = closure({"granular_impact.figures.common"})
    assert Path("src/granular_impact/runs.py") in files  # reached through ``..runs``
    assert not any(f.name == "__init__.py" for f in files)


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_stage_lists_the_modules_it_runs(stage: str) -> None:
    notebook = ROOT / "notebooks" / f"{stage}.ipynb"
    assert f"notebooks/{stage}.ipynb" in STAGES[stage]["cmd"], f"{stage} does not run {notebook}"
    deps = {Path(d) for d in STAGES[stage]["deps"] if d.startswith("src/")}
    used = closure(notebook_imports(notebook))
    assert not used - deps, f"{stage}: imported but not in deps: {sorted(map(str, used - deps))}"
    assert not deps - used, f"{stage}: in deps but not imported: {sorted(map(str, deps - used))}"
