"""Names from params and tables are safe file-name parts and cells, ids stay the strings typed,
and a column is named once: each hostile case refused in one line naming the file, the key,
the run or the column, with nothing written."""

from __future__ import annotations

import csv
import re
from pathlib import Path

import pandas as pd
import pytest
import yaml

from granular_impact.analysis.collapse import CollapseError
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.runs import RunsError, read_runs
from granular_impact.io.tables import read_table
from granular_impact.manuscript.figures import fig2_dynamics, selection
from granular_impact.pipeline import cli
from granular_impact.stages import collapse
from tests.helpers import MASS, G, constant_drag_track, write_params, write_track

#: Names that must never become file names or cells: a way out of the folder, a subfolder, a
#: hidden file, an option, spreadsheet formulas, nothing, too long.
HOSTILE = [
    "../../../x",
    "sand/sub",
    "..",
    ".hidden",
    "-rf",
    "=1+1",
    "+1",
    "@SUM(A1)",
    "\tx",
    "\rx",
    "a b",
    "",
    "s" * 41,
]


def _one_line(capsys, code: int, *names: str) -> str:
    """Exit 2 and one line on stderr naming every one of ``names``."""
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1, err
    for name in names:
        assert name in err, (name, err)
    return err


# --------------------------------------------------------------------------------------------
# runs.csv: run ids, targets and series
# --------------------------------------------------------------------------------------------


def _runs_csv(path: Path, **cells: str) -> Path:
    """A two-run runs table, with some cells of the first run replaced, quoted as a spreadsheet
    quotes them (a carriage return inside a cell included)."""
    rows = [
        {"run": "sand_a", "series": "shape+width", "target": "sand", "slope": "0"},
        {"run": "sand_b", "series": "shape", "target": "sand", "slope": "0"},
    ]
    rows[0].update(cells)
    with path.open("w", newline="") as file:
        writer = csv.DictWriter(file, fieldnames=list(rows[1]))  # lines end in CR LF, as Excel
        writer.writeheader()
        writer.writerows(rows)
    return path


@pytest.mark.parametrize("name", HOSTILE)
@pytest.mark.parametrize("column", ["target", "series"])
def test_a_hostile_name_in_runs_csv_is_refused(tmp_path: Path, column: str, name: str) -> None:
    path = _runs_csv(tmp_path / "runs.csv", **{column: name})
    found = "empty" if not name else f"= {name!r}"
    with pytest.raises(RunsError, match=re.escape(f"{path}: run 'sand_a' has {column} {found};")):
        read_runs(path, ("target", "series", "slope"))


def test_a_formula_hidden_in_the_series_list_is_refused(tmp_path: Path) -> None:
    path = _runs_csv(tmp_path / "runs.csv", series="shape+=HYPERLINK(1)")
    with pytest.raises(RunsError, match="series = 'shape\\+=HYPERLINK"):
        read_runs(path, ("series",))


@pytest.mark.parametrize("name", [n for n in HOSTILE if n != "s" * 41])
def test_a_hostile_run_id_is_refused(tmp_path: Path, name: str) -> None:
    path = _runs_csv(tmp_path / "runs.csv", run=name)
    message = "row 1 has no run id" if not name else f"run id {name!r} is not usable as a file name"
    with pytest.raises(RunsError, match=re.escape(f"{path}: {message}")):
        read_runs(path, ())


def test_names_are_only_checked_when_read(tmp_path: Path) -> None:
    path = _runs_csv(tmp_path / "runs.csv", target="")
    assert list(read_runs(path, ("slope",))["run"]) == ["sand_a", "sand_b"]


@pytest.mark.parametrize("ids", [["007", "1e3"], ["0", "NaNa"], ["1_000", "inf0"]])
def test_run_ids_stay_the_strings_typed(tmp_path: Path, ids: list[str]) -> None:
    path = _runs_csv(tmp_path / "runs.csv", target="007")
    path.write_text(path.read_text().replace("sand_a", ids[0]).replace("sand_b", ids[1]))
    runs = read_runs(path, ("target", "series"))
    assert list(runs["run"]) == ids
    assert list(runs["target"]) == ["007", "sand"]


# --------------------------------------------------------------------------------------------
# Tables: a run column is text, a column is named once
# --------------------------------------------------------------------------------------------


def test_a_repeated_column_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "track.csv"
    path.write_text("t_s,z_cm,quality,z_cm\n0,1,ok,2\n")
    with pytest.raises(
        ValueError, match=re.escape(f"{path}: column 'z_cm' appears more than once")
    ):
        read_table(path, ("t_s", "z_cm"), ValueError, "track")


def test_a_column_named_like_pandas_renaming_is_not_a_repeat(tmp_path: Path) -> None:
    path = tmp_path / "t.csv"
    path.write_text("z_cm,z_cm.1,,\n1,2,,\n")
    assert list(read_table(path, ("z_cm",), ValueError, "t").columns[:2]) == ["z_cm", "z_cm.1"]


def test_the_command_line_refuses_a_track_with_a_repeated_column(tmp_path: Path, capsys) -> None:
    t, z, _ = constant_drag_track(2.0, 0.0)
    track = write_track(tmp_path / "track.csv", t, z)
    table = pd.read_csv(track)
    table.insert(len(table.columns), "z_cm_again", 0.0)
    track.write_text(table.to_csv(index=False).replace("z_cm_again", "z_cm", 1))
    out = tmp_path / "k.csv"
    code = cli.main(["kinematics", str(track), "--mass-kg", str(MASS), "-o", str(out)])
    _one_line(capsys, code, str(track), "'z_cm' appears more than once")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["track.csv"]


#: Run ids pandas would read as 7, 1000.0 and NaN, each with its drop's impact speed (m/s).
NUMERIC_IDS = {"007": 1.5, "1e3": 3.0, "NA": 4.5}
#: Their intruder, a flat cylinder in sand, and its drag table's name.
GROUP = ("sand", 0.0, 3.8)
LABEL = "sand_s0_w3.8"


def _kinematics(tmp_path: Path, kin_dir: Path) -> tuple[list[str], list[str]]:
    """Each run of ``NUMERIC_IDS`` through ``kinematics`` on the command line (an exact track
    of constant drag, b = 2 kg/m): its table ``kin_dir/<run>.csv`` and its one-row events."""
    outputs, events = [], []
    for run, v_i in NUMERIC_IDS.items():
        t, z, _ = constant_drag_track(v_i, 0.0)
        track = write_track(tmp_path / f"track{v_i}.csv", t, z)
        out, event = kin_dir / f"{run}.csv", tmp_path / f"events_{run}.csv"
        argv = ["kinematics", str(track), "--mass-kg", str(MASS), "--contact-row-px", "0"]
        assert cli.main([*argv, "-o", str(out), "--events", str(event)]) == 0
        outputs.append(str(out))
        events.append(str(event))
    return outputs, events


def _drag(outputs: list[str], events: list[str], path: Path) -> int:
    argv = ["drag", *outputs, "--events", *events, "--mass-kg", str(MASS), "-o", str(path)]
    return cli.main(argv)


def test_numeric_looking_run_ids_pair_on_the_command_line(tmp_path: Path, capsys) -> None:
    """Today's bug: the events tables read '007' as 7, and drag found 'no events for run(s) 007,
    1e3'."""
    outputs, events = _kinematics(tmp_path, tmp_path)
    drag = tmp_path / "drag.csv"
    assert _drag(outputs, events, drag) == 0, capsys.readouterr().err
    assert pd.read_csv(drag)["int_h_kg"].notna().any()


def _numeric_campaign(tmp_path: Path) -> tuple[Path, Path, Path]:
    """A raw folder, kinematics and drag folder as the stages leave them, for the runs of
    ``NUMERIC_IDS`` (one intruder, the repeatability series): the kinematics and drag of the
    command line, their events joined into the stage's ``summary.csv``."""
    raw, kin, drag = tmp_path / "raw", tmp_path / "kinematics", tmp_path / "drag"
    for folder in (raw, kin, drag):
        folder.mkdir()
    outputs, events = _kinematics(tmp_path, kin)
    assert _drag(outputs, events, drag / f"{LABEL}.csv") == 0
    summary = pd.concat([read_table(p, ("run",), ValueError, "events") for p in events])
    summary.to_csv(kin / "summary.csv", index=False)
    target, slope, width = GROUP
    runs = pd.DataFrame({"run": list(NUMERIC_IDS), "series": "repeatability", "target": target})
    runs = runs.assign(slope=slope, width_cm=width, mass_kg=MASS, grain_density_g_cm3=1.6)
    runs = runs.assign(release_height_cm=[10.0, 40.0, 90.0], frame_rate_hz=30000.0)
    runs.to_csv(raw / "runs.csv", index=False)
    assert "\n007,repeatability," in (raw / "runs.csv").read_text()
    assert "\n007," in (kin / "summary.csv").read_text()
    return raw, kin, drag


def test_numeric_looking_run_ids_reach_the_collapse_and_the_figures(tmp_path: Path) -> None:
    """Downstream of drag: runs.csv gave '007' and summary.csv 7 (and 'NA' NaN), so the
    collapse's merge failed ('merge on str and int64 columns') and figures 2-4 looked for
    7.csv. Read as text, the collapse stage's numbers and the figures' selections find every
    run."""
    raw, kin, drag = _numeric_campaign(tmp_path)
    runs = read_runs(raw / "runs.csv", collapse.RUN_COLUMNS)
    summary = read_table(kin / "summary.csv", ("run",), CollapseError, "kinematics summary")
    curve = read_table(drag / f"{LABEL}.csv", ("z_cm", "int_h_kg"), CollapseError, "drag table")
    metrics, fits, _ = collapse.campaign_collapse(
        runs, summary, {GROUP: curve}, CollapseConfig(), G
    )
    assert metrics["repeat_series"]["runs"] == len(NUMERIC_IDS)
    assert list(fits["group"]) == [LABEL] and list(fits["runs"]) == [len(NUMERIC_IDS)]
    assert fits["eq3_b_kg_m"].iloc[0] == pytest.approx(2.0, rel=1e-4)  # the tracks' b
    table = selection.events(raw, kin)
    assert list(selection.group_runs(table, *GROUP)["run"]) == list(NUMERIC_IDS)
    assert table["K_i_J"].notna().all()
    assert list(fig2_dynamics.load(str(raw), str(kin)).kinematics) == list(NUMERIC_IDS)


def test_the_collapse_stage_reads_numeric_looking_run_ids(tmp_path: Path) -> None:
    raw, kin, drag = _numeric_campaign(tmp_path)
    out, metrics_path = tmp_path / "collapse", tmp_path / "collapse.json"
    metrics = collapse.collapse_campaign(raw, kin, drag, out, metrics_path, CollapseConfig(), G)
    assert metrics["fits"][LABEL]["runs"] == len(NUMERIC_IDS)


# --------------------------------------------------------------------------------------------
# The virtual experiment's params: targets, beds, campaigns, series
# --------------------------------------------------------------------------------------------


def _named(raw: dict, where: str, name: str) -> str:
    """``raw`` with a ``name`` added where a name is given; the key the refusal names."""
    if where == "targets":
        raw["targets"][name] = raw["targets"]["sand"]
        series = raw["campaigns"]["small"]["shape"]
        raw["campaigns"]["small"]["evil"] = {**series, "targets": [name]}
        return "targets"
    if where == "beds":
        raw["beds"][name] = raw["beds"]["default"]
        raw["synthesize"]["bed"] = name
        return "beds"
    if where == "series":
        raw["campaigns"]["small"][name] = raw["campaigns"]["small"]["shape"]
        return "campaigns.small"
    raw["campaigns"][name] = raw["campaigns"]["small"]
    return "campaigns"


@pytest.mark.parametrize("name", ["../../../x", "sand/sub", "=cmd", "", "s" * 41])
@pytest.mark.parametrize("where", ["targets", "beds", "series", "campaigns"])
def test_a_hostile_name_in_params_is_refused_by_check_params_and_synthesize(
    tmp_path: Path, capsys, where: str, name: str
) -> None:
    path = write_params(tmp_path / "params.yaml")
    raw = yaml.safe_load(path.read_text())
    key = _named(raw, where, name)
    path.write_text(yaml.safe_dump(raw))
    code = cli.main(["check-params", str(path)])
    _one_line(capsys, code, f"{path}: {key}: {name[:60]!r} is not usable as a name")
    raw_dir, truth = tmp_path / "out" / "raw", tmp_path / "out" / "truth"
    argv = ["synthesize", "--params", str(path), "--lab-params", str(path)]
    code = cli.main([*argv, "--raw", str(raw_dir), "--truth", str(truth)])
    _one_line(capsys, code, f"{key}: {name[:60]!r} is not usable as a name")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml"], "something written"


def test_the_repositorys_params_pass(capsys) -> None:
    from tests.helpers import LAB_PARAMS, VIRTUAL_PARAMS

    assert cli.main(["check-params", str(LAB_PARAMS), str(VIRTUAL_PARAMS)]) == 0
    assert "valid" in capsys.readouterr().out
