"""The build checks DVC does not make: params read against the lock, cache files against their
names; and the notebook engine's record of what a stage read."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import nbformat
import papermill
import yaml

from granular_impact.pipeline import build_check

#: A DVC repository's default cache of md5-named files.
CACHE = Path(".dvc/cache/files/md5")
SMOOTHING = {"width_fraction": 0.025, "fit_frames": 24}


def _cache(root: Path, content: bytes) -> str:
    md5 = hashlib.md5(content).hexdigest()  # noqa: S324 - DVC's content address
    path = root / CACHE / md5[:2] / md5[2:]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(content)
    return md5


def _notebook(path: Path, read: dict) -> None:
    nb = nbformat.v4.new_notebook()
    nb.metadata["granular_impact"] = {"params_read": read}
    path.parent.mkdir(parents=True, exist_ok=True)
    nbformat.write(nb, path)


def _lock(root: Path, stages: dict) -> Path:
    lock = root / "dvc.lock"
    lock.write_text(yaml.safe_dump({"schema": "2.0", "stages": stages}))
    return lock


def _kinematics(root: Path, locked: dict, read: dict) -> Path:
    _notebook(root / "reports/kinematics.ipynb", read)
    outs = [{"path": "reports/kinematics.ipynb", "md5": "0" * 32}]
    return _lock(root, {"kinematics": {"params": {"params.yaml": locked}, "outs": outs}})


def test_params_read_and_locked_agree(tmp_path: Path) -> None:
    lock = _kinematics(
        tmp_path,
        {"smoothing": SMOOTHING, "constants.g_m_s2": 9.81},
        {"params.yaml": {"smoothing": SMOOTHING, "constants": {"g_m_s2": 9.81}}},
    )
    assert build_check.params_mismatches(tmp_path, [lock]) == []


def test_a_params_edit_during_the_stage_is_caught(tmp_path: Path) -> None:
    """The lock holds the edited value, the notebook the one its outputs were built with."""
    edited = {**SMOOTHING, "width_fraction": 0.03}
    lock = _kinematics(tmp_path, {"smoothing": edited}, {"params.yaml": {"smoothing": SMOOTHING}})
    (line,) = build_check.params_mismatches(tmp_path, [lock])
    assert "stage kinematics was built with params.yaml: smoothing = " in line
    assert '"width_fraction": 0.025' in line and '"width_fraction": 0.03' in line
    assert line.endswith("run 'dvc repro -f kinematics'")


def test_numbers_compare_by_value(tmp_path: Path) -> None:
    """However the lock spells them: DVC writes 2e-05, which PyYAML reads as text."""
    read = {"params.yaml": {"camera": {"rate": 10**7, "shutter_s": 2e-05, "name": "x"}}}
    locked = {"camera.rate": 10000000.0, "camera.shutter_s": "2e-05", "camera.name": "x"}
    assert build_check.params_mismatches(tmp_path, [_kinematics(tmp_path, locked, read)]) == []
    locked["camera.shutter_s"] = "3e-05"
    assert len(build_check.params_mismatches(tmp_path, [_kinematics(tmp_path, locked, read)])) == 1


def test_cache_files_are_hashed_again(tmp_path: Path) -> None:
    (tmp_path / ".dvc").mkdir()
    (tmp_path / ".dvc" / "config").write_text("[core]\n    no_scm = true\n")
    table = _cache(tmp_path, b"run,z_cm\na,1\n")
    listing = json.dumps([{"md5": table, "relpath": "a.csv"}]).encode()
    folder = _cache(tmp_path, listing) + ".dir"
    (tmp_path / CACHE / folder[:2] / folder[2:]).write_bytes(listing)
    lock = _lock(tmp_path, {"drag": {"outs": [{"path": "data/drag", "md5": folder}]}})
    assert build_check.cache_mismatches(tmp_path, [lock]) == []

    cached = tmp_path / CACHE / table[:2] / table[2:]
    cached.write_bytes(b"run,z_cm\na,2\n")
    (line,) = build_check.cache_mismatches(tmp_path, [lock])
    assert line.startswith("drag: data/drag/a.csv: cache file") and "is corrupted" in line
    cached.unlink()
    (line,) = build_check.cache_mismatches(tmp_path, [lock])
    assert "neither cache file" in line and line.endswith("nor the workspace holds it")
    # An output kept in git (cache: false) is checked where it is.
    (tmp_path / "data" / "drag").mkdir(parents=True)
    (tmp_path / "data" / "drag" / "a.csv").write_bytes(b"run,z_cm\na,1\n")
    assert build_check.cache_mismatches(tmp_path, [lock]) == []


def test_command_line_exit_codes(tmp_path: Path, monkeypatch, capsys) -> None:
    lock = _kinematics(
        tmp_path,
        {"smoothing": {**SMOOTHING, "fit_frames": 30}},
        {"params.yaml": {"smoothing": SMOOTHING}},
    )
    (tmp_path / ".dvc").mkdir()
    (tmp_path / ".dvc" / "config").write_text("[core]\n    no_scm = true\n")
    monkeypatch.chdir(tmp_path)
    assert build_check.main(["params", str(lock)]) == 1
    assert "fit_frames" in capsys.readouterr().err
    assert build_check.main(["cache", str(lock)]) == 1  # the notebook's md5 is not cached


def test_the_engine_records_the_sections_read(tmp_path: Path) -> None:
    """A stage run by the project's engine keeps, in its executed notebook, the sections its
    cells read, named from the repository root as dvc.lock names the file."""
    (tmp_path / ".dvc").mkdir()
    (tmp_path / "params.yaml").write_text(yaml.safe_dump({"smoothing": SMOOTHING, "drag": {}}))
    notebook = tmp_path / "notebooks" / "stage.ipynb"
    nb = nbformat.v4.new_notebook()
    nb.cells.append(
        nbformat.v4.new_code_cell(
            "from granular_impact import params\n"
            "from granular_impact.analysis.config import SmoothingConfig\n"
            "params.section('../params.yaml', 'smoothing', SmoothingConfig)"
        )
    )
    notebook.parent.mkdir()
    nbformat.write(nb, notebook)
    out = tmp_path / "executed.ipynb"
    papermill.execute_notebook(
        str(notebook),
        str(out),
        engine_name="inprocess",
        kernel_name="granular-impact",
        cwd=str(notebook.parent),
        progress_bar=False,
    )
    read = nbformat.read(out, as_version=4).metadata["granular_impact"]["params_read"]
    assert read == {"params.yaml": {"smoothing": SMOOTHING}}
