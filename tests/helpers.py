"""What the tests share besides fixtures: the repository's root, a params file with overrides,
the command line in a fresh interpreter, a stage notebook that must refuse, and a small copy of
the repository run by DVC."""

from __future__ import annotations

import hashlib
import os
import resource
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import papermill
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DVC = str(Path(sys.executable).with_name("dvc"))
#: What scripts/rebuild.sh sets for reproducible PDFs.
REBUILD_ENV = {**os.environ, "SOURCE_DATE_EPOCH": "0", "FORCE_SOURCE_DATE": "1"}


def write_params(path: Path, **overrides: dict) -> Path:
    """A copy of the repository's params.yaml with some sections' keys replaced."""
    raw = yaml.safe_load((ROOT / "params.yaml").read_text())
    for section, values in overrides.items():
        raw[section].update(values)
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


#: Address space (bytes) for memory probes: a valid run of the small campaign needs under 600 MiB;
#: every blow-up the probes provoke needed gigabytes before its size was checked.
MEMORY_LIMIT = 2**30


def run_cli(
    *args: str, cwd: Path | None = None, memory_limit: int | None = None
) -> subprocess.CompletedProcess:
    """``granular-impact ARGS`` in a fresh interpreter, as a user would run it.

    With ``memory_limit`` its address space is capped (``RLIMIT_AS``), so that a command trying
    to allocate more fails at once instead of swapping the machine; one BLAS thread keeps the
    baseline small.
    """

    def limit() -> None:
        resource.setrlimit(resource.RLIMIT_AS, (memory_limit, memory_limit))

    return subprocess.run(
        [sys.executable, "-m", "granular_impact.pipeline.cli", *map(str, args)],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        env={**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"},
        preexec_fn=limit if memory_limit else None,
    )


def campaign_params(campaign: str) -> dict[str, dict]:
    """params.yaml overrides that run ``campaign``; on the small one the numerics report uses a
    coarse grid (the tests check reproducibility there, not its numbers)."""
    overrides: dict[str, dict] = {"synthesize": {"campaign": campaign}}
    if campaign == "small":
        overrides["numerics"] = {
            "methods": ["RK45", "DOP853"],
            "rtols": [1.0e-6, 1.0e-8],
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


#: The intruders' mass (kg) and gravity (m/s^2) of the exact tracks below.
MASS = 0.101
G = 9.81


def write_track(path: Path, t: np.ndarray, z_m: np.ndarray, quality=None) -> Path:
    """A track CSV as the tracker writes it, at 0.04 cm/px."""
    pd.DataFrame(
        {
            "frame": np.arange(t.size),
            "t_s": t,
            "z_px": z_m * 2500,
            "z_cm": z_m * 100,
            "quality": quality if quality is not None else "ok",
        }
    ).to_csv(path, index=False)
    return path


def constant_drag_track(v_i: float, t_i: float) -> tuple[np.ndarray, np.ndarray, dict]:
    """Exact track of constant f and b (eqs. 3 and 4), impact at t_i, 30 kHz."""
    f, b = 6.0, 2.0
    t = np.arange(-0.003, 0.1, 1 / 30000) + 1e-9
    z = np.empty_like(t)
    before = t < t_i
    tau = t[before] - t_i
    z[before] = v_i * tau + 0.5 * G * tau**2
    c = (f - MASS * G) / b
    w = b * np.sqrt(c) / MASS
    t_stop = np.arctan(v_i / np.sqrt(c)) / w
    z_stop = MASS / (2 * b) * np.log(1 + v_i**2 / c)
    tau = np.minimum(t[~before] - t_i, t_stop)
    z[~before] = MASS / b * np.log(np.cos(w * (t_stop - tau)) / np.cos(w * t_stop))
    return t, z, {"t_stop": t_stop, "z_stop": z_stop}


def run_stage_refused(
    stage: str, tmp_path: Path, **parameters: str
) -> papermill.PapermillExecutionError:
    """Execute the stage's notebook as dvc does; it must fail, and its error is returned."""
    with pytest.raises(papermill.PapermillExecutionError) as info:
        papermill.execute_notebook(
            str(ROOT / "notebooks" / f"{stage}.ipynb"),
            str(tmp_path / f"{stage}.ipynb"),
            kernel_name="granular-impact",
            cwd=str(ROOT / "notebooks"),
            progress_bar=False,
            parameters=parameters,
        )
    assert "\n" not in info.value.evalue, "the refusal must be one line"
    return info.value
