"""The params files are validated on load: one message naming the file and the key, before any
work; each room loads only its own sections, and check-params checks every section present."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from granular_impact import params
from granular_impact.analysis.config import SmoothingConfig
from granular_impact.checks.config import CheckParams
from granular_impact.pipeline import cli
from tests.helpers import LAB_PARAMS, ROOT, VIRTUAL_PARAMS, run_cli, write_params


def _edited(tmp_path: Path, edit) -> Path:
    """One file with every section of the repository's two, edited."""
    path = write_params(tmp_path / "params.yaml")
    raw = yaml.safe_load(path.read_text())
    edit(raw)
    path.write_text(yaml.safe_dump(raw))
    return path


def test_repository_params_load(repo_params: CheckParams) -> None:
    assert repo_params.camera.frame_rate_hz == 30000
    assert set(repo_params.campaign()) == {
        "shape",
        "width",
        "target",
        "repeatability",
        "accelerometer",
        "deep_shape",
        "deep_width",
        "deep_target",
        "cutoff",
    }


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda r: r["camera"].update(frame_rte_hz=1), "unknown key 'camera.frame_rte_hz'"),
        (lambda r: r.update(smoothng={}), "unknown section 'smoothng'"),
        (lambda r: r["smoothing"].update(width_fraction=1.5), "smoothing.width_fraction = 1.5"),
        (lambda r: r["smoothing"].update(width_fraction=-0.1), "smoothing.width_fraction = -0.1"),
        (lambda r: r["camera"].update(cm_per_px="0.04"), "camera.cm_per_px must be a number"),
        (lambda r: r["camera"].update(cm_per_px=-0.04), "camera.cm_per_px = -0.04 is out of range"),
        (lambda r: r["camera"].update(bit_depth=10), "camera.bit_depth = 10 is not allowed"),
        (lambda r: r["synthesize"].update(fluctuations="yes"), "synthesize.fluctuations must be"),
        (lambda r: r["synthesize"].update(campaign="huge"), "synthesize.campaign = 'huge'"),
        (lambda r: r["camera"].pop("shutter_s"), "missing key 'camera.shutter_s'"),
        (
            lambda r: r["campaigns"]["small"]["shape"]["slopes"].append(-1),
            "campaigns.small.shape.slopes[2] = -1.0 is out of range",
        ),
        (
            lambda r: r["campaigns"]["paper"]["width"].update(targets=["mud"]),
            "campaigns.paper.width.targets: 'mud' is not defined",
        ),
        (lambda r: r["physics"].update(integrator="Euler"), "physics.integrator = 'Euler'"),
        (
            lambda r: r["numerics"]["groups"].pop("small"),
            "numerics.groups has no entry for campaign 'small'",
        ),
        (
            lambda r: r["numerics"]["runs"].update(huge=["sand_s0_w3.8_h90_1"]),
            "numerics.runs.huge: no such campaign",
        ),
        (
            lambda r: r["figures"].update(trajectory_height_cm=33),
            "figures.trajectory_height_cm (in the shape family of collapse): no drop of the "
            "virtual campaign",
        ),
        (
            lambda r: r["collapse"].update(width_slope=0.7),
            "collapse.width_target, collapse.width_slope: no drop of the virtual campaign 'paper'",
        ),
        # Values a later reader or an allocation depends on: refused here, with its bound.
        (lambda r: r["intruder"].update(mass_kg=1e300), "intruder.mass_kg = 1e+300 is out of"),
        (lambda r: r["camera"].update(cm_per_px=500), "camera.cm_per_px = 500.0 is out of range"),
        (lambda r: r["camera"].update(frame_rate_hz=0.5), "camera.frame_rate_hz = 0.5 is out of"),
        (lambda r: r["drag"].update(dz_cm=1e-7), "drag.dz_cm = 1e-07 is out of range"),
        (
            lambda r: r["accelerometer"].update(sample_rate_hz=1e9),
            "accelerometer.sample_rate_hz = 1000000000.0 is out of range",
        ),
        (
            lambda r: r["accelerometer"].update(sample_rate_hz=1e6),
            "samples per record, more than 100000",
        ),
        (lambda r: r["camera"].update(cm_per_px=10**400), "camera.cm_per_px = 1000"),
    ],
)
def test_bad_params_name_the_key(
    tmp_path: Path, edit, message: str, capsys: pytest.CaptureFixture
) -> None:
    path = _edited(tmp_path, edit)
    assert cli.main(["check-params", str(path)]) == 2
    error = capsys.readouterr().err
    assert str(path) in error
    assert message in error


def test_a_room_loads_its_own_sections_only(tmp_path: Path) -> None:
    """smoothing loads from a file whose camera section is broken and whose simulator sections
    are missing: a lab's params.yaml has none, and no stage of the lab reads them."""
    path = _edited(tmp_path, lambda r: r["camera"].update(bit_depth=10))
    assert params.section(path, "smoothing", SmoothingConfig).width_fraction == 0.025
    lab = tmp_path / "lab.yaml"
    lab.write_text(LAB_PARAMS.read_text())
    assert params.section(lab, "smoothing", SmoothingConfig).width_fraction == 0.025
    with pytest.raises(params.ParamsError, match=f"{lab}: missing section 'synthesize'"):
        params.load(CheckParams, lab)
    done = run_cli("check-params", lab)
    assert done.returncode == 0, done.stderr
    assert "the lab's sections" in done.stdout and "virtual" not in done.stdout


def test_the_loader_imports_no_room() -> None:
    """Loading a section builds only its own schema: params.py knows no room's config."""
    import ast

    tree = ast.parse((ROOT / "src/granular_impact/params.py").read_text())
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom) and n.module}
    imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
    assert {m for m in imported if m.startswith("granular_impact")} == {"granular_impact.schema"}


def test_check_params_refuses_numerics_runs_the_campaign_lacks(tmp_path: Path) -> None:
    """The campaign is one key: the paper campaign's runs under the small campaign are refused
    before any work, naming the key, the run and the campaign."""

    def edit(raw: dict) -> None:
        raw["synthesize"]["campaign"] = "small"
        raw["numerics"]["runs"]["small"] = raw["numerics"]["runs"]["paper"]

    path = _edited(tmp_path, edit)
    done = run_cli("check-params", path)
    assert done.returncode == 2
    assert (
        "numerics.runs.small: sand_s0_w3.8_h200_1, sand_s1_w2.2_h200_1 not in campaign 'small'"
        in (done.stderr)
    )
    small = _edited(tmp_path, lambda r: r["synthesize"].update(campaign="small"))
    assert run_cli("check-params", small).returncode == 0


def test_dvc_set_param_rewrites_nothing_else(tmp_path: Path) -> None:
    """``dvc exp run -S`` rewrites params.yaml with ruamel (flow-style lists come back in block
    style, comments after a list are lost): the file is written as it writes it."""
    from dvc.utils.hydra import apply_overrides

    for source, override in (
        (LAB_PARAMS, "smoothing.width_fraction=0.025"),
        (VIRTUAL_PARAMS, "numerics.subsets=12"),
    ):
        copy = tmp_path / source.name
        original = source.read_text()
        copy.write_text(original)
        apply_overrides(copy, [override])
        assert copy.read_text() == original, source


def test_scientific_notation_without_sign_reads_as_number(tmp_path: Path) -> None:
    path = _edited(tmp_path, lambda r: r["camera"].update(shutter_s="PLACEHOLDER"))
    path.write_text(path.read_text().replace("PLACEHOLDER", "1e-5"))
    assert params.load(CheckParams, path).camera.shutter_s == pytest.approx(1e-5)


def test_missing_file_and_bad_yaml(tmp_path: Path) -> None:
    with pytest.raises(params.ParamsError, match="no such params file"):
        params.section(tmp_path / "absent.yaml", "smoothing", SmoothingConfig)
    broken = tmp_path / "broken.yaml"
    broken.write_text("camera: [1, 2\n")
    with pytest.raises(params.ParamsError, match="not valid YAML"):
        params.load(CheckParams, broken)


def test_duplicated_key_is_refused(tmp_path: Path) -> None:
    """PyYAML keeps the last of two equal keys and DVC refuses the file: we refuse it too."""
    path = tmp_path / "params.yaml"
    path.write_text("constants:\n  g_m_s2: 9.81\n  g_m_s2: 9.7\n")
    done = run_cli("check-params", path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"granular-impact check-params: error: {path}: not valid YAML: key 'g_m_s2' appears "
        "twice in one mapping (lines 2 and 3)"
    ]


def test_command_line_refuses_bad_params_with_one_line(tmp_path: Path) -> None:
    path = _edited(tmp_path, lambda r: r["physics"].update(rtol=2.0))
    done = run_cli("check-params", path)
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [
        f"granular-impact check-params: error: {path}: physics.rtol = 2.0 is out of range; "
        "it must be < 1.0"
    ]
    ok = run_cli("check-params", cwd=ROOT)  # the repository's two files
    assert ok.returncode == 0, ok.stderr
    assert "params.yaml, virtual/params.yaml: valid" in ok.stdout


def test_check_params_imports_no_numerical_library() -> None:
    """Checking both files needs their schemas only: no numerical library is imported."""
    code = (
        "import sys\n"
        "from granular_impact.pipeline import cli\n"
        "assert cli.main(['check-params']) == 0\n"
        "print(sorted({'numpy', 'pandas', 'scipy', 'matplotlib', 'dask'} & set(sys.modules)))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, check=True
    )
    assert done.stdout.strip().splitlines()[-1] == "[]"
