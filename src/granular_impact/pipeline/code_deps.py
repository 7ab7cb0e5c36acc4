"""Which library modules each stage runs, read from the source: one manifest per notebook.

``python -m granular_impact.pipeline.code_deps NOTEBOOKS OUT [MODULE ...]`` writes
``OUT/<notebook>.txt`` for every notebook in the folder NOTEBOOKS: the sha256 and path of every
module of the package that the notebook's code cells import, transitively (imports inside
functions included), and of the notebook engine that runs it. A stage that runs a module rather
than a notebook (``python -m granular_impact.manuscript.site``) gets ``OUT/<module's last
name>.txt``, the same for the module and what it imports, without the engine. A stage lists
its manifest as a dependency, so an edit to a module re-runs exactly the stages whose code
reaches it, and nothing is listed by hand. The imports are read with ``ast``: nothing is
imported, and code paths a run may not take count.
Package ``__init__`` files are left out: the subpackages' hold only a docstring, and the
top-level one only the lazy public API, which no notebook uses (``tests/code/test_layout.py``).
"""

from __future__ import annotations

import ast
import hashlib
import json
import sys
from pathlib import Path

PACKAGE = "granular_impact"
#: The package's source folder (``src``).
SRC = Path(__file__).resolve().parents[2]
#: Runs every stage's notebook, so every stage depends on it (see dvc.yaml's command).
ENGINE = f"{PACKAGE}.pipeline.notebook_engine"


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


def closure(roots: set[str], src: Path = SRC) -> set[Path]:
    """The files of ``roots`` and of every package module they import, transitively, relative
    to the parent of ``src``, ``__init__`` files left out."""
    seen: set[str] = set()
    todo = list(roots)
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        path = module_file(name, src)
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        todo.extend(imported(ast.parse(path.read_text()), package, src))
    files = {module_file(n, src) for n in seen}
    return {f.relative_to(src.parent) for f in files if f.name != "__init__.py"}


def notebook_imports(notebook: Path, src: Path = SRC) -> set[str]:
    """Package modules the code cells of ``notebook`` import."""
    cells = json.loads(notebook.read_text())["cells"]
    code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
    return imported(ast.parse(code), "", src)


def manifest(notebook: Path, src: Path = SRC) -> str:
    """``<sha256>  <path>`` of every module the notebook runs, one a line, sorted by path."""
    files = sorted(closure(notebook_imports(notebook, src) | {ENGINE}, src))
    root = src.parent
    return "".join(f"{hashlib.sha256((root / f).read_bytes()).hexdigest()}  {f}\n" for f in files)


def module_manifest(module: str, src: Path = SRC) -> str:
    """``<sha256>  <path>`` of ``module`` and every package module it imports, sorted."""
    if module.split(".")[0] != PACKAGE or module_file(module, src) is None:
        raise ValueError(f"{module}: not a module of {PACKAGE} under {src}")
    root = src.parent
    return "".join(
        f"{hashlib.sha256((root / f).read_bytes()).hexdigest()}  {f}\n"
        for f in sorted(closure({module}, src))
    )


def write_manifests(
    notebooks: Path, out: Path, src: Path = SRC, modules: tuple[str, ...] = ()
) -> list[Path]:
    """A manifest per notebook of ``notebooks`` and per module of ``modules``, written into
    ``out``; their paths."""
    from granular_impact.io.outputs import write_text  # numpy and pandas only to write

    texts = {
        **{f"{n.stem}.txt": manifest(n, src) for n in sorted(notebooks.glob("*.ipynb"))},
        **{f"{m.rpartition('.')[2]}.txt": module_manifest(m, src) for m in modules},
    }
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in texts.items():
        paths.append(out / name)
        write_text(text, paths[-1])
    return paths


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if len(args) < 2:
        print(
            "usage: python -m granular_impact.pipeline.code_deps NOTEBOOKS OUT [MODULE ...]",
            file=sys.stderr,
        )
        return 2
    try:
        write_manifests(Path(args[0]), Path(args[1]), modules=tuple(args[2:]))
    except ValueError as err:
        print(f"code_deps: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
