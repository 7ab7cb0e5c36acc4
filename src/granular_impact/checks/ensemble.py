"""Ensembles of replayed campaigns: the spread of every headline number, and what the analysis
can tell apart.

Each campaign of an ensemble is the paper's design with another master seed, on one of the
beds of ``virtual/params.yaml`` (the default bed, whose scalings are the hypotheses, or one
that breaks a scaling), replayed through the unchanged analysis (``checks.replay``). Over the
default bed's campaigns the standard deviation of a number is its error; over an alternative
bed's, the recovered exponent shows whether the analysis, blind to the bed, rejects the wrong
scaling and finds the right one.
"""

from __future__ import annotations

import json
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.collapse import CONSISTENT_SIGMA, REJECT_SIGMA
from granular_impact.analysis.config import HYPOTHESES, CollapseConfig
from granular_impact.checks.config import CheckParams
from granular_impact.checks.replay import (
    Analysis,
    Replay,
    TrackerError,
    replay_campaign,
    with_seed_and_bed,
)
from granular_impact.checks.validation import FROM_CM, drag_errors, read_input
from granular_impact.experiment.campaign import plan, runs_table
from granular_impact.experiment.config import Experiment
from granular_impact.experiment.synthesis import force_law, model_table
from granular_impact.geometry import Intruder
from granular_impact.io.outputs import write_csv, write_metrics, write_text
from granular_impact.io.runs import group_label
from granular_impact.workers import map_runs

#: Which exponent of a bed each family's test recovers.
BED_EXPONENT = {"width": "width_exponent", "shape": "shape_exponent", "density": "density_exponent"}


#: What ``headline`` reads of a tip table.
HEADLINE_TIP_COLUMNS = ("slope", "h_tip_kg_m")


def headline(metrics: dict, tips: pd.DataFrame) -> dict:
    """A campaign's headline numbers, flat, from its collapse metrics and tip table: the exponent
    tests, the collapse spreads, the tip terms, the t_stop plateaus and trends, the eq. 4 flags."""
    m = metrics
    row: dict = {}
    for family, test in m["exponents"].items():
        row |= {f"{family}_exponent": test["value"], f"{family}_exponent_err": test["err"]}
        row[f"{family}_pull"] = test["pull"]
        row[f"{family}_verdict"] = test["verdict"]
    shape, stops = m["shape_1_plus_s2"], m["density_stops"]
    row |= {
        "width_spread_w2": m["width_w2"]["spread_scaled"],
        "width_spread_unscaled": m["width_w2"]["spread_unscaled"],
        "density_spread_rho": m["density_rho"]["spread_scaled"],
        "shape_h_spread_1_plus_s2": shape["h_spread_1_plus_s2"],
        "shape_h_spread_with_tip": shape["h_spread_with_tip"],
        "shape_spread_1_plus_s2": shape["spread_1_plus_s2"],
        "shape_spread_1_plus_s2_volume": shape["spread_1_plus_s2_volume"],
        "shape_spread_with_tip_volume": shape["spread_with_tip_volume"],
        "z_stop_spread_rho": stops["z_stop"]["spread_rho"],
        "t_stop_spread_rho_half": stops["t_stop_plateau"]["spread_rho_half"],
        "t_stop_spread_rho": stops["t_stop_plateau"]["spread_rho"],
    }
    for tip in tips.itertuples():
        if tip.h_tip_kg_m != 0.0:
            row[f"tip_s{tip.slope:g}_kg_m"] = tip.h_tip_kg_m
    for group, fit in m["fits"].items():
        row[f"t_stop_plateau_{group}_s"] = fit["t_stop_plateau_s"]
        row[f"t_stop_trend_{group}_s_per_decade"] = fit["t_stop_trend_s_per_decade"]
    row["eq4_unconstrained"] = int(
        sum(bool(f.get("eq4_unconstrained")) for f in m["fits"].values())
    )
    return row


def truth_errors(replay: Replay, params: Experiment) -> dict:
    """The drag curves against the bed's true int h dz (from ``FROM_CM``), as the validation
    stage scores the video chain's: each group's largest and median relative error, and the
    fraction of the banded depths, over every group, where the truth lies within the 2-sigma
    band."""
    out, inside, banded = {}, 0.0, 0
    for (target, slope, width), curve in replay.curves.items():
        intruder = Intruder(slope, width, params.intruder.mass_kg)
        model = model_table(force_law(params, intruder, target), params.physics.container_depth_cm)
        errors = drag_errors(curve, model, FROM_CM)
        label = group_label(target, slope, width)
        out[f"drag_max_rel_error_{label}"] = errors["max_rel_error"]
        out[f"drag_median_rel_error_{label}"] = errors["median_rel_error"]
        if errors["banded_points"]:
            inside += errors["coverage_2_sigma"] * errors["banded_points"]
            banded += errors["banded_points"]
    return out | {"coverage_2_sigma": inside / banded if banded else float("nan")}


def campaign_row(
    job: tuple[str, int], params: Experiment, error: TrackerError, analysis: Analysis
) -> dict:
    """The headline numbers of one campaign (bed, seed) of the ensemble."""
    bed, seed = job
    campaign = with_seed_and_bed(params, seed, bed)
    replay = replay_campaign(campaign, error, analysis)
    return {
        "bed": bed,
        "seed": seed,
        **headline(replay.metrics, replay.tips),
        **curve_ends(replay),
        **truth_errors(replay, campaign),
    }


def curve_ends(replay: Replay) -> dict:
    """Where each group's drag curve ends: its depth (cm) and its K_p there."""
    out = {}
    for (target, slope, width), curve in replay.curves.items():
        label = group_label(target, slope, width)
        out[f"z_end_{label}_cm"] = float(curve["z_cm"].iloc[-1])
        out[f"kp_end_{label}"] = float(curve["kp"].iloc[-1])
    return out


def jobs(beds: dict[str, int], first_seed: int) -> list[tuple[str, int]]:
    """(bed, seed) of every campaign: ``beds`` maps a bed to its number of campaigns; the seeds
    follow ``first_seed`` and differ between beds, so no two campaigns share their drops."""
    out, seed = [], first_seed
    for bed, count in beds.items():
        out += [(bed, seed + i) for i in range(count)]
        seed += count
    return out


def bed_verdicts(table: pd.DataFrame, params: Experiment) -> pd.DataFrame:
    """Per bed and family: the bed's true exponent, the hypothesis, the recovered exponent's
    ensemble mean and standard deviation, its mean formal error, and the fractions of campaigns
    in which the hypothesis is rejected (|pull| > REJECT_SIGMA) or consistent."""
    rows = []
    for bed, campaigns in table.groupby("bed", sort=False):
        for family, hypothesis in HYPOTHESES.items():
            value = campaigns[f"{family}_exponent"].to_numpy(dtype=float)
            pull = np.abs(campaigns[f"{family}_pull"].to_numpy(dtype=float))
            rows.append(
                {
                    "bed": bed,
                    "family": family,
                    "true_exponent": getattr(params.beds[bed], BED_EXPONENT[family]),
                    "hypothesis": hypothesis,
                    "campaigns": len(campaigns),
                    "exponent_mean": _finite_mean(value),
                    "exponent_std": _finite_std(value),
                    "formal_err_mean": _finite_mean(
                        campaigns[f"{family}_exponent_err"].to_numpy(dtype=float)
                    ),
                    "rejected_fraction": float(np.mean(pull > REJECT_SIGMA)),
                    "consistent_fraction": float(np.mean(pull <= CONSISTENT_SIGMA)),
                }
            )
    return pd.DataFrame(rows)


def _finite_mean(values: np.ndarray) -> float:
    """Mean of the finite values; NaN without one (and no warning: a warning's text, which
    names this file's path, would make the executed notebook depend on the clone's folder)."""
    finite = values[np.isfinite(values)]
    return float(finite.mean()) if finite.size else float("nan")


def _finite_std(values: np.ndarray) -> float:
    """Sample standard deviation of the finite values; NaN with fewer than two."""
    finite = values[np.isfinite(values)]
    return float(finite.std(ddof=1)) if finite.size > 1 else float("nan")


def power(verdicts: pd.DataFrame, reference_bed: str, drops_per_intruder: int) -> dict:
    """What the design tells apart, per family, from the reference bed's ensemble: the exponent
    differences that lie 2 and 3 ensemble standard deviations from the recovered one, and the
    drops per intruder that would put each alternative bed's difference at 3 sigma (the error
    taken to fall as one over the square root of the drops)."""
    out = {}
    reference = verdicts[verdicts["bed"] == reference_bed].set_index("family")
    for family in HYPOTHESES:
        sigma = float(reference.loc[family, "exponent_std"])
        entry = {
            "sigma": sigma,
            "formal_err_mean": float(reference.loc[family, "formal_err_mean"]),
            "difference_2_sigma": 2.0 * sigma,
            "difference_3_sigma": 3.0 * sigma,
            "alternatives": {},
        }
        others = verdicts[
            (verdicts["family"] == family) & (verdicts["true_exponent"] != verdicts["hypothesis"])
        ]
        for alt in others.itertuples():
            difference = abs(alt.true_exponent - alt.hypothesis)
            entry["alternatives"][alt.bed] = {
                "difference": difference,
                "drops_per_intruder_3_sigma": drops_per_intruder * (3.0 * sigma / difference) ** 2,
            }
        out[family] = entry
    return out


def run_ensemble(
    params: Experiment,
    beds: dict[str, int],
    first_seed: int,
    error: TrackerError,
    analysis: Analysis,
    workers: int,
) -> pd.DataFrame:
    """Every campaign of the ensemble, one row each, spread over ``workers`` processes."""
    work = partial(campaign_row, params=params, error=error, analysis=analysis)
    return pd.DataFrame(map_runs(work, jobs(beds, first_seed), workers=workers, desc="ensemble"))


def drops_per_intruder(runs: pd.DataFrame, collapse: CollapseConfig) -> int:
    """The fewest drops of an intruder of the width family: the design's drops per intruder."""
    widths = runs[
        (runs["target"] == collapse.width_target) & (runs["slope"] == collapse.width_slope)
    ]
    return int(widths.groupby("width_cm").size().min()) if len(widths) else 0


#: A campaign whose number lies beyond this many median absolute deviations of the ensemble's
#: median is outlying: one such campaign can make the standard deviation, the error quoted, many
#: times the bulk's. For a normal number that is 3.4 standard deviations, passed by a campaign
#: with a chance of 0.08 %.
OUTLIER_MADS = 5.0


def ensemble_stats(values: np.ndarray) -> dict:
    """One headline number over the reference bed's campaigns (NaN left out): mean, standard
    deviation, median, the count of outlying campaigns (``OUTLIER_MADS``) and the standard
    deviation without them (``std_bulk``)."""
    values = values[np.isfinite(values)]
    median = float(np.median(values))
    mad = float(np.median(np.abs(values - median)))
    bulk = np.abs(values - median) <= OUTLIER_MADS * mad
    return {
        "mean": float(np.mean(values)),
        "std": float(np.std(values, ddof=1)),
        "median": median,
        "outliers": int(values.size - bulk.sum()),
        "std_bulk": float(np.std(values[bulk], ddof=1)) if bulk.sum() >= 2 else float("nan"),
    }


def committed_pulls(table: pd.DataFrame, reference_bed: str, committed: dict) -> dict:
    """How far each headline number of the committed campaign (its collapse metrics, flattened
    as ``headline`` does) lies from its ensemble mean, in ensemble standard deviations."""
    reference = table[table["bed"] == reference_bed]
    out = {}
    for key, value in committed.items():
        if key not in reference or not isinstance(value, (int, float)) or isinstance(value, bool):
            continue
        values = reference[key].to_numpy(dtype=float)
        std = _finite_std(values)
        if np.isfinite(value) and std > 0.0:
            out[key] = (value - _finite_mean(values)) / std
    return out


#: Significant digits of the ensemble's files: sums over thousands of runs must not change them
#: from machine to machine in the last bit.
DIGITS = 6


#: What the table calls each family's exponent, with the hypothesis' value.
FAMILY_TEX = {
    "width": ("width", "b", "h \\propto w^b"),
    "shape": ("cone slope", "q", "h \\propto 1/(1+s^q)"),
    "density": ("grain density", "a", "h \\propto \\rho_g^a"),
}


#: The quantity each family's exponent raises (the shape family's sits in 1/(1 + s^q)).
FAMILY_BASE = {"width": "w", "shape": "s", "density": "\\rho_g"}


def bed_law_tex(family: str, exponent: float) -> str:
    """How the table names a bed that breaks ``family``'s scaling: its law, in math."""
    base = FAMILY_BASE[family]
    power = base if exponent == 1.0 else f"{base}^{{{exponent:g}}}"
    return f"$1/(1+{power})$" if family == "shape" else f"${power}$"


def beds_table_tex(verdicts: pd.DataFrame, reference: str) -> str:
    """The manuscript's table of what the analysis tells apart: per family, the reference bed
    and each bed that breaks that family's scaling, with the recovered exponent (ensemble mean
    and standard deviation) and how often the hypothesis is rejected or consistent."""
    lines = [
        r"\begin{tabular}{@{}llcccc@{}}",
        r"\toprule",
        r"Family & Bed & True & Recovered & Rejected & Consistent \\",
        r"\midrule",
    ]
    for family, (name, symbol, law) in FAMILY_TEX.items():
        rows = verdicts[verdicts["family"] == family]
        shown = rows[(rows["bed"] == reference) | (rows["true_exponent"] != rows["hypothesis"])]
        hypothesis = float(rows["hypothesis"].iloc[0])
        for i, row in enumerate(shown.itertuples()):
            label = f"{name}, ${law}$ (${symbol}={hypothesis:g}$)" if i == 0 else ""
            bed = "default" if row.bed == reference else bed_law_tex(family, row.true_exponent)
            recovered = (
                f"${row.exponent_mean:.2f}\\pm{row.exponent_std:.2f}$"
                if np.isfinite(row.exponent_mean) and np.isfinite(row.exponent_std)
                else "--"  # no campaign of the ensemble determined it
            )
            lines.append(
                f"{label} & {bed} & {row.true_exponent:g} & {recovered} & "
                f"{100 * row.rejected_fraction:.0f}\\,\\% & "
                f"{100 * row.consistent_fraction:.0f}\\,\\% \\\\"
            )
    lines += [r"\bottomrule", r"\end{tabular}", ""]
    return "\n".join(lines)


def ensemble_report(
    params: CheckParams,
    analysis: Analysis,
    committed: tuple[Path, Path, Path],
    table_path: Path,
    beds_path: Path,
    report_path: Path,
    tex_path: Path,
) -> dict:
    """Run the selected campaign's ensemble and write its table, the beds' verdicts, the
    report (ensemble means and errors, the power, the committed campaign's pulls) and the
    manuscript's table of the beds (``tex_path``).

    ``committed`` is the lab pipeline's collapse metrics, tip table and the validation report of
    the committed campaign, whose numbers are placed in the reference bed's ensemble.
    """
    beds = params.ensemble_beds()
    error = TrackerError(params.ensemble.tracker_noise_px, params.ensemble.tracker_offset_px)
    table = run_ensemble(
        params, beds, params.ensemble.first_seed, error, analysis, params.ensemble.workers
    )
    verdicts = bed_verdicts(table, params)
    reference = next(iter(beds))
    design = drops_per_intruder(runs_table(plan(params), params), analysis.collapse)
    collapse_path, tip_path, validation_path = committed
    tips = read_input(Path(tip_path), HEADLINE_TIP_COLUMNS, "tip table")
    numbers = headline(json.loads(Path(collapse_path).read_text()), tips)
    validation = json.loads(Path(validation_path).read_text())
    numbers["coverage_2_sigma"] = validation["drag_coverage_2_sigma_all_groups"]
    for group, errors in validation["drag"].items():
        numbers[f"drag_max_rel_error_{group}"] = errors["max_rel_error"]
        numbers[f"drag_median_rel_error_{group}"] = errors["median_rel_error"]
    ref = table[table["bed"] == reference].drop(columns=["bed", "seed"])
    numeric = ref.select_dtypes("number")
    report = {
        "campaign": params.synthesize.campaign,
        "campaigns": {bed: int(n) for bed, n in beds.items()},
        "reference_bed": reference,
        "drops_per_intruder": design,
        "tracker_error_px": {"noise": error.noise_px, "offset": error.offset_px},
        "power": power(verdicts, reference, design),
        "verdicts": {
            f"{row.bed}/{row.family}": {
                k: v for k, v in row._asdict().items() if k not in ("Index", "bed", "family")
            }
            for row in verdicts.itertuples()
        },
        "outlier_mads": OUTLIER_MADS,
        "headline": {
            key: ensemble_stats(col.to_numpy(dtype=float))
            for key, col in numeric.items()
            if np.isfinite(col).sum() >= 2
        },
        "committed_pulls": committed_pulls(table, reference, numbers),
    }
    write_csv(table, table_path, float_format=f"%.{DIGITS}g")
    write_csv(verdicts, beds_path, float_format=f"%.{DIGITS}g")
    write_metrics(report, report_path, significant_digits=DIGITS)
    write_text(beds_table_tex(verdicts, reference), tex_path)
    return report
