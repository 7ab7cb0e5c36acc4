"""The package's import graph, read from the source (no module is imported): which package
modules a file, a notebook or a set of modules reaches."""

from __future__ import annotations

import ast
import json
from pathlib import Path

from tests.helpers import ROOT

SRC = ROOT / "src"
PACKAGE = "granular_impact"


def module_file(name: str, src: Path = SRC) -> Path | None:
    """The source file of module ``name`` of the package under ``src``, if it is one."""
    base = src.joinpath(*name.split("."))
    if base.with_suffix(".py").is_file():
        return base.with_suffix(".py")
    if (base / "__init__.py").is_file():
        return base / "__init__.py"
    return None


def imported(tree: ast.AST, package: str, src: Path = SRC) -> set[str]:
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
    return {n for n in names if n.split(".")[0] == PACKAGE and module_file(n, src) is not None}


def closure(roots: set[str], src: Path = SRC, stop: frozenset[str] = frozenset()) -> set[Path]:
    """The files of ``roots`` and of every package module they import, transitively, relative
    to the repository (the parent of ``src``); the imports of the modules in ``stop`` are not
    followed."""
    seen: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = module_file(name, src)
        if name in stop:
            continue
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        todo.extend(imported(ast.parse(path.read_text()), package, src))
    files = {module_file(n, src) for n in seen}
    return {f.relative_to(src.parent) for f in files if f.name != "__init__.py"}


def notebook_imports(notebook: Path) -> set[str]:
    cells = json.loads(notebook.read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    return imported(ast.parse(code), "")
