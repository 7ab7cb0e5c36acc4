"""The layout keeps its promise: the analysis a lab keeps does not lean on the virtual
experiment or on its truth. ``io/`` and ``analysis/`` never reach ``experiment/`` or ``checks/``,
not even through another module, and ``experiment/`` never reaches ``checks/``.

``params.py`` builds every section of params.yaml, so it reaches every room's ``config``: the
walk does not go through it, and ``io/`` and ``analysis/`` may not import it at all (they are
handed their sections)."""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.code.imports import PACKAGE, SRC, closure, imported
from tests.helpers import ROOT

#: Room -> the rooms (folders, or the loader) its modules may never reach.
FORBIDDEN = {
    "io": ("experiment/", "checks/", "analysis/", "manuscript/", "params.py"),
    "analysis": ("experiment/", "checks/", "manuscript/", "params.py"),
    "experiment": ("checks/", "manuscript/"),
}
LOADER = frozenset({f"{PACKAGE}.params"})


def room_modules(room: str, src: Path = SRC) -> list[str]:
    """Dotted names of the modules in ``<src>/granular_impact/<room>/``."""
    folder = src / PACKAGE / room
    return sorted(
        ".".join(path.relative_to(src).with_suffix("").parts)
        for path in folder.rglob("*.py")
        if path.name != "__init__.py"
    )


def violations(module: str, src: Path = SRC) -> list[str]:
    """The files of the rooms forbidden to ``module``'s room that it reaches, directly or
    through other modules."""
    forbidden = FORBIDDEN[module.split(".")[1]]
    prefixes = tuple(f"src/{PACKAGE}/{room}" for room in forbidden)
    return sorted(str(f) for f in closure({module}, src, LOADER) if str(f).startswith(prefixes))


@pytest.mark.parametrize(
    "module", [m for room in FORBIDDEN for m in room_modules(room)], ids=lambda m: m
)
def test_module_never_reaches_a_room_it_must_not(module: str) -> None:
    assert not violations(module), f"{module} reaches {violations(module)}"


def test_the_check_catches_an_analysis_module_reaching_the_experiment(tmp_path: Path) -> None:
    """A copy of the package in which one analysis module imports the virtual camera inside a
    function, and another reaches it through that one: both are caught."""
    src = tmp_path / "src"
    shutil.copytree(SRC / PACKAGE, src / PACKAGE)
    analysis = src / PACKAGE / "analysis"
    (analysis / "calibration.py").write_text(
        "def contact_row():\n    from ..experiment.camera import render\n"
    )
    (analysis / "uses_calibration.py").write_text(
        "from granular_impact.analysis.calibration import contact_row\n"
    )
    assert not violations(f"{PACKAGE}.analysis.drag", src)
    for name in ("calibration", "uses_calibration"):
        assert violations(f"{PACKAGE}.analysis.{name}", src) == [
            f"src/{PACKAGE}/experiment/camera.py",
            f"src/{PACKAGE}/experiment/config.py",
            f"src/{PACKAGE}/experiment/scene.py",
        ]


def test_loading_params_imports_no_numerical_library() -> None:
    """Every stage loads params.yaml first; the config classes it builds must stay light."""
    heavy = {"numpy", "scipy", "pandas", "matplotlib", "dask"}
    reached = closure({f"{PACKAGE}.params"})
    for path in reached:
        tree = ast.parse((ROOT / path).read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Import | ast.ImportFrom) and not getattr(node, "level", 0):
                names = (
                    [a.name for a in node.names]
                    if isinstance(node, ast.Import)
                    else [node.module or ""]
                )
                assert not {n.split(".")[0] for n in names} & heavy, f"{path} imports {names}"


def test_package_init_files_hold_no_imports_of_the_package() -> None:
    """The stages' deps leave the ``__init__`` files out; that is safe only while they import
    nothing of the package (the top level names its API as strings, loaded on first use)."""
    for init in (SRC / PACKAGE).rglob("__init__.py"):
        tree = ast.parse(init.read_text())
        package = ".".join(init.parent.relative_to(SRC).parts)
        assert not imported(tree, package), f"{init.relative_to(ROOT)} imports package modules"
        if init.parent != SRC / PACKAGE:
            body = [n for n in tree.body if not isinstance(n, ast.Expr)]
            assert not body, f"{init.relative_to(ROOT)} holds code; keep it to a docstring"


def test_the_public_api_is_the_analysis_and_loads_lazily() -> None:
    """Every listed name resolves to what its module defines, none comes from the virtual
    experiment or the checks, and importing the package alone loads no numerical library."""
    import granular_impact

    for name in granular_impact.__all__:
        value = getattr(granular_impact, name)
        assert value.__module__.split(".")[1] in ("io", "analysis"), (name, value.__module__)
        assert value.__doc__, f"{name} has no docstring"
    heavy = "{'numpy', 'pandas', 'scipy', 'matplotlib'}"
    code = f"import sys, granular_impact; print(sorted({heavy} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"
