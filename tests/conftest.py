"""Shared fixtures: the repository's params and a small campaign synthesised once per session."""

from __future__ import annotations

import shutil
import subprocess
import sys
from pathlib import Path

import papermill
import pytest
import yaml

from granular_impact import params

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_params() -> params.Params:
    return params.load(ROOT / "params.yaml")


def write_params(path: Path, **overrides: dict) -> Path:
    """A copy of the repository's params.yaml with some sections' keys replaced."""
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    for section, values in overrides.items():
        raw[section].update(values)
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


@pytest.fixture(scope="session")
def small_campaign(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The small campaign, synthesised by running the stage's notebook as DVC would."""
    base = tmp_path_factory.mktemp("small")
    params_path = write_params(base / "params.yaml", synthesize={"campaign": "small"})
    out = base / "executed.ipynb"
    papermill.execute_notebook(
        str(ROOT / "notebooks" / "synthesize.ipynb"),
        str(out),
        kernel_name="python3",
        cwd=str(ROOT / "notebooks"),
        progress_bar=False,
        parameters={
            "params_path": str(params_path),
            "raw_dir": str(base / "raw"),
            "truth_dir": str(base / "truth"),
        },
    )
    yield {"params": params_path, "raw": base / "raw", "truth": base / "truth", "notebook": out}
    shutil.rmtree(base, ignore_errors=True)


def run_cli(*args: str) -> subprocess.CompletedProcess:
    """``granular-impact ARGS`` in a fresh interpreter, as a user would run it."""
    return subprocess.run(
        [sys.executable, "-m", "granular_impact.cli", *map(str, args)],
        capture_output=True,
        text=True,
        check=False,
    )
