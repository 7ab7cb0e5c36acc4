"""Lab mode: the paper built from data/raw alone, as a lab builds it (scripts/lab-mode.sh, `dvc add
data/raw`, `dvc repro`), and a real-data paper shared through a DVC remote.

On a copy of the session's small build: the lab's recordings are its synthetic videos, and before
the lab build every simulator knob a lab does not have is set to a value found nowhere else, so
that a stage or a sentence that still read one would show it.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from tests.helpers import dvc, outputs_digest

pytestmark = pytest.mark.skipif(
    shutil.which("latexmk") is None or shutil.which("pdftotext") is None,
    reason="needs TeX (scripts/install-tex.sh) and pdftotext (poppler-utils)",
)

#: Simulator knobs (params.yaml key: value) and the number that would print if the text quoted it.
SENTINELS = {
    ("physics", "drag_coefficient"): (0.7317, "0.7317"),
    ("physics", "bearing_factor"): (8.913, "8.913"),
    ("physics", "correlation_grains"): (13.73, "13.73"),
    ("physics", "container_depth_cm"): (23.73, "23.73"),
    ("scatter", "packing_rel"): (0.01373, "1.373"),
    ("scatter", "tilt_deg"): (1.373, "1.373"),
    ("accelerometer", "full_scale_g"): (213.7, "213.7"),
    ("accelerometer", "bandwidth_hz"): (187.3, "187.3"),
    ("accelerometer", "sample_rate_hz"): (537.3, "537.3"),
}
#: Headings and phrases of the virtual experiment and its validation appendix.
VIRTUAL_TEXT = (
    "virtual",
    "truth",
    "true model",
    "Validation",
    "Stiff and extreme",
    "Error against cost",
    "ADXL",
    "RK45",
    "packing",
    "bits",
)


def _run_with_venv(command: list[str], cwd: Path) -> subprocess.CompletedProcess:
    env = os.environ | {"PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ['PATH']}"}
    return subprocess.run(command, cwd=cwd, env=env, capture_output=True, text=True, check=True)


def _set_sentinels(params_path: Path) -> None:
    raw = yaml.safe_load(params_path.read_text())
    for (section, key), (value, _) in SENTINELS.items():
        raw[section][key] = value
    params_path.write_text(yaml.safe_dump(raw, sort_keys=False))


def _git(repo: Path, *args: str) -> None:
    identity = ["-c", "user.name=lab", "-c", "user.email=lab@example.org"]
    subprocess.run(["git", *identity, *args], cwd=repo, check=True, capture_output=True)


@pytest.fixture(scope="module")
def lab_repo(built_repo: Path, tmp_path_factory: pytest.TempPathFactory) -> dict:
    """The small build turned into a lab's, then every stage run again from data/raw (forced:
    DVC would otherwise check the unchanged stages' outputs out of its cache)."""
    repo = tmp_path_factory.mktemp("lab") / "repo"
    shutil.copytree(built_repo, repo, symlinks=True)
    _run_with_venv(["bash", "scripts/lab-mode.sh"], repo)
    _set_sentinels(repo / "params.yaml")
    dvc(repo, "add", "data/raw")
    built = dvc(repo, "repro", "--force")
    return {"repo": repo, "stdout": built.stdout}


def test_lab_mode_leaves_out_the_virtual_experiment(lab_repo: dict) -> None:
    repo = lab_repo["repo"]
    stages = yaml.safe_load((repo / "dvc.yaml").read_text())["stages"]
    simulator = ("synthesize", "campaigns", "intruder", "targets", "physics", "scatter")
    simulator += ("camera", "accelerometer", "numerics")
    for name, stage in stages.items():
        assert not any(str(p).split(".")[0] in simulator for p in stage.get("params", [])), name
        assert not any(str(d).startswith("data/truth") for d in stage["deps"]), name
    assert not (repo / "data/truth").exists()
    assert sorted(p.name for p in (repo / "reports/stages").iterdir()) == ["collapse.json"]
    assert sorted(p.name for p in (repo / "reports/tables").iterdir()) == ["fits.csv", "stops.csv"]
    assert sorted(p.name for p in (repo / "metrics").iterdir()) == ["summary.json"]
    assert "Running stage 'track'" in lab_repo["stdout"]
    assert "Running stage 'manuscript'" in lab_repo["stdout"]


def test_lab_paper_quotes_the_analysis_and_no_simulator_number(
    lab_repo: dict, built_repo: Path
) -> None:
    repo = lab_repo["repo"]
    text = subprocess.run(
        ["pdftotext", "-layout", str(repo / "paper/main.pdf"), "-"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    for phrase in VIRTUAL_TEXT:
        assert phrase.lower() not in text.lower(), phrase
    for (section, key), (_, printed) in SENTINELS.items():
        assert printed not in text, f"{section}.{key}"
    lab = _macros(repo / "paper/values.tex")
    virtual = _macros(built_repo / "paper/values.tex")
    assert lab.items() <= virtual.items()  # the analysis' numbers, as in the virtual build
    left_out = set(virtual) - set(lab)
    assert {"DragCoefficient", "PackingPct", "AccelBandwidthHz", "BitDepth"} <= left_out
    # Numbers with decimals, and the collapse spreads with their per cent sign, as printed.
    quoted = [lab[name] for name in ("KiMin", "KiMax", "HPlateauFlatSand", "TstopPlateauSandMs")]
    # (The small campaign's curves end before its sharp cone's tip: no shape spread to quote.)
    quoted += [f"{lab[name]} %" for name in ("DensitySpreadScaled", "WidthSpreadScaled")]
    for number in quoted:
        assert "-" not in number and number in text, number


def test_lab_build_reproduces_the_analysis_bytes(lab_repo: dict, built_repo: Path) -> None:
    """Built without data/truth and with other simulator knobs, the analysis' outputs are the
    virtual build's, byte for byte."""
    lab, virtual = outputs_digest(lab_repo["repo"]), outputs_digest(built_repo)
    # Figure 6 draws the true tip terms beside the recovered ones in the virtual build only.
    virtual_only = {"paper/figures/fig6.pdf"}
    analysis = [
        p for p in lab if p.startswith(("data/", "paper/figures/")) and p not in virtual_only
    ]
    assert len(analysis) > 40
    assert {p: lab[p] for p in analysis} == {p: virtual[p] for p in analysis}


def test_lab_repro_after_the_build_does_nothing(lab_repo: dict) -> None:
    done = dvc(lab_repo["repo"], "repro")
    assert "Running stage" not in done.stdout, done.stdout


def test_raw_data_through_a_remote_then_nothing_to_redo(lab_repo: dict) -> None:
    """dvc push, a fresh clone, dvc pull: the reviewer's dvc repro has nothing to redo. The
    remote is the one .dvc/config names, a folder beside the repository."""
    repo = lab_repo["repo"]
    _git(repo, "add", "-A")
    _git(repo, "commit", "-q", "-m", "lab build")
    dvc(repo, "push")
    clone = repo.parent / "clone"
    _git(repo.parent, "clone", "-q", str(repo), str(clone))
    assert not (clone / "data/raw").exists()
    dvc(clone, "pull")
    done = dvc(clone, "repro")
    assert "Running stage" not in done.stdout, done.stdout
    assert dvc(clone, "status", "--json").stdout.strip() == "{}"
    assert (clone / "paper/main.pdf").read_bytes() == (repo / "paper/main.pdf").read_bytes()


def _macros(values_tex: Path) -> dict[str, str]:
    """values.tex as {macro name: value}."""
    out = {}
    for line in values_tex.read_text().splitlines():
        if line.startswith("\\newcommand{\\"):
            name, value = line[len("\\newcommand{\\") :].split("}{", 1)
            out[name] = value[:-1]
    return out
