"""A lab's build: the repository without its virtual/ folder, the recordings in data/raw (`dvc add
data/raw`, `dvc repro`), and a real-data paper shared through a DVC remote.

The lab's recordings are the session's small virtual build's videos and runs.csv (the videos
hard-linked).
Nothing else of the virtual build is there: no virtual/ folder (its params, stages and
notebooks), no truth, no checks' reports; no script and no edit turns the tree into a lab's.
"""

from __future__ import annotations

import shutil
import subprocess
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml

from tests.helpers import copy_repository, dvc, linked_copy, outputs_digest

pytestmark = [
    pytest.mark.full,
    pytest.mark.skipif(
        shutil.which("latexmk") is None or shutil.which("pdftotext") is None,
        reason="needs TeX (scripts/install-tex.sh) and pdftotext (poppler-utils)",
    ),
]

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


def _git(repo: Path, *args: str) -> None:
    identity = ["-c", "user.name=lab", "-c", "user.email=lab@example.org"]
    subprocess.run(["git", *identity, *args], cwd=repo, check=True, capture_output=True)


@pytest.fixture(scope="module")
def lab_repo(built_repo: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict]:
    """The lab's tree, its recordings added to DVC, every stage built from data/raw.

    It shares the session's DVC cache, where the virtual build left its run cache: every stage
    is made to run (``--no-run-cache``), as in a lab that has never run them."""
    base = tmp_path_factory.mktemp("lab")
    repo = copy_repository(base / "repo", virtual=False, cache=built_repo / ".dvc" / "cache")
    linked_copy(built_repo / "data" / "raw", repo / "data" / "raw")
    dvc(repo, "add", "data/raw")
    built = dvc(repo, "repro", "--no-run-cache")
    yield {"repo": repo, "stdout": built.stdout}
    shutil.rmtree(base)


def test_the_lab_tree_has_no_virtual_experiment(lab_repo: dict) -> None:
    repo = lab_repo["repo"]
    assert not (repo / "virtual").exists() and not (repo / "data/truth").exists()
    assert not (repo / "scripts/lab-mode.sh").exists()
    lock = (repo / "dvc.lock").read_text()
    for simulator in ("synthesize", "virtual/params.yaml", "data/truth", "camera", "physics"):
        assert simulator not in lock, simulator
    assert sorted(p.name for p in (repo / "reports/stages").iterdir()) == [
        ".gitignore",
        "collapse.json",
    ]
    tables = sorted(p.name for p in (repo / "reports/tables").iterdir())
    assert tables == [".gitignore", "fits.csv", "stops.csv"]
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
    """Built without the virtual experiment, the analysis' outputs are the virtual build's,
    byte for byte."""
    lab, virtual = outputs_digest(lab_repo["repo"]), outputs_digest(built_repo)
    # Figure 6 draws the true tip terms beside the recovered ones in the virtual build only.
    virtual_only = {"paper/figures/fig6.pdf"}
    analysis = [
        p for p in lab if p.startswith(("data/", "paper/figures/")) and p not in virtual_only
    ]
    assert len(analysis) > 40
    assert {p: lab[p] for p in analysis} == {p: virtual[p] for p in analysis}


def test_lab_site_has_the_lab_pages_and_no_virtual_one(lab_repo: dict) -> None:
    """The edition of a lab's build: its nine figures and its own stages' notebooks."""
    site = lab_repo["repo"] / "site"
    figures = sorted(p.stem for p in (site / "figures").glob("*.html"))
    assert figures == sorted(f"figure-{n}" for n in range(1, 10))
    stages = yaml.safe_load((lab_repo["repo"] / "dvc.lock").read_text())["stages"]
    notebooks = {p.stem for p in (site / "notebooks").glob("*.html")}
    # The stages that run a notebook (the checks of params, the plots' copies and the site run a
    # module), each with its executed notebook among its outputs.
    ran_notebooks = {
        name
        for name, stage in stages.items()
        if any(out["path"] == f"reports/notebooks/{name}.ipynb" for out in stage.get("outs", []))
    }
    assert len(ran_notebooks) == 14
    assert notebooks == ran_notebooks
    pages = "".join(p.read_text() for p in site.rglob("*.html") if p.parent.name != "notebooks")
    assert "numerics" not in pages and "virtual/dvc.lock" not in pages
    assert "on a virtual experiment" not in (site / "index.html").read_text()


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
