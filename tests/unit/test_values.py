"""The manuscript's switches: its mode is whether the virtual experiment's reports are in
``reports/stages/`` (all of them: the virtual build; none: a lab's; a partial set stops it), and
whether a fit determines its constants chooses what the text may claim of it."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from granular_impact import params
from granular_impact.io.runs import group_label
from granular_impact.manuscript.build import ManuscriptError
from granular_impact.manuscript.values import (
    ENSEMBLE_ERROR_NAMES,
    ENSEMBLE_ERRORS,
    VIRTUAL_METRICS,
    Clause,
    Key,
    Quoted,
    QuotedParams,
    TableKey,
    collapse_values,
    count_clause,
    coverage_clause,
    deep_repeat_values,
    deep_repeats,
    edge_note,
    ensemble_outlier_values,
    ensemble_values,
    eq4_groups_clause,
    exponent_values,
    floor_clauses,
    grid_position,
    is_virtual,
    no_pair_sentence,
    percent_short_of_one,
    rival_clause,
    spread_change,
    spread_verb,
    stop_scaling_verdict,
    text_switches,
    virtual_metrics,
    write_values,
)
from tests.helpers import LAB_PARAMS, ROOT, macros_off_their_sources


def _metrics(folder: Path, names: tuple[str, ...]) -> Path:
    folder.mkdir()
    (folder / "collapse.json").write_text("{}")
    for name in names:
        (folder / f"{name}.json").write_text(json.dumps({"from": name}))
    return folder


def test_virtual_mode_reads_every_check(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", VIRTUAL_METRICS)
    assert is_virtual(folder)
    assert virtual_metrics(folder) == {name: {"from": name} for name in VIRTUAL_METRICS}


def test_lab_mode_reads_none(tmp_path: Path) -> None:
    folder = _metrics(tmp_path / "m", ())
    assert not is_virtual(folder)
    assert virtual_metrics(folder) == {}


@pytest.mark.parametrize(
    ("present", "missing"),
    [
        (
            ("virtual_experiment", "validation"),
            r"numerics\.json, \S+stability\.json, \S+ensemble\.json are missing",
        ),
        (("validation",), r"virtual_experiment\.json, .*ensemble\.json are missing"),
    ],
)
def test_a_partial_set_stops_the_build(tmp_path: Path, present, missing) -> None:
    folder = _metrics(tmp_path / "m", present)
    with pytest.raises(ManuscriptError, match=missing):
        virtual_metrics(folder)


@pytest.mark.parametrize(
    ("virtual", "switch"), [(True, "\\virtualtrue"), (False, "\\virtualfalse")]
)
def test_values_tex_sets_the_switches_before_the_macros(tmp_path: Path, virtual, switch) -> None:
    path = tmp_path / "values.tex"
    switches = {"virtual": virtual, "EqFourFlatSandDetermined": False}
    runs = "data/raw/runs.csv"
    values = {
        "NRuns": Quoted("13", TableKey(runs, "run", "count")),
        "KiMax": Quoted("4.1", TableKey(runs, "K_i_J", "max", join="data/kinematics/summary.csv")),
    }
    write_values(values, path, switches)
    assert path.read_text().splitlines()[1:] == [
        "\\EqFourFlatSandDeterminedfalse",
        switch,
        "% KiMax: table data/raw/runs.csv join data/kinematics/summary.csv column K_i_J max "
        "times 1, general format",
        "\\newcommand{\\KiMax}{4.1}",
        "% NRuns: table data/raw/runs.csv column run count times 1, general format",
        "\\newcommand{\\NRuns}{13}",
    ]


def test_every_switch_is_declared_in_main_tex(tmp_path: Path) -> None:
    """A switch values.tex sets but main.tex never declares would stop LaTeX."""
    main = (ROOT / "paper" / "main.tex").read_text()
    runs, fits = tmp_path / "raw", tmp_path / "collapse"
    runs.mkdir()
    fits.mkdir()
    config = params.load(QuotedParams, LAB_PARAMS)
    c = config.collapse
    pd.DataFrame(
        {"target": ["sand", "couscous"], "slope": [c.density_slope] * 2, "width_cm": [3.8] * 2}
    ).to_csv(runs / "runs.csv", index=False)
    groups = [group_label(t, c.density_slope, c.density_width_cm) for t in ("sand", "couscous")]
    pd.DataFrame(
        {"group": groups, "eq4_b_kg_m": [67.0, 6.7], "eq4_unconstrained": [True, False]}
    ).to_csv(fits / "fits.csv", index=False)
    switches = text_switches(config, runs, fits, tmp_path)
    assert switches == {
        "virtual": False,
        "EqFourFlatCouscousDetermined": True,
        "EqFourFlatCouscousPinned": False,
        "EqFourFlatSandDetermined": False,
        "EqFourFlatSandPinned": False,
    }
    for name in switches:
        assert f"\\newif\\if{name}\n" in main, name


def test_a_switch_name_that_is_not_letters_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ManuscriptError, match="macro name 'eq_4' must be letters only"):
        write_values({}, tmp_path / "values.tex", {"eq_4": True})


@pytest.mark.parametrize(
    ("floor_runs", "clause", "remainder"),
    [
        (0, "which no run of this campaign reached", ""),
        (1, "which 1 run reached", " (the remaining 1 reached the floor)"),
        (3, "which 3 runs reached", " (the remaining 3 reached the floor)"),
    ],
)
def test_floor_clauses_follow_the_count(
    tmp_path: Path, floor_runs: int, clause: str, remainder: str
) -> None:
    """The count comes from the validation report's key, which the clauses quote: a campaign
    with runs on the floor prints a number the tests trace."""
    report = {"stops": {"floor_runs": floor_runs}}
    values = floor_clauses(report)
    assert values == {"FloorRunsClause": clause, "FloorRemainder": remainder}
    (tmp_path / "reports" / "stages").mkdir(parents=True)
    (tmp_path / "reports" / "stages" / "validation.json").write_text(json.dumps(report))
    write_values(values, tmp_path / "values.tex", {})
    assert macros_off_their_sources((tmp_path / "values.tex").read_text(), tmp_path) == []


@pytest.mark.parametrize(
    ("count", "clause"), [(0, "no group is"), (1, "1 group is"), (4, "4 groups are")]
)
def test_count_clause_follows_the_count(count: int, clause: str) -> None:
    assert count_clause(count, "group") == clause


@pytest.mark.parametrize(
    ("used", "best", "words"),
    [
        (0.025, 0.025, "at the optimum of X"),
        (0.025, 0.035, "one grid step below the optimum of X"),
        (0.025, 0.05, "two grid steps below the optimum of X"),
        (0.05, 0.02, "three grid steps above the optimum of X"),
        (0.03, 0.035, "off the grid scanned for X (smallest error at 3.5\\,\\%)"),
        # A best window at an end of the scan is no optimum: the error may fall beyond it.
        (0.025, 0.1, "three grid steps below the scan's edge, where the error of X is smallest"),
        (0.01, 0.01, "at the scan's edge, where the error of X is smallest"),
    ],
)
def test_grid_position_says_where_the_setting_lies(used: float, best: float, words: str) -> None:
    grid = [0.01, 0.02, 0.025, 0.035, 0.05, 0.1]
    at_edge = best in (grid[0], grid[-1])  # the numerics report's flag
    assert grid_position(grid, used, best, "X", at_edge) == words


def test_a_smallest_error_at_the_scan_edge_is_no_optimum_in_the_text() -> None:
    assert edge_note(True) == ", an end of the scanned range, so no minimum is bracketed"
    assert edge_note(False) == ""


def test_the_setting_that_beats_the_default_is_named_from_the_front() -> None:
    """The default off the front: the cheapest front setting with at most its error and fewer
    evaluations is named, with its numbers quoted from their keys; none such, no clause (no
    hand-written "does better")."""
    default = {"method": "RK45", "rtol": 1e-8, "evaluations": 242, "error": 1.455e-9}
    front = [
        {"method": "RK45", "rtol": 1e-7, "evaluations": 164, "error": 2.9e-8},
        {"method": "DOP853", "rtol": 1e-7, "evaluations": 182, "error": 1.05e-9},
        {"method": "DOP853", "rtol": 1e-8, "evaluations": 227, "error": 4.7e-10},
        {"method": "DOP853", "rtol": 1e-10, "evaluations": 347, "error": 6.3e-12},
    ]
    numerics = {"p": {"default": default, "pareto_front": front}}
    clause = rival_clause(numerics, "p")
    assert clause == (
        ", where DOP853 at $\\mathrm{rtol}=1.0\\times 10^{-7}$ reaches $1.1\\times 10^{-9}$"
        " in 182 evaluations"
    )
    assert [key.path for key in clause.quotes][-1] == "p.pareto_front.1.evaluations"
    numerics["p"]["pareto_front"] = front[:1] + front[3:]
    assert rival_clause(numerics, "p") == ""


def test_a_scaling_that_moves_the_targets_apart_is_said_to() -> None:
    closer = {"spread_unscaled": 0.29, "spread_rho_half": 0.15}
    apart = {"spread_unscaled": 0.10, "spread_rho_half": 0.15}
    assert spread_change(closer, "spread_rho_half").startswith("brings the two targets closer")
    assert spread_change(apart, "spread_rho_half").startswith("does not bring")


def test_the_better_stop_scaling_is_named_first() -> None:
    half = stop_scaling_verdict({"spread_rho_half": 0.03, "spread_rho": 0.11})
    assert half.startswith("collapse better under the reference's")
    assert half.endswith("(11.0\\,\\%)"), "to the decimal of the spreads' ensemble errors"
    rho = stop_scaling_verdict({"spread_rho_half": 0.15, "spread_rho": 0.02})
    assert rho.startswith("collapse better under $\\rho_g\\tstop$ (2")


def test_exponent_verdicts_become_words() -> None:
    tests = {
        "width": {"value": 1.48, "err": 0.15, "pull": -3.5, "verdict": "rejected"},
        "shape": {"value": 2.1, "err": 0.5, "pull": 0.2, "verdict": "consistent"},
        "density": {
            "value": 1.0,
            "err": float("nan"),
            "pull": float("nan"),
            "verdict": "undetermined",
        },
    }
    values = exponent_values({"exponents": tests})
    assert values["WidthExponent"] == "1.48" and values["WidthExponentVerdict"] == "rejecting"
    assert values["ShapeExponentVerdict"] == "consistent with"
    assert values["DensityExponentErr"] == "--"


def _ensemble(sigma_width: float) -> dict:
    verdict = {"rejected_fraction": 0.0, "exponent_mean": 2.0, "exponent_std": sigma_width}
    return {
        "campaigns": {"default": 50, "width_w1.5": 20},
        "reference_bed": "default",
        "drops_per_intruder": 13,
        "tracker_error_px": {"noise": 0.007, "offset": 0.03},
        "power": {
            "width": {
                "sigma": sigma_width,
                "formal_err_mean": 0.13,
                "difference_2_sigma": 2 * sigma_width,
                "difference_3_sigma": 3 * sigma_width,
                "alternatives": {"width_w1.5": {"drops_per_intruder_3_sigma": 7.2}},
            }
        },
        "verdicts": {
            "default/width": {**verdict, "true_exponent": 2.0, "hypothesis": 2.0},
            "width_w1.5/width": {
                **verdict,
                "rejected_fraction": 0.6,
                "exponent_mean": 1.48,
                "true_exponent": 1.5,
                "hypothesis": 2.0,
            },
        },
        "headline": {
            "width_spread_w2": {"mean": 0.08, "std": 0.022},
            "kp_end_sand_s0_w3.8": {"mean": 0.071, "std": 0.02},
        },
        "committed_pulls": {"a": 0.5, "b": -2.5, "c": 1.0},
    }


@pytest.mark.parametrize(("sigma", "resolved"), [(0.12, "tells"), (0.2, "does not tell")])
def test_the_power_says_whether_the_design_tells_the_alternative(
    sigma: float, resolved: str
) -> None:
    values = ensemble_values(_ensemble(sigma), "sand_s0_w3.8")
    assert values["ResolvedWidth"] == resolved
    assert values["RejectedWidth"] == "60" and values["DropsNeededWidth"] == "8"
    assert values["WidthSpreadScaledErr"] == "2.2"
    assert (values["CommittedNumbers"], values["CommittedInsideTwoSigma"]) == ("3", "2")
    assert (values["KpEndFlatMean"], values["KpEndFlatStd"]) == ("0.071", "0.020")


def test_the_text_names_the_errors_that_include_outlying_campaigns(tmp_path: Path) -> None:
    """One campaign far out makes the density collapse's error 19 points, the bulk's 2.7: the
    sentence names it with how many of the reference bed's campaigns it is and the bulk's
    error; a report without counts says nothing."""
    bulk = {"mean": 0.05, "std": 0.02, "median": 0.05, "outliers": 0, "std_bulk": 0.02}
    headline = {key: bulk for key in ENSEMBLE_ERRORS.values()}
    headline["density_spread_rho"] = bulk | {"std": 0.19, "outliers": 1, "std_bulk": 0.027}
    sizes = {"campaigns": {"default": 50, "width_w1.5": 20}, "reference_bed": "default"}
    sentence = ensemble_outlier_values({"outlier_mads": 5.0, "headline": headline} | sizes)
    assert sentence["EnsembleOutliers"] == (
        "The errors of some numbers include campaigns beyond 5 median absolute deviations of "
        "the median: the density collapse (1 of the 50 campaigns; 2.7 points without it)."
    )
    # Each number is a value of the report it quotes; the exponent of rho_g^{1/2} is its name's.
    (tmp_path / "reports" / "stages").mkdir(parents=True)
    report = {"outlier_mads": 5.0, "headline": headline} | sizes
    headline["t_stop_spread_rho_half"] = bulk | {"outliers": 2, "std_bulk": 0.007}
    (tmp_path / "reports" / "stages" / "ensemble.json").write_text(json.dumps(report))
    write_values(ensemble_outlier_values(report), tmp_path / "values.tex", {})
    assert "^{1/2}" in (tmp_path / "values.tex").read_text()
    assert macros_off_their_sources((tmp_path / "values.tex").read_text(), tmp_path) == []
    clean = ensemble_outlier_values({"outlier_mads": 5.0, "headline": {"x": bulk}} | sizes)
    assert clean["EnsembleOutliers"].startswith("No quoted error")
    assert ensemble_outlier_values({"headline": headline}) == {"EnsembleOutliers": ""}
    assert set(ENSEMBLE_ERRORS.values()) <= set(ENSEMBLE_ERROR_NAMES)


def test_deep_repeats_count_each_ladders_highest_drops(tmp_path: Path) -> None:
    """The fewest repeats of a ladder's highest drops are quoted, the intruders dropped more
    often named; a repeatability series or a single drop from one height is no ladder."""
    runs = pd.DataFrame(
        {
            "target": ["sand"] * 9 + ["couscous"] * 3,
            "slope": [0.0] * 6 + [1.0] * 3 + [2.1, 1.0, 1.0],
            "width_cm": [3.8] * 12,
            "release_height_cm": [10, 200, 200, 200, 40, 40, 10, 200, 200, 60, 40, 40],
            "series": ["shape", "shape", "deep", "deep", "repeatability", "repeatability"]
            + ["shape", "shape", "deep", "accelerometer", "repeatability", "repeatability"],
        }
    )
    assert deep_repeats(runs).to_dict() == {("sand", 0.0, 3.8): 3, ("sand", 1.0, 3.8): 2}
    values = deep_repeat_values(runs)
    assert values == {
        "NDeepRepeats": "2",
        "DeepRepeatsMoreClause": ", the $s=0$, $w=3.8$~cm intruder in sand 3 times",
    }
    # Each count is keyed to the runs.csv rows it counts, which the tests count on their own.
    (tmp_path / "data" / "raw").mkdir(parents=True)
    runs.to_csv(tmp_path / "data" / "raw" / "runs.csv", index=False)
    write_values(values, tmp_path / "values.tex", {})
    assert macros_off_their_sources((tmp_path / "values.tex").read_text(), tmp_path) == []


def test_coverage_clause_names_a_worst_group_only_below_full_coverage() -> None:
    assert coverage_clause(1.0, 0.999, "sand s0 w3.8") == "at every depth of every group"
    assert coverage_clause(0.97, 0.9, "sand s0 w3.8") == (
        "at 97\\,\\% of all depths and at 90\\,\\% in the least well covered group (sand s0 w3.8)"
    )


def test_eq4_groups_clause_leaves_out_an_empty_reason() -> None:
    assert eq4_groups_clause(["sand_s0_w3.8"], ["sand_s0_w3.8", "sand_s1_w3"]) == (
        "$b$ at the upper bound of its range in 1 (sand s0 w3.8); "
        "a standard error above half a value in 1 (sand s1 w3)"
    )
    assert (
        eq4_groups_clause([], ["sand_s1_w3"])
        == "a standard error above half a value in 1 (sand s1 w3)"
    )


def test_no_pair_sentence_is_left_out_when_every_group_has_pairs() -> None:
    drag = pd.DataFrame({"group": ["sand_s0_w3.8", "couscous_s1_w3.8"], "pairs_used": [10, 0]})
    assert no_pair_sentence(drag).startswith(" In 1 group (couscous s1 w3.8) no pair was possible")
    assert no_pair_sentence(drag.assign(pairs_used=[10, 3])) == ""


def test_spread_verb_follows_the_spreads() -> None:
    assert spread_verb(0.5, 0.1) == "falls"
    assert spread_verb(0.1, 0.5, "falling", "rising") == "rising"


def test_a_fraction_short_of_one_never_prints_as_100_per_cent() -> None:
    assert percent_short_of_one(0.9999935, 2) == "99.999"
    assert percent_short_of_one(1.0, 2) == "100.00"
    assert percent_short_of_one(0.9876, 2) == "98.76"


def _built(tmp_path: Path) -> Path:
    """A repository root in ``tmp_path`` with the committed collapse report and fits table where
    the manuscript stage reads them, and the lab's params.yaml."""
    (tmp_path / "reports" / "stages").mkdir(parents=True)
    (tmp_path / "data" / "collapse").mkdir(parents=True)
    shutil.copy(ROOT / "reports" / "stages" / "collapse.json", tmp_path / "reports" / "stages")
    shutil.copy(ROOT / "reports" / "tables" / "fits.csv", tmp_path / "data" / "collapse")
    shutil.copy(LAB_PARAMS, tmp_path / "params.yaml")
    return tmp_path


def test_each_collapse_macro_prints_exactly_its_own_key(tmp_path: Path) -> None:
    """On the committed collapse report and fits table, every spread, exponent, error, pull and
    fit the text quotes names its key in values.tex, and prints that key's value at its
    precision (not merely some value that rounds alike); a macro off its key is reported."""
    root = _built(tmp_path)
    collapse = json.loads((root / "reports" / "stages" / "collapse.json").read_text())
    fits = pd.read_csv(root / "data" / "collapse" / "fits.csv")
    macros = collapse_values(collapse, fits) | exponent_values(collapse)
    keyed = {name for name, text in macros.items() if isinstance(text, Quoted)}
    assert {"WidthExponent", "ShapeExponentErr", "DensityExponentPull", "EqThreeB"} <= keyed
    path = tmp_path / "values.tex"
    write_values(macros, path, {})
    assert macros_off_their_sources(path.read_text(), root) == []
    macros["WidthExponent"] = Quoted("0.00", macros["WidthExponent"].key)
    macros["NFitGroups"] = Quoted("99", macros["NFitGroups"].key)
    write_values(macros, path, {})
    width = f"{collapse['exponents']['width']['value']:.2f}"
    fitted = fits["eq3_b_kg_m"].notna().sum()
    assert macros_off_their_sources(path.read_text(), root) == [
        "NFitGroups: printed '99', its key table data/collapse/fits.csv column group count "
        f"where eq3_b_kg_m.notna() times 1, general format holds '{fitted}'",
        "WidthExponent: printed '0.00', its key collapse.json exponents.width.value times 1, "
        f"2 decimals holds '{width}'",
    ]


def test_a_macro_that_names_no_source_stops_the_build(tmp_path: Path) -> None:
    """Every macro says where it comes from: a bare text, which names no key, is refused."""
    with pytest.raises(ManuscriptError, match="macro NRuns: '140' names no key"):
        write_values({"NRuns": "140"}, tmp_path / "values.tex", {})


def test_a_clause_may_hold_only_the_numbers_it_quotes(tmp_path: Path) -> None:
    """A clause's digits must all be values of the keys it quotes (or pieces of its own form);
    a number typed into it, or a quoted value it does not print, is reported."""
    root = _built(tmp_path)
    collapse = json.loads((root / "reports" / "stages" / "collapse.json").read_text())
    half = Key("collapse", "density_stops.t_stop_plateau.spread_rho_half", 100.0, 1)
    shown = f"{100 * half.lookup(collapse):.1f}"
    path = tmp_path / "values.tex"
    for text, wrong in (
        (f"at {shown}\\,\\% on $\\rho_g^{{1/2}}$", []),
        (f"at {shown}\\,\\% in 3 of them", ["holds a number that no key it names gives"]),
        ("at most", ["whose value is not in"]),
    ):
        write_values({"Verdict": Clause(text, quotes=(half,), fixed=("^{1/2}",))}, path, {})
        found = macros_off_their_sources(path.read_text(), root)
        assert len(found) == len(wrong) and all(w in f for w, f in zip(wrong, found, strict=True))


def test_report_keys_gather_and_reduce_the_items_of_a_mapping() -> None:
    """A ``*`` in a report key's path gathers a mapping's items: counted (those passing a test),
    the largest absolute value, the name of the least; a name holding dots is one name."""
    report = {
        "pulls": {"a": 0.5, "b": -2.5, "c": 1.0, "d": None},
        "groups": {"sand_s0_w3.8": {"cover": 0.97}, "sand_s1_w3": {"cover": 0.9}},
    }
    assert Key("r", "pulls.*", reduce="count").lookup(report) == 3
    assert Key("r", "pulls.*", reduce="count", absolute=True, only=("<=", 2.0)).lookup(report) == 2
    assert Key("r", "pulls.*", reduce="max", absolute=True).lookup(report) == 2.5
    assert Key("r", "groups.*.cover", reduce="argmin").lookup(report) == "sand_s1_w3"
    assert Key("r", "groups.sand_s0_w3.8.cover").lookup(report) == 0.97
    assert (
        Key("r", "groups.*", reduce="count", names=True, only=("!=", "sand_s1_w3")).lookup(report)
        == 1
    )
    with pytest.raises(ValueError, match="no reduction 'median'"):
        TableKey("data/raw/runs.csv", "slope", "median")
