"""The params check stages run before every stage that reads params, through real ``dvc repro``.

A throwaway DVC repository holds the two check stages exactly as dvc.yaml and virtual/dvc.yaml
write them, and stand-ins for two lab stages and a virtual one: each with its real stage's
``params:`` and stamp dependency, and a command that only writes one output file (the real
stages take minutes; what is tested here is DVC's order and the stamp, not the notebooks).
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
import yaml

from tests.helpers import ROOT, dvc, edit_yaml

#: (dvc.yaml, check stage, stand-in stage: the real stage whose ``params:`` it takes).
CHECKS = {
    "lab": ("dvc.yaml", "params", "kinematics"),
    "virtual": ("virtual/dvc.yaml", "virtual-params", "synthesize"),
}
#: Another lab stage, whose params an edit of ``smoothing`` leaves alone.
OTHER = "drag"


def _stand_in(stage: dict, deps: list[str], out: str) -> dict:
    """A stage with ``stage``'s params (and working folder), ``deps``, writing only ``out``."""
    write = f"import pathlib; pathlib.Path('{out}').write_text('built')"
    return {
        **({"wdir": stage["wdir"]} if "wdir" in stage else {}),
        "cmd": f'python -c "{write}"',
        "deps": deps,
        "params": stage["params"],
        "outs": [out],
    }


@pytest.fixture
def repo(tmp_path: Path) -> Path:
    """The throwaway repository, built once by ``dvc repro``."""
    repo = tmp_path / "repo"
    (repo / "virtual").mkdir(parents=True)
    for name in ("params.yaml", "virtual/params.yaml"):
        shutil.copy2(ROOT / name, repo / name)
    for room in CHECKS:
        manifest = repo / "data" / "code" / room / "cli.txt"
        manifest.parent.mkdir(parents=True, exist_ok=True)
        manifest.write_text("the check's code\n")
    dvc(repo, "init", "--no-scm", "-q")
    # As in the repository, the lab's stages are downstream of the virtual experiment's
    # (data/raw): a plain `dvc repro` (the lab's dvc.yaml) reaches both.
    upstream = {"virtual": [], "lab": ["data/synthesize.out"]}
    for room, (file, check, real) in CHECKS.items():
        stages = yaml.safe_load((ROOT / file).read_text())["stages"]
        (stamp,) = stages[check]["outs"][0]
        written = {check: stages[check]}
        for name in (real, OTHER) if room == "lab" else (real,):
            deps = [d for d in stages[name]["deps"] if d == stamp] + upstream[room]
            written[name] = _stand_in(stages[name], deps, f"data/{name}.out")
        (repo / file).write_text(yaml.safe_dump({"stages": written}, sort_keys=False))
    dvc(repo, "repro")
    return repo


def _outputs(repo: Path) -> dict[str, bytes]:
    """Every output file of the stand-ins, by path."""
    return {str(p.relative_to(repo)): p.read_bytes() for p in sorted((repo / "data").glob("*.out"))}


@pytest.mark.parametrize(
    ("file", "edit", "message"),
    [
        ("params.yaml", {"smoothing": {"width_fraction": -1}},
         "params.yaml: smoothing.width_fraction = -1.0 is out of range; it must be > 0.0"),
        ("params.yaml", {"drag": {"dz_cm_typo": 0.1}},
         "params.yaml: unknown key 'drag.dz_cm_typo'; allowed here: "),
        ("virtual/params.yaml", {"camera": {"frame_rate_hz": 0}},
         "virtual/params.yaml: camera.frame_rate_hz = 0"),
    ],
)  # fmt: skip
def test_a_bad_params_file_stops_dvc_repro_before_any_output_is_deleted(
    repo: Path, file: str, edit: dict, message: str
) -> None:
    before = _outputs(repo)
    locks = {p: p.read_bytes() for p in repo.rglob("dvc.lock")}
    edit_yaml(repo / file, **edit)
    done = dvc(repo, "repro", check=False)
    assert done.returncode != 0
    ours = [line for line in done.stderr.splitlines() if line.startswith("granular-impact ")]
    assert len(ours) == 1, done.stderr
    assert ours[0].startswith(f"granular-impact check-params: error: {message}"), ours[0]
    assert "Traceback" not in done.stdout + done.stderr
    assert _outputs(repo) == before and len(before) == 3
    assert {p: p.read_bytes() for p in repo.rglob("dvc.lock")} == locks


def test_a_knob_edit_re_runs_only_the_stages_that_read_it(repo: Path) -> None:
    """The stamp's bytes name the file, not its values: the check re-runs, writes the same
    stamp, and of the stages after it only the one whose params changed runs again."""
    stamps = {p: p.read_bytes() for p in (repo / "reports" / "params").iterdir()}
    assert len(stamps) == 2
    width = yaml.safe_load((repo / "params.yaml").read_text())["smoothing"]["width_fraction"]
    edit_yaml(repo / "params.yaml", smoothing={"width_fraction": width / 2})
    done = dvc(repo, "repro")
    ran = set(re.findall(r"^Running stage '(.+)':$", done.stdout, re.M))
    # Both checks read params.yaml; synthesize and drag read no smoothing key.
    assert ran == {"params", "virtual/dvc.yaml:virtual-params", "kinematics"}, done.stdout
    assert {p: p.read_bytes() for p in stamps} == stamps
