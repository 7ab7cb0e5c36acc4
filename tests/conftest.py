"""Shared fixtures: the repository's params, a small campaign synthesised once per session, and a
small copy of the repository built by ``dvc repro``."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import papermill
import pytest
import yaml

import granular_impact
from granular_impact import params

ROOT = Path(__file__).resolve().parents[1]
if Path(granular_impact.__file__).resolve().parents[1] != ROOT / "src":
    # An editable install of another checkout would test that checkout's code instead.
    raise ImportError(
        f"granular_impact is imported from {granular_impact.__file__}, not from {ROOT / 'src'}; "
        "run scripts/test.sh or put src on PYTHONPATH"
    )
DVC = str(Path(sys.executable).with_name("dvc"))
#: What scripts/rebuild.sh sets for reproducible PDFs.
REBUILD_ENV = {**os.environ, "SOURCE_DATE_EPOCH": "0", "FORCE_SOURCE_DATE": "1"}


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


def campaign_params(campaign: str) -> dict[str, dict]:
    """params.yaml overrides that run ``campaign``; on the small one the numerics report uses
    runs it has and a coarse grid (the tests check reproducibility there, not its numbers)."""
    overrides: dict[str, dict] = {"synthesize": {"campaign": campaign}}
    if campaign == "small":
        overrides["numerics"] = {
            "methods": ["RK45", "DOP853"],
            "rtols": [1.0e-6, 1.0e-8],
            "runs": ["sand_s0_w3.8_h90_1", "sand_s1_w2.2_h90_1"],
            "groups": ["sand_s0_w3.8"],
            "width_fractions": [0.02, 0.025],
            "subsets": 2,
        }
    return overrides


def copy_repository(dest: Path, campaign: str = "small") -> Path:
    """The repository's own files (no data, no DVC cache) in a fresh git repository at ``dest``,
    with ``synthesize.campaign`` set to ``campaign``."""
    listed = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    for name in filter(None, listed.split("\0")):
        if (ROOT / name).is_file():  # a file deleted but not yet staged is still listed
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    write_params(dest / "params.yaml", **campaign_params(campaign))
    for command in (["init", "-q"], ["add", "-A"]):
        subprocess.run(["git", *command], cwd=dest, check=True)
    return dest


def dvc(repo: Path, *args: str, check: bool = True) -> subprocess.CompletedProcess:
    """``dvc ARGS`` in ``repo`` with the environment scripts/rebuild.sh sets."""
    done = subprocess.run(
        [DVC, *args],
        cwd=repo,
        env=REBUILD_ENV,
        capture_output=True,
        text=True,
        check=False,
    )
    if check and done.returncode != 0:
        raise AssertionError(f"dvc {' '.join(args)} failed:\n{done.stdout}\n{done.stderr}")
    return done


def outputs_digest(repo: Path) -> dict[str, str]:
    """sha256 of every file of every output recorded in ``repo/dvc.lock``, by path."""
    lock = yaml.safe_load((repo / "dvc.lock").read_text())
    digests = {}
    for stage in lock["stages"].values():
        for out in stage.get("outs", []):
            path = repo / out["path"]
            for file in sorted(path.rglob("*")) if path.is_dir() else [path]:
                if file.is_file():
                    digests[str(file.relative_to(repo))] = hashlib.sha256(
                        file.read_bytes()
                    ).hexdigest()
    return digests


@pytest.fixture(scope="session")
def built_repo(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A copy of the repository on the small campaign, every stage built by ``dvc repro``.

    Tests that change it work on a copy (``shutil.copytree(built_repo, ..., symlinks=True)``).
    """
    repo = copy_repository(tmp_path_factory.mktemp("built"))
    dvc(repo, "repro")
    return repo
