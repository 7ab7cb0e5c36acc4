"""The layout keeps its promises.

Floors only go down: a module imports modules of its own floor or of floors below it, never one
above (``FLOORS``); so ``io/`` and ``analysis/`` read as functions of arrays and tables, handed
their sections and their worker pool. What a lab runs (every floor but the virtual rooms) never
reaches ``experiment/`` or ``checks/``, not even through another module, and ``experiment/``
never reaches ``checks/``. ``io/`` and ``analysis/`` do not load params files at all.
"""

from __future__ import annotations

import ast
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from granular_impact.pipeline.code_deps import PACKAGE, SRC, closure, imported
from tests.helpers import ROOT

#: The floor of each room (a folder, or a top-level module); imports go to the same or lower.
FLOORS = {
    "schema": 0,
    "params": 0,
    "geometry": 0,
    "workers": 0,
    "io": 0,
    "analysis": 1,
    "experiment": 1,
    "stages": 2,
    "checks": 3,
    "manuscript": 3,
    "pipeline": 4,
}
#: Room -> the rooms (folders, or modules) its modules may never reach, even indirectly.
VIRTUAL = ("experiment/", "checks/")
FORBIDDEN = {
    "io": (*VIRTUAL, "params.py"),
    "analysis": (*VIRTUAL, "params.py"),
    "stages": VIRTUAL,
    "manuscript": VIRTUAL,
    "experiment": ("checks/",),
}


def room_of(module: str) -> str:
    """``granular_impact.analysis.drag`` -> ``analysis``."""
    return module.split(".")[1]


def package_modules(src: Path = SRC) -> list[str]:
    """Dotted names of the package's modules under ``src`` (``__init__`` files left out)."""
    return sorted(
        ".".join(path.relative_to(src).with_suffix("").parts)
        for path in (src / PACKAGE).rglob("*.py")
        if path.name != "__init__.py"
    )


def climbing(module: str, src: Path = SRC) -> list[str]:
    """The modules that ``module`` imports (in any function too) on a floor above its own."""
    path = src.joinpath(*module.split(".")).with_suffix(".py")
    names = imported(ast.parse(path.read_text()), module.rpartition(".")[0], src)
    floor = FLOORS[room_of(module)]
    return sorted(n for n in names if n != PACKAGE and FLOORS[room_of(n)] > floor)


def violations(module: str, src: Path = SRC) -> list[str]:
    """The files of the rooms forbidden to ``module``'s room that it reaches, directly or
    through other modules."""
    forbidden = FORBIDDEN.get(room_of(module), ())
    prefixes = tuple(f"src/{PACKAGE}/{room}" for room in forbidden)
    return sorted(str(f) for f in closure({module}, src) if str(f).startswith(prefixes))


def test_every_room_has_a_floor() -> None:
    assert {room_of(m) for m in package_modules()} == set(FLOORS)


@pytest.mark.parametrize("module", package_modules(), ids=lambda m: m)
def test_imports_only_go_down(module: str) -> None:
    assert not climbing(module), f"{module} imports {climbing(module)}, on a floor above it"


@pytest.mark.parametrize(
    "module", [m for m in package_modules() if room_of(m) in FORBIDDEN], ids=lambda m: m
)
def test_module_never_reaches_a_room_it_must_not(module: str) -> None:
    assert not violations(module), f"{module} reaches {violations(module)}"


def test_the_checks_catch_a_climbing_import_and_a_virtual_one(tmp_path: Path) -> None:
    """A copy of the package in which one analysis module imports the virtual camera inside a
    function, another reaches it through that one, and a third imports the stages' layer: all
    are caught."""
    src = tmp_path / "src"
    shutil.copytree(SRC / PACKAGE, src / PACKAGE)
    analysis = src / PACKAGE / "analysis"
    (analysis / "calibration.py").write_text(
        "def contact_row():\n    from ..experiment.camera import render\n"
    )
    (analysis / "uses_calibration.py").write_text(
        "from granular_impact.analysis.calibration import contact_row\n"
    )
    (analysis / "pooled.py").write_text("from granular_impact.stages import track\n")
    assert not violations(f"{PACKAGE}.analysis.drag", src)
    for name in ("calibration", "uses_calibration"):
        reached = violations(f"{PACKAGE}.analysis.{name}", src)
        assert f"src/{PACKAGE}/experiment/camera.py" in reached
    assert f"{PACKAGE}.stages.track" in climbing(f"{PACKAGE}.analysis.pooled", src)
    assert not climbing(f"{PACKAGE}.analysis.calibration", src)  # same floor: the room rule


def test_loading_params_imports_no_numerical_library() -> None:
    """Every stage loads its params first; the loader must stay light."""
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
    """The code manifests leave the ``__init__`` files out; that is safe only while they import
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
        room = value.__module__.split(".")[1]
        assert room in ("io", "analysis", "stages"), (name, value.__module__)
        assert value.__doc__, f"{name} has no docstring"
    heavy = "{'numpy', 'pandas', 'scipy', 'matplotlib'}"
    code = f"import sys, granular_impact; print(sorted({heavy} & set(sys.modules)))"
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == "[]"


def test_the_type_stub_lists_the_public_api() -> None:
    """``__init__.pyi`` (what editors and type checkers read) names what ``_API`` loads."""
    import granular_impact

    stub = ast.parse((SRC / PACKAGE / "__init__.pyi").read_text())
    listed = {
        (node.module, alias.name)
        for node in stub.body
        if isinstance(node, ast.ImportFrom)
        for alias in node.names
    }
    assert listed == {(module, name) for name, module in granular_impact._API.items()}
