"""One group, one intruder: the drag and collapse stages refuse groups whose names coincide, runs
without a target, a group of several masses, and impact energies that are not m v_i^2 / 2 (a
K_i_J edited, or a drag --mass-kg the kinematics did not use), naming the runs; a right campaign
still gives its curve."""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import pandas as pd
import pytest

from granular_impact.analysis.collapse import CollapseError
from granular_impact.analysis.config import CollapseConfig, DragConfig, SmoothingConfig
from granular_impact.analysis.drag import DragError
from granular_impact.analysis.kinematics import kinematics
from granular_impact.io.outputs import write_csv
from granular_impact.pipeline import cli
from granular_impact.stages.collapse import collapse_campaign
from granular_impact.stages.drag import drag_campaign, intruder_groups
from tests.helpers import MASS, G, constant_drag_track, write_track

#: Impact speeds (m/s) of the runs, enough that drag.min_runs does not end the curve at once.
SPEEDS = (3.0, 4.0, 5.0, 6.0, 7.0)
RUNS = [f"run{i}" for i in range(len(SPEEDS))]


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory) -> dict[str, tuple[pd.DataFrame, dict]]:
    """Each run's kinematics table and events, from an exact track of the flat intruder."""
    folder = tmp_path_factory.mktemp("tracks")
    found = {}
    for run, v_i in zip(RUNS, SPEEDS, strict=True):
        t, z, _ = constant_drag_track(v_i, 0.0)
        track = write_track(folder / f"{run}.csv", t, z)
        found[run] = kinematics(track, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
    return found


def _campaign(tmp_path: Path, measured: dict, **columns: list) -> tuple[Path, Path]:
    """A raw folder whose runs.csv has the runs of ``measured`` (one sand intruder unless
    ``columns`` say otherwise) and the kinematics stage's folder of them."""
    raw, kin = tmp_path / "raw", tmp_path / "kin"
    raw.mkdir()
    kin.mkdir()
    runs = {
        "run": RUNS,
        "target": ["sand"] * len(RUNS),
        "slope": [1.0] * len(RUNS),
        "width_cm": [3.8] * len(RUNS),
        "mass_kg": [MASS] * len(RUNS),
        "grain_density_g_cm3": [2.1] * len(RUNS),
        "series": ["height"] * len(RUNS),
    }
    pd.DataFrame(runs | columns).to_csv(raw / "runs.csv", index=False)
    for run, (frame, _) in measured.items():
        write_csv(frame, kin / f"{run}.csv")
    events = pd.DataFrame([{"run": run, **summary} for run, (_, summary) in measured.items()])
    write_csv(events, kin / "summary.csv")
    return raw, kin


def _drag(tmp_path: Path, raw: Path, kin: Path) -> pd.DataFrame:
    return drag_campaign(raw, kin, tmp_path / "drag", DragConfig())


def test_a_right_campaign_gives_its_curve(tmp_path: Path, measured) -> None:
    summary = _drag(tmp_path, *_campaign(tmp_path, measured))
    assert list(summary["group"]) == ["sand_s1_w3.8"]
    assert (tmp_path / "drag" / "sand_s1_w3.8.csv").is_file()


@pytest.mark.parametrize(
    ("column", "values", "names"),
    [
        ("slope", [1.0, 1.0, 1.0, 1.0000001, 1.0000001], ["slope 1.0", "slope 1.0000001"]),
        ("width_cm", [3.8, 3.8, 3.8, 3.8000001, 3.8], ["width_cm 3.8", "width_cm 3.8000001"]),
        ("target", ["sand", "sand", "Sand", "Sand", "sand"], ["target 'Sand'", "target 'sand'"]),
    ],
)
def test_groups_with_one_name_are_refused(tmp_path: Path, measured, column, values, names) -> None:
    """Slopes 1.0 and 1.0000001 both print as s1: one curve would overwrite the other and the
    summary list the group twice; labels differing in case name one file on macOS."""
    raw, kin = _campaign(tmp_path, measured, **{column: values})
    with pytest.raises(DragError, match=r"runs.csv: runs 'run\d' .* and 'run\d' .*one name") as err:
        _drag(tmp_path, raw, kin)
    for name in names:
        assert name in str(err.value)
    assert not (tmp_path / "drag").exists()
    with pytest.raises(CollapseError, match="one name"):
        collapse_campaign(
            raw,
            kin,
            tmp_path / "drag",
            tmp_path / "collapse",
            tmp_path / "collapse.json",
            CollapseConfig(),
            G,
        )


@pytest.mark.parametrize("target", ["", " "])
def test_a_run_without_a_target_is_refused(tmp_path: Path, measured, target) -> None:
    """A run with no target would drop out of the grouping unseen (pandas drops empty keys):
    the stage refuses it (runs.csv's reader may already), and so does the grouping itself."""
    raw, kin = _campaign(tmp_path, measured, target=["sand", target, "sand", "sand", "sand"])
    with pytest.raises(ValueError, match=r"runs.csv: run 'run1' has (an empty )?target"):
        _drag(tmp_path, raw, kin)
    runs = pd.read_csv(raw / "runs.csv")
    with pytest.raises(DragError, match=r"runs.csv: run 'run1' has an empty target"):
        intruder_groups(runs, raw / "runs.csv", DragError)


def test_a_group_of_two_masses_is_refused(tmp_path: Path, measured) -> None:
    """A 1.01-for-0.101 typo: only the first run's mass was used, and h came out tenfold."""
    raw, kin = _campaign(tmp_path, measured, mass_kg=[MASS, MASS, 1.01, MASS, MASS])
    with pytest.raises(
        DragError,
        match=r"runs.csv: group 'sand_s1_w3.8' has more than one mass_kg: run 'run0' 0.101, "
        r"run 'run2' 1.01",
    ):
        _drag(tmp_path, raw, kin)


def test_masses_that_differ_only_in_formatting_are_one(tmp_path: Path, measured) -> None:
    raw, kin = _campaign(tmp_path, measured, mass_kg=[MASS, MASS * (1 + 1e-9), MASS, MASS, MASS])
    _drag(tmp_path, raw, kin)


def test_an_impact_energy_that_is_not_half_m_v_squared_is_refused(tmp_path: Path, measured) -> None:
    raw, kin = _campaign(tmp_path, measured)
    events = pd.read_csv(kin / "summary.csv")
    events.loc[2, "K_i_J"] *= 10.0
    write_csv(events, kin / "summary.csv")
    with pytest.raises(
        DragError, match=r"summary.csv: run 'run2' has K_i_J = 12.6\d+ J, but m v_i\^2 / 2 = 1.26"
    ) as err:
        _drag(tmp_path, raw, kin)
    assert "K_i_J gives m = 1.01 kg" in str(err.value)
    assert f"mass_kg of {raw / 'runs.csv'}" in str(err.value)


def _main(*args: object) -> tuple[int, str]:
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main([str(a) for a in args])
    return code, stderr.getvalue()


@pytest.mark.parametrize(("mass", "code"), [(MASS, 0), (1.01, 2), (0.1, 2)])
def test_drag_mass_option_must_be_the_kinematics_mass(tmp_path: Path, measured, mass, code) -> None:
    """--mass-kg 1.01 for events of 0.101 kg gave int h dz down to -1.07 kg with exit 0."""
    _, kin = _campaign(tmp_path, measured)
    out = tmp_path / "drag.csv"
    args = [kin / f"{run}.csv" for run in RUNS]
    found, stderr = _main(
        "drag", *args, "--events", kin / "summary.csv", "--mass-kg", mass, "-o", out
    )
    assert found == code, stderr
    if code:
        line = stderr.strip()
        assert "\n" not in line and "run 'run0'" in line and "(--mass-kg)" in line
        assert "K_i_J gives m = 0.101 kg" in line and not out.exists()
