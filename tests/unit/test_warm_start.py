"""Stages started warm (``pipeline.warm_start``) against the same stages started cold: the same
executed notebook and files, the same exit status and message of a refusal, and a server that
refuses what a fresh interpreter would not match."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

from granular_impact.pipeline import warm_start

CELLS = [
    "import os, sys\nimport matplotlib.pyplot as plt\nfrom pathlib import Path\n"
    "out = 'figure.pdf'\n"
    "_ = Path('parent').write_text(Path(f'/proc/{os.getppid()}/cmdline').read_text())",
    "fig, ax = plt.subplots(figsize=(2, 1.5))\nax.plot([0, 1], [1, 0])\n"
    "fig.savefig(out, metadata={'CreationDate': None})\nprint('drawn')",
    "plt.show()",
    "if Path('refuse').exists():\n    sys.exit(3)",
]


def _notebook(folder: Path) -> Path:
    cells = [
        {
            "cell_type": "code",
            "id": f"cell-{i}",
            "metadata": {},
            "outputs": [],
            "execution_count": None,
            "source": source,
        }
        for i, source in enumerate(CELLS)
    ]
    path = folder / "stage.ipynb"
    path.write_text(
        json.dumps({"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5})
    )
    return path


def _run(folder: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    command = [
        sys.executable,
        "-m",
        warm_start.MODULE,
        "papermill",
        "--engine",
        "inprocess",
        "--log-level",
        "WARNING",
        "--no-progress-bar",
        "-k",
        "granular-impact",
        "stage.ipynb",
        "out.ipynb",
    ]
    return subprocess.run(command, cwd=folder, env=env, capture_output=True, text=True)


def _wait_for_server(folder: Path, env: dict[str, str], seconds: float = 60.0) -> None:
    deadline = time.monotonic() + seconds
    while not any(folder.glob("*.sock")):
        assert time.monotonic() < deadline, "no warm-start server came up"
        time.sleep(0.2)
    time.sleep(0.5)


@pytest.fixture
def environments(tmp_path: Path):
    bin_dir = str(Path(sys.executable).parent)
    base = os.environ | {
        "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}",
        "SOURCE_DATE_EPOCH": "0",
    }
    servers = tmp_path / "servers"
    yield base | {"GI_WARM_START": ""}, base | {"GI_WARM_START": str(servers)}, servers
    for sock in servers.glob("*.sock"):  # the server exits once its socket is gone and idle
        sock.unlink()


def _cold_then_warm(
    tmp_path: Path, environments, refuse: bool
) -> dict[str, tuple[Path, subprocess.CompletedProcess]]:
    """The stage run cold, then warm twice: "first" starts the server, "warm" is its child."""
    cold_env, warm_env, servers = environments
    runs = {}
    for name, env in (("cold", cold_env), ("first", warm_env), ("warm", warm_env)):
        folder = tmp_path / name
        folder.mkdir()
        _notebook(folder)
        if refuse:
            (folder / "refuse").touch()
        runs[name] = folder, _run(folder, env)
        if name == "first":
            _wait_for_server(servers, warm_env)
    return runs


def test_a_warm_stage_writes_what_a_cold_one_writes(tmp_path: Path, environments) -> None:
    runs = _cold_then_warm(tmp_path, environments, refuse=False)
    for _, done in runs.values():
        assert done.returncode == 0, done.stderr
    folders = {name: folder for name, (folder, _) in runs.items()}
    assert len(list(environments[2].glob("*.sock"))) == 1
    # The first stage ran by itself; the next in a child of the server it started.
    assert "serve" not in (folders["first"] / "parent").read_text()
    assert "serve" in (folders["warm"] / "parent").read_text()
    for name in ("first", "warm"):
        for output in ("out.ipynb", "figure.pdf"):
            assert (folders[name] / output).read_bytes() == (folders["cold"] / output).read_bytes()
    notebook = json.loads((folders["warm"] / "out.ipynb").read_text())
    assert any("image/png" in o.get("data", {}) for c in notebook["cells"] for o in c["outputs"])


def test_a_warm_stage_fails_as_a_cold_one(tmp_path: Path, environments) -> None:
    runs = _cold_then_warm(tmp_path, environments, refuse=True)
    statuses = {
        name: (done.returncode, done.stderr.strip().splitlines()[-1])
        for name, (_, done) in runs.items()
    }
    assert statuses["cold"][0] != 0
    assert statuses["warm"] == statuses["cold"] == statuses["first"]


def test_the_server_refuses_what_a_fresh_interpreter_would_not_match(tmp_path: Path) -> None:
    environment = warm_start._environment()
    request = {"argv": ["papermill"], "executable": sys.executable, "env": dict(os.environ)}
    assert warm_start._refusal(request, environment, {}) is None
    assert warm_start._refusal(request | {"executable": "/usr/bin/python3"}, environment, {})
    assert (
        warm_start._refusal(
            request | {"env": {**os.environ, "OMP_NUM_THREADS": "7"}}, environment, {}
        )
        == "environment"
    )
    assert (
        warm_start._refusal(request | {"env": {**os.environ, "DVC_STAGE": "x"}}, environment, {})
        is None
    )
    module = tmp_path / "module.py"
    module.write_text("x = 1\n")
    stamps = {str(module): warm_start._stamp(str(module))}
    assert warm_start._refusal(request, environment, stamps) is None
    module.write_text("x = 22\n")
    assert warm_start._refusal(request, environment, stamps) == "edited"
