"""``values.tex``: every number the text quotes, as macros (``\\NRuns`` ...), computed from the
stage outputs and the stages' reports, so no number is typed by hand; and
``metrics/summary.json``, the few headline numbers among them (the DVC metric).

The analysis' numbers come from runs.csv, the stage outputs and ``reports/stages/collapse.json``
in both modes. The virtual experiment's settings and checks (``reports/stages/``
``virtual_experiment.json``, ``validation.json``, ``numerics.json``, ``stability.json``) are
added where the virtual experiment's stages wrote them (a lab's build has none), and values.tex
then sets ``\\virtualtrue``, which puts in the text the sentences that quote them and the
validation appendix. Other switches (``text_switches``) choose between sentences whose claim
depends on the data, such as whether a fit determines its constants.

A macro that prints one number of a report is a ``Quoted`` text carrying its ``Key`` (report,
dotted path, factor, decimals), and values.tex names that key in a comment above the macro, so
that a reader, and the tests, can trace the number to exactly its source.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.config import CollapseConfig, DragConfig, SmoothingConfig
from granular_impact.io.outputs import atomic_path
from granular_impact.io.runs import group_label, read_runs
from granular_impact.io.tables import read_table
from granular_impact.manuscript.build import ManuscriptError

#: The virtual experiment's reports (reports/stages/<name>.json): all present in virtual mode,
#: none in lab mode.
VIRTUAL_METRICS = ("virtual_experiment", "validation", "numerics", "stability", "ensemble")


@dataclass(frozen=True)
class QuotedParams:
    """The sections of the lab's params.yaml whose values the text quotes."""

    smoothing: SmoothingConfig
    drag: DragConfig
    collapse: CollapseConfig


#: metrics/summary.json, the headline numbers the conclusions quote (unit in the key): report,
#: dotted path in it, factor to the key's unit. The virtual experiment's are left out in lab mode.
HEADLINES: dict[str, tuple[str, str, float]] = {
    "width_exponent": ("collapse", "exponents.width.value", 1.0),
    "shape_exponent": ("collapse", "exponents.shape.value", 1.0),
    "density_exponent": ("collapse", "exponents.density.value", 1.0),
    "shape_h_spread_unscaled_pct": ("collapse", "shape_1_plus_s2.h_spread_unscaled", 100.0),
    "shape_h_spread_1_plus_s2_pct": ("collapse", "shape_1_plus_s2.h_spread_1_plus_s2", 100.0),
    "shape_h_spread_with_tip_pct": ("collapse", "shape_1_plus_s2.h_spread_with_tip", 100.0),
    "width_spread_unscaled_pct": ("collapse", "width_w2.spread_unscaled", 100.0),
    "width_spread_w2_pct": ("collapse", "width_w2.spread_scaled", 100.0),
    "density_spread_unscaled_pct": ("collapse", "density_rho.spread_unscaled", 100.0),
    "density_spread_rho_pct": ("collapse", "density_rho.spread_scaled", 100.0),
    "z_stop_spread_rho_pct": ("collapse", "density_stops.z_stop.spread_rho", 100.0),
    "t_stop_spread_rho_half_pct": (
        "collapse",
        "density_stops.t_stop_plateau.spread_rho_half",
        100.0,
    ),
    "t_stop_spread_rho_pct": ("collapse", "density_stops.t_stop_plateau.spread_rho", 100.0),
    "tip_error_max_pct": ("validation", "tip.max_abs_rel_error", 100.0),
    "track_rms_median_px": ("validation", "tracking.rms_px_median", 1.0),
    "track_frames_kept_pct": ("validation", "tracking.frames_kept_fraction", 100.0),
    "contact_error_rms_px": ("validation", "contact.error_px_rms", 1.0),
    "t_stop_within_1_frame_pct": ("validation", "stops.t_stop_within_1_frame", 100.0),
    "z_stop_max_error_mm": ("validation", "stops.z_stop_max_abs_error_cm", 10.0),
    "v_i_max_error_pct": ("validation", "stops.v_i_max_abs_error_rel", 100.0),
    "drag_coverage_2_sigma_pct": ("validation", "drag_coverage_2_sigma_all_groups", 100.0),
    "integrator_error_nm": ("numerics", "work_precision.full_model.default.error", 1e9),
}

#: What the values read of each table (besides ``run`` of runs.csv), which must be there: the
#: tables are read with ``io.tables.read_table``, run ids and targets as the text typed.
RUN_COLUMNS = (
    "series",
    "target",
    "slope",
    "width_cm",
    "mass_kg",
    "grain_density_g_cm3",
    "grain_diameter_mm",
    "release_height_cm",
    "frame_rate_hz",
    "cm_per_px",
    "shutter_s",
)
SUMMARY_COLUMNS = ("run", "K_i_J", "t_stop_s", "stopped")
FIT_COLUMNS = ("group", "eq3_b_kg_m", "eq4_at_bound", "eq4_unconstrained")
TIP_COLUMNS = ("slope", "h_plateau_kg_m", "h_tip_kg_m", "h_tip_err_kg_m")
DRAG_COLUMNS = (
    "group",
    "pairs_used",
    "pairs_dropped_ill_conditioned",
    "band_widening",
    "z_max_cm",
    "kp_end",
    "ends_at",
)


def _table(path: Path, columns: tuple[str, ...], what: str) -> pd.DataFrame:
    """A stage's table with ``columns``; a missing or unreadable one stops the build."""
    return read_table(path, columns, ManuscriptError, what)


def _number(value: float | None, digits: int | None) -> str:
    """``value`` with ``digits`` decimals (None: Python's general format, ``:g``); NaN or null
    (nothing measured) prints as a dash."""
    if value is None or not np.isfinite(value):
        return "--"
    return f"{value:g}" if digits is None else f"{value:.{digits}f}"


def _percent(fraction: float | None, digits: int = 0) -> str:
    return _number(None if fraction is None else 100.0 * fraction, digits)


def percent_short_of_one(fraction: float, digits: int) -> str:
    """``fraction`` in per cent with at least ``digits`` decimals, and as many more as it takes
    not to print a fraction short of one as 100 (a few frames lost of millions are not none)."""
    text = _percent(fraction, digits)
    while fraction < 1.0 and text.startswith("100") and digits < 6:
        digits += 1
        text = _percent(fraction, digits)
    return text


def _list(values: list[float]) -> str:
    return ", ".join(f"{v:g}" for v in values)


@dataclass(frozen=True)
class Key:
    """The metric key a macro prints: report ``reports/stages/<report>.json``, dotted ``path``
    in it (a list's items by index), printed times ``factor`` with ``digits`` decimals (None:
    Python's general format, ``:g``)."""

    report: str
    path: str
    factor: float = 1.0
    digits: int | None = 0

    def lookup(self, data: dict) -> float | None:
        """The key's value in the report ``data`` (None where nothing was measured)."""
        for part in self.path.split("."):
            data = data[int(part)] if isinstance(data, list) else data[part]
        return data

    def describe(self) -> str:
        """The key as values.tex names it above its macro."""
        form = "general format" if self.digits is None else f"{self.digits} decimals"
        return f"{self.report}.json {self.path} times {self.factor:g}, {form}"


class Quoted(str):
    """A macro's text that prints one metric key's value (``key``)."""

    key: Key

    def __new__(cls, text: str, key: Key) -> Quoted:
        quoted = super().__new__(cls, text)
        quoted.key = key
        return quoted


def _quote(
    data: dict, report: str, path: str, factor: float = 1.0, digits: int | None = 0
) -> Quoted:
    """The value of ``path`` in the report ``data`` (named ``report``) as its macro prints it."""
    key = Key(report, path, factor, digits)
    value = key.lookup(data)
    return Quoted(_number(None if value is None else factor * value, digits), key)


def campaign_values(runs: pd.DataFrame, summary: pd.DataFrame, config) -> dict[str, str]:
    """What was dropped, into what and how it was filmed (runs.csv), and the analysis settings."""
    both = runs.merge(summary, on="run")
    return {
        "NRuns": str(len(runs)),
        "NIntruders": str(runs.groupby(["slope", "width_cm"]).ngroups),
        "NHeights": str(runs["release_height_cm"].nunique()),
        "NRepeats": str(
            int(runs["series"].str.split("+").apply(lambda s: "repeatability" in s).sum())
        ),
        "SlopeList": _list(sorted(runs["slope"].unique())),
        "WidthList": _list(sorted(runs["width_cm"].unique())),
        "HeightMin": f"{runs['release_height_cm'].min():g}",
        "HeightMax": f"{runs['release_height_cm'].max():g}",
        "KiMin": _number(both["K_i_J"].min(), 2),
        "KiMax": _number(both["K_i_J"].max(), 1),
        "MassG": f"{1000 * runs['mass_kg'].iloc[0]:g}",
        "FrameRate": f"{runs['frame_rate_hz'].iloc[0]:,.0f}".replace(",", "\\,"),
        "CmPerPx": f"{runs['cm_per_px'].iloc[0]:g}",
        "ShutterUs": f"{1e6 * runs['shutter_s'].iloc[0]:g}",
        "FrameUs": _number(1e6 / runs["frame_rate_hz"].iloc[0], 1),
        "SmoothingPct": f"{100 * config.smoothing.width_fraction:g}",
        "StopFitMs": f"{1000 * config.smoothing.stop_fit_s:g}",
        "MaxGapFrames": str(config.smoothing.max_gap_frames),
        "KpCutoff": f"{config.drag.kp_cutoff:g}",
        "MinRelativeDkPct": f"{100 * config.drag.min_relative_dk:g}",
        "TaperCm": f"{config.drag.taper_cm:g}",
        "MinRuns": str(config.drag.min_runs),
        "MaxBandPct": f"{100 * config.drag.max_band_fraction:g}",
        "HSmoothingCm": f"{config.drag.h_smoothing_cm:g}",
        "DzCm": f"{config.drag.dz_cm:g}",
        "PlateauEnergy": f"{config.collapse.plateau_energy_j:g}",
        "MinEnergyRatio": f"{config.collapse.min_energy_ratio:g}",
    }


def deep_repeats(runs: pd.DataFrame) -> pd.Series:
    """The most drops from one height of each intruder dropped into a target from a ladder of
    heights (the repeats of its highest drops), indexed by target, slope and width; the
    repeatability series and single drops from one height are no ladder."""
    repeatability = runs["series"].str.split("+").apply(lambda s: "repeatability" in s)
    intruder = ["target", "slope", "width_cm"]
    per_height = runs[~repeatability].groupby([*intruder, "release_height_cm"]).size()
    ladders = per_height.groupby(level=intruder)
    return ladders.max()[ladders.size() > 1]


def deep_repeat_values(runs: pd.DataFrame) -> dict[str, str]:
    """How often the intruders are dropped from their highest heights: the fewest repeats, and
    the intruders dropped more often than that (in words, as the text lists them)."""
    repeats = deep_repeats(runs)
    if repeats.empty:
        return {"NDeepRepeats": "0", "DeepRepeatsMoreClause": ""}
    fewest = int(repeats.min())
    more = [
        f"the $s={slope:g}$, $w={width:g}$~cm intruder in {target} {n} times"
        for (target, slope, width), n in repeats[repeats > fewest].items()
    ]
    return {
        "NDeepRepeats": str(fewest),
        "DeepRepeatsMoreClause": "".join(f", {m}" for m in more),
    }


def target_values(runs: pd.DataFrame) -> dict[str, str]:
    """Grain density (g/cm^3) and diameter (mm) of each target of runs.csv, e.g. ``\\RhoSand``."""
    out = {}
    for name, target in runs.groupby("target"):
        label = str(name).capitalize()
        out[f"Rho{label}"] = f"{target['grain_density_g_cm3'].iloc[0]:g}"
        out[f"Grain{label}Mm"] = f"{target['grain_diameter_mm'].iloc[0]:g}"
    return out


def no_pair_sentence(drag_summary: pd.DataFrame) -> str:
    """The sentence on the groups in which no pair was possible, led by a space; none when every
    group had pairs."""
    groups = drag_summary.loc[drag_summary["pairs_used"] == 0, "group"]
    if groups.empty:
        return ""
    names = ", ".join(g.replace("_", " ") for g in groups)
    which = "group" if len(groups) == 1 else "groups"
    return (
        f" In {len(groups)} {which} ({names}) no pair was possible: no two runs differ enough "
        "in impact energy, so $K_p$ is undefined there, and the paper reports no drag curve for "
        f"{'it' if len(groups) == 1 else 'them'}."
    )


def drag_values(drag_summary: pd.DataFrame) -> dict[str, str]:
    """How many groups had pairs, how many pairs were used and dropped, and the range of the
    factor that widened the groups' pointwise bands to whole-curve ones (groups with a band)."""
    used = drag_summary[drag_summary["pairs_used"] > 0]
    widened = used["band_widening"][used["band_widening"] > 1.0]
    return {
        "BandWideningMin": _number(widened.min() if len(widened) else None, 2),
        "BandWideningMax": _number(widened.max() if len(widened) else None, 2),
        "NDragGroups": str(len(used)),
        "PairsUsed": str(int(used["pairs_used"].sum())),
        "PairsDropped": str(int(used["pairs_dropped_ill_conditioned"].sum())),
        "NoPairGroups": str(int((drag_summary["pairs_used"] == 0).sum())),
        "NoPairSentence": no_pair_sentence(drag_summary),
    }


#: Why a drag curve ended (the drag stage's ``ends_at``), as the text says it.
END_REASONS = {
    "K_p at": "the $K_p$ cutoff",
    "fewer than": "too few runs left",
    "band above": "its band reaching its value",
}


def curve_end_values(drag_summary: pd.DataFrame, config) -> dict[str, str]:
    """Where the flat cylinder's drag curve in the shape family's target ends: depth, K_p there
    and why (the drag stage's summary)."""
    label = group_label(config.collapse.shape_target, 0.0, config.collapse.shape_width_cm)
    rows = drag_summary.set_index("group")
    if label not in rows.index or not np.isfinite(rows.loc[label, "z_max_cm"]):
        return {
            "ZEndFlatCm": "--",
            "KpEndFlat": "--",
            "EndReasonFlat": "no curve",
            "KpEndFlatClause": "without a curve",
        }
    row = rows.loc[label]
    reason = str(row["ends_at"])
    words = next((v for k, v in END_REASONS.items() if reason.startswith(k)), reason)
    cutoff = f"{config.drag.kp_cutoff:g}"
    return {
        "ZEndFlatCm": _number(row["z_max_cm"], 1),
        "KpEndFlat": _number(row["kp_end"], 3),
        "EndReasonFlat": words,
        "KpEndFlatClause": (
            f"at the reference's cutoff {cutoff}"
            if reason.startswith("K_p at")
            else f"short of the reference's cutoff {cutoff}: beyond the stops of the "
            "second-highest drops only runs of one energy remain, and the regression has "
            "nothing to separate $K_p$ from the static term with"
        ),
    }


def spread_change(stops: dict, scaled: str) -> str:
    """What a scaling of the stopping data does to the targets' spread, in words, ending where
    the text quotes the two spreads ("... from X to Y")."""
    if stops[scaled] < stops["spread_unscaled"]:
        return "brings the two targets closer, the spread falling"
    return "does not bring the two targets closer, the spread rising"


def spread_verb(before: float, after: float, falls: str = "falls", rises: str = "rises") -> str:
    """Which way a collapse's spread went from ``before`` to ``after``, as the text's verb."""
    return falls if after < before else rises


def stop_scaling_verdict(plateau: dict) -> str:
    """Which of rho_g^(1/2) t_stop and rho_g t_stop collapses the targets' plateaus better, in
    words, with both spreads."""
    half, full = plateau["spread_rho_half"], plateau["spread_rho"]
    by_half = f"the reference's $\\rho_g^{{1/2}}\\tstop$ ({_percent(half)}\\,\\%)"
    by_rho = f"$\\rho_g\\tstop$ ({_percent(full)}\\,\\%)"
    better, worse = (by_half, by_rho) if half < full else (by_rho, by_half)
    return f"collapse better under {better} than under {worse}"


def collapse_values(collapse: dict, fits: pd.DataFrame) -> dict[str, str]:
    """Collapse spreads of the recovered curves, and the fits of eqs. 3 and 4."""
    direct = {
        "ShapeHSpreadRaw": "shape_1_plus_s2.h_spread_unscaled",
        "ShapeHSpreadScaled": "shape_1_plus_s2.h_spread_1_plus_s2",
        "ShapeHSpreadTip": "shape_1_plus_s2.h_spread_with_tip",
        "WidthSpreadRaw": "width_w2.spread_unscaled",
        "WidthSpreadScaled": "width_w2.spread_scaled",
        "DensitySpreadRaw": "density_rho.spread_unscaled",
        "DensitySpreadScaled": "density_rho.spread_scaled",
        "ZstopSpreadRaw": "density_stops.z_stop.spread_unscaled",
        "ZstopSpreadRho": "density_stops.z_stop.spread_rho",
        "TstopSpreadRaw": "density_stops.t_stop_plateau.spread_unscaled",
        "TstopSpreadRhoHalf": "density_stops.t_stop_plateau.spread_rho_half",
        "TstopSpreadRho": "density_stops.t_stop_plateau.spread_rho",
        "ShapeSpreadScaled": "shape_1_plus_s2.spread_1_plus_s2",
        "ShapeVolumeSpreadScaled": "shape_1_plus_s2.spread_1_plus_s2_volume",
        "ShapeVolumeSpreadTip": "shape_1_plus_s2.spread_with_tip_volume",
    }
    shape, width, rho = collapse["shape_1_plus_s2"], collapse["width_w2"], collapse["density_rho"]
    stops = collapse["density_stops"]
    out: dict[str, str] = {
        name: _quote(collapse, "collapse", path, 100.0) for name, path in direct.items()
    }
    out |= {
        "LongestTipCm": _quote(collapse, "collapse", "shape_1_plus_s2.range_cm.0", 1.0, 1),
        "TstopRhoHalfEffect": spread_change(stops["t_stop_plateau"], "spread_rho_half"),
        "ZstopRhoEffect": spread_change(stops["z_stop"], "spread_rho"),
        "ShapeHSpreadChange": spread_verb(shape["h_spread_unscaled"], shape["h_spread_1_plus_s2"]),
        "ShapeHTipSpreadChange": spread_verb(
            shape["h_spread_1_plus_s2"], shape["h_spread_with_tip"]
        ),
        "WidthSpreadChange": spread_verb(
            width["spread_unscaled"], width["spread_scaled"], "falling", "rising"
        ),
        "DensitySpreadChange": spread_verb(
            rho["spread_unscaled"], rho["spread_scaled"], "drops", "rises"
        ),
        "TstopScalingVerdict": stop_scaling_verdict(stops["t_stop_plateau"]),
    }
    fitted = fits[fits["eq3_b_kg_m"].notna()]
    out["NFitGroups"] = str(len(fitted))
    out["EqFourPinned"] = str(int(fitted["eq4_at_bound"].astype(bool).sum()))
    flat = fitted[fitted["group"].str.match(r"sand_s0_w")]
    # A campaign without that fit (too few energies) prints dashes rather than failing the text.
    row = flat.iloc[0] if not flat.empty else pd.Series(dtype=float)
    out |= {
        "EqThreeB": _number(row.get("eq3_b_kg_m", np.nan), 1),
        "EqThreeBErr": _number(row.get("eq3_b_err", np.nan), 1),
        "EqThreeF": _number(row.get("eq3_f_N", np.nan), 2),
        "EqThreeFErr": _number(row.get("eq3_f_err", np.nan), 2),
        "EqThreeRmsPct": _percent(row.get("eq3_rms_rel", np.nan), 1),
    }
    return out


def shape_slopes(runs: pd.DataFrame, collapse) -> list[float]:
    """The slopes of the shape family (its target at its width), in order."""
    shape = runs[
        (runs["target"] == collapse.shape_target)
        & np.isclose(runs["width_cm"], collapse.shape_width_cm)
    ]
    return sorted(float(s) for s in shape["slope"].unique())


def _group_fit(fits: pd.DataFrame, target: str, slope: float, width_cm: float) -> pd.Series:
    """The fits.csv row of one intruder in one target; empty if that group was not fitted."""
    rows = fits[fits["group"] == group_label(target, slope, width_cm)]
    return rows.iloc[0] if not rows.empty else pd.Series(dtype=float)


def stopping_law_values(fits: pd.DataFrame, runs: pd.DataFrame, config) -> dict[str, str]:
    """Eq. 4 for the flat cylinder in each target, eq. 3 for the sharpest cone of the shape
    family, the stopping time's trend above the plateau energy (ms per decade of K_i) and the
    groups whose eq. 4 fit is pinned at a bound."""
    c = config.collapse
    out = {}
    for target in sorted(runs["target"].unique()):
        row = _group_fit(fits, target, c.density_slope, c.density_width_cm)
        label = target.capitalize()
        out |= {
            f"EqFourB{label}": _number(row.get("eq4_b_kg_m", np.nan), 0),
            f"EqFourB{label}Err": _number(row.get("eq4_b_err", np.nan), 0),
            f"EqFourF{label}": _number(row.get("eq4_f_N", np.nan), 2),
            f"EqFourF{label}Err": _number(row.get("eq4_f_err", np.nan), 2),
            f"EqFourRms{label}Pct": _percent(row.get("eq4_rms_rel", np.nan), 1),
            f"TstopTrend{label}": _number(1000 * row.get("t_stop_trend_s_per_decade", np.nan), 1),
            f"TstopTrend{label}Err": _number(1000 * row.get("t_stop_trend_err", np.nan), 1),
        }
    slopes = shape_slopes(runs, c)
    shape_fits = pd.DataFrame(
        [_group_fit(fits, c.shape_target, s, c.shape_width_cm) for s in slopes]
    )
    shape_trends = 1000 * shape_fits.get("t_stop_trend_s_per_decade", pd.Series(dtype=float))
    shape_plateaus = 1000 * shape_fits.get("t_stop_plateau_s", pd.Series(dtype=float))
    flat = _group_fit(fits, c.shape_target, c.density_slope, c.density_width_cm)
    trend, err = (flat.get(k, np.nan) for k in ("t_stop_trend_s_per_decade", "t_stop_trend_err"))
    sharpest = max(slopes, default=np.nan)
    row = _group_fit(fits, c.shape_target, sharpest, c.shape_width_cm)
    widths = runs.loc[runs["target"] == c.width_target, "width_cm"]
    narrowest = _group_fit(fits, c.width_target, c.width_slope, float(widths.min()))
    pinned = fits[fits["eq4_at_bound"].fillna(False).astype(bool)]["group"]
    loose = fits[fits["eq4_unconstrained"].fillna(False).astype(bool)]["group"]
    return out | {
        "SharpestSlope": f"{sharpest:g}",
        "EqThreeRmsSharpPct": _percent(row.get("eq3_rms_rel", np.nan), 1),
        "TstopTrendFlatWords": (
            "flat within two standard errors"
            if abs(trend) <= 2 * err
            else "not flat within two standard errors"
        ),
        "TstopPlateauShapeMin": _number(shape_plateaus.min(), 1),
        "TstopPlateauShapeMax": _number(shape_plateaus.max(), 1),
        "TstopTrendShapeMin": _number(shape_trends.min(), 0),
        "TstopTrendShapeMax": _number(shape_trends.max(), 0),
        "TstopTrendNarrowest": _number(
            1000 * narrowest.get("t_stop_trend_s_per_decade", np.nan), 0
        ),
        "NarrowestWidthCm": f"{widths.min():g}" if not widths.empty else "--",
        "EqFourPinnedGroups": ", ".join(g.replace("_", " ") for g in pinned) or "none",
        "EqFourUnconstrained": str(len(loose)),
        "EqFourUnconstrainedGroups": ", ".join(g.replace("_", " ") for g in loose) or "none",
        "EqFourGroupsClause": eq4_groups_clause(list(pinned), list(loose)),
    }


def eq4_groups_clause(pinned: list[str], loose: list[str]) -> str:
    """Why each unconstrained eq. 4 fit is so, by group: ``pinned`` ran to the upper bound of
    b, the other ``loose`` ones have a standard error above half a value; a part with no
    group is left out."""
    others = [g for g in loose if g not in pinned]
    parts = [
        (f"{why} in {len(groups)} ({', '.join(g.replace('_', ' ') for g in groups)})")
        for why, groups in (
            ("$b$ at the upper bound of its range", pinned),
            ("a standard error above half a value", others),
        )
        if groups
    ]
    return "; ".join(parts)


def repeat_values(runs: pd.DataFrame, collapse: dict) -> dict[str, str]:
    """Mean and standard deviation of t_stop (ms) over the repeatability series (figure 2)."""
    heights = runs.loc[runs["series"].str.contains("repeatability"), "release_height_cm"]
    late = 1000 * collapse["repeat_series"]["t_stop_mean_s"] > REFERENCE_REPEAT_TSTOP_MS
    return {
        "TstopRepeatVersusReference": "later than" if late else "within",
        "TstopRepeatMs": _quote(collapse, "collapse", "repeat_series.t_stop_mean_s", 1000.0, 1),
        "TstopRepeatStdMs": _quote(collapse, "collapse", "repeat_series.t_stop_std_s", 1000.0, 1),
        "RepeatHeightCm": f"{heights.iloc[0]:g}" if len(heights) else "--",
    }


def tip_values(tips: pd.DataFrame, config) -> dict[str, str]:
    """The tip terms recovered for the cones sharper than ``collapse.tip_slope`` (kg/m)."""
    sharp = tips[tips["slope"] > config.collapse.tip_slope]
    return {
        "TipSlopes": _list(sharp["slope"].tolist()),
        "TipRecovered": ", ".join(
            f"${_number(h, 2)}\\pm{_number(e, 2)}$"
            for h, e in zip(sharp["h_tip_kg_m"], sharp["h_tip_err_kg_m"], strict=True)
        ),
    }


def flat_drag_values(tips: pd.DataFrame, config) -> dict[str, str]:
    """h of the flat intruder in the shape family's target, the slope of its int h dz (kg/m)."""
    flat = tips[np.isclose(tips["slope"], 0.0)]
    label = config.collapse.shape_target.capitalize()
    value = _number(float(flat["h_plateau_kg_m"].iloc[0]), 2) if not flat.empty else "--"
    return {f"HPlateauFlat{label}": value}


def plateau_values(runs: pd.DataFrame, summary: pd.DataFrame, config) -> dict[str, str]:
    """Mean t_stop above the plateau energy of the flat intruder, per target (ms)."""
    both = runs.merge(summary, on="run")
    flat = both[
        np.isclose(both["slope"], config.collapse.density_slope)
        & np.isclose(both["width_cm"], config.collapse.density_width_cm)
        & both["stopped"]
        & (both["K_i_J"] > config.collapse.plateau_energy_j)
    ]
    means = {t: 1000 * flat.loc[flat["target"] == t, "t_stop_s"].mean() for t in runs["target"]}
    out = {f"TstopPlateau{t.capitalize()}Ms": _number(ms, 1) for t, ms in means.items()}
    if {"sand", "couscous"} <= means.keys():
        longer = means["couscous"] > means["sand"]
        out["TstopCouscousVersusSand"] = "longer" if longer else "shorter"
    if "sand" in means:
        inside = abs(means["sand"] - REFERENCE_TSTOP_MS[0]) <= REFERENCE_TSTOP_MS[1]
        out["TstopSandVersusReference"] = "within" if inside else "outside"
    return out


#: The reference's stopping time above 0.5 J in sand, for every slope: 40 +- 5 ms.
REFERENCE_TSTOP_MS = (40.0, 5.0)
#: The reference's repeated drops of the s = 1 cone into couscous come to rest within 50 ms.
REFERENCE_REPEAT_TSTOP_MS = 50.0


#: The virtual experiment's settings the text quotes: macro, (path in its report, factor).
SETTING_KEYS: dict[str, tuple[str, float]] = {
    "BitDepth": ("camera.bit_depth", 1),
    "RoiWidthPx": ("camera.roi_width_px", 1),
    "FlickerPct": ("camera.flicker_rel", 100),
    "FlickerHz": ("camera.flicker_hz", 1),
    "VignettingPct": ("camera.vignetting", 100),
    "PrnuPct": ("camera.prnu_rel", 100),
    "HotPixels": ("camera.hot_pixels", 1),
    "EjectaCount": ("scene.ejecta_count", 1),
    "ShakePx": ("scene.shake_px", 1),
    "ShakeHz": ("scene.shake_hz", 1),
    "SurfaceScatterMm": ("scatter.surface_cm", 10),
    "ContainerDepthCm": ("physics.container_depth_cm", 1),
    "DragCoefficient": ("physics.drag_coefficient", 1),
    "TipCoefficient": ("physics.tip_coefficient", 1),
    "TipMinSlope": ("physics.tip_min_slope", 1),
    "StaticSaturationCm": ("physics.static_saturation_cm", 1),
    "ConeFriction": ("physics.cone_friction", 1),
    "FluctuationPct": ("physics.fluctuation_amplitude", 100),
    "CorrelationGrains": ("physics.correlation_grains", 1),
    "PackingPct": ("scatter.packing_rel", 100),
    "TiltDeg": ("scatter.tilt_deg", 1),
    "AccelRangeG": ("accelerometer.full_scale_g", 1),
    "AccelBandwidthHz": ("accelerometer.bandwidth_hz", 1),
    "AccelRateHz": ("accelerometer.sample_rate_hz", 1),
    "TriggerGateCm": ("trigger_gate_cm", 1),
    "ReferenceWidthCm": ("physics.reference_width_cm", 1),
    "ReferenceDensity": ("physics.reference_density_g_cm3", 1),
}


def settings_values(settings: dict) -> dict[str, str]:
    """The virtual experiment's force law, scatter, camera and accelerometer settings, and the
    mean h its model gives the flat intruder (e.g. ``\\TrueHFlatSand``, kg/m), per target."""
    report = "virtual_experiment"
    out = {
        name: _quote(settings, report, path, factor, None)
        for name, (path, factor) in SETTING_KEYS.items()
    }
    for target in settings["flat_h_kg_m"]:
        h = _quote(settings, report, f"flat_h_kg_m.{target}", 1, 2)
        out[f"TrueHFlat{target.capitalize()}"] = h
    for target in settings["bearing_factor"]:
        n = _quote(settings, report, f"bearing_factor.{target}", 1, None)
        out[f"BearingFactor{target.capitalize()}"] = n
    return out


def drag_error_values(validation: dict) -> dict[str, str]:
    """How well int h dz came back: its median errors and the coverage of its 2-sigma band."""
    groups = validation["drag"]
    coverage = {g: d["coverage_2_sigma"] for g, d in groups.items() if d["banded_points"]}
    errors = [abs(d["median_rel_error"] or np.nan) for d in groups.values()] or [np.nan]
    # A campaign of two-drop groups has no error band anywhere: its coverage is not defined.
    worst = min(coverage, key=coverage.get) if coverage else None
    return {
        "CoverageMin": _percent(coverage[worst]) if worst else "--",
        "CoverageMinGroup": worst.replace("_", " ") if worst else "none",
        "GroupsBelowNinety": count_clause(sum(c < 0.9 for c in coverage.values()), "group"),
        "CoverageClause": coverage_clause(
            validation["drag_coverage_2_sigma_all_groups"],
            coverage[worst] if worst else None,
            worst.replace("_", " ") if worst else "none",
        ),
        "DragMedianErrorMin": _percent(np.nanmin(errors), 1) if np.isfinite(errors).any() else "--",
        "DragMedianErrorMax": _percent(np.nanmax(errors), 1) if np.isfinite(errors).any() else "--",
    }


#: The validation report's numbers the text quotes: macro, (path, factor, decimals).
VALIDATION_KEYS: dict[str, tuple[str, float, int]] = {
    "TrackRmsMedianPx": ("tracking.rms_px_median", 1.0, 3),
    "TrackRmsMaxPx": ("tracking.rms_px_max", 1.0, 3),
    "TrackBiasMaxPx": ("tracking.abs_bias_px_max", 1.0, 2),
    "ContactErrorRmsPx": ("contact.error_px_rms", 1.0, 2),
    "ContactErrorMaxPx": ("contact.error_px_max_abs", 1.0, 2),
    "ContactStillErrorMaxPx": ("contact.still_error_px_max_abs", 1.0, 3),
    "TstopWithinFramePct": ("stops.t_stop_within_1_frame", 100.0, 0),
    "TstopMaxErrorFrames": ("stops.t_stop_max_abs_error_frames", 1.0, 1),
    "ZstopMaxErrorCm": ("stops.z_stop_max_abs_error_cm", 1.0, 3),
    "ViMaxErrorPct": ("stops.v_i_max_abs_error_rel", 100.0, 2),
    "CoverageAll": ("drag_coverage_2_sigma_all_groups", 100.0, 0),
    "TipErrorMaxPct": ("tip.max_abs_rel_error", 100.0, 0),
    "TipErrorMaxSigma": ("tip.max_abs_error_in_sigma", 1.0, 1),
    "TrueShapeHSpreadScaled": ("collapse.shape_1_plus_s2.true.h_spread_1_plus_s2", 100.0, 0),
    "TrueShapeHSpreadTip": ("collapse.shape_1_plus_s2.true.h_spread_with_tip", 100.0, 0),
    "TrueWidthSpreadScaled": ("collapse.width_w2.true.spread_scaled", 100.0, 0),
    "TrueDensitySpreadScaled": ("collapse.density_rho.true.spread_scaled", 100.0, 0),
}


def validation_values(validation: dict) -> dict[str, str]:
    """Tracking and stop errors against the truth of the virtual experiment."""
    track, stops = validation["tracking"], validation["stops"]
    # The depth from which int h dz was scored; the validation stage records it with every group.
    from_cm = {group["from_cm"] for group in validation["drag"].values()}
    return {
        "ValidationFromCm": f"{from_cm.pop():g}" if len(from_cm) == 1 else "--",
        **{name: _quote(validation, "validation", *key) for name, key in VALIDATION_KEYS.items()},
        # Not keyed: as many decimals as it takes not to read a fraction short of one as 100.
        "TrackKeptPct": percent_short_of_one(track["frames_kept_fraction"], 2),
        "NStopRuns": str(stops["runs"]),
        **floor_clauses(track["runs"] - stops["runs"]),
    }


def _scientific(value: float) -> str:
    """``value`` as m\\times 10^{e} for math mode, two significant digits."""
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa}\\times 10^{{{int(exponent)}}}"


def coverage_clause(everywhere: float, worst: float | None, group: str) -> str:
    """Where the true drag curve lies within its band, in words: at every depth of every group,
    or the fraction of all depths and that of the least well covered ``group``."""
    if worst is not None and _percent(worst) == "100":
        return "at every depth of every group"
    return (
        f"at {_percent(everywhere)}\\,\\% of all depths and at {_percent(worst)}\\,\\% in "
        f"the least well covered group ({group})"
    )


def count_clause(count: int, noun: str) -> str:
    """``count`` ``noun``s as the subject of "is/are ...": "no group is", "1 group is",
    "3 groups are"."""
    if count == 0:
        return f"no {noun} is"
    return f"{count} {noun} is" if count == 1 else f"{count} {noun}s are"


def floor_clauses(floor_runs: int) -> dict[str, str]:
    """The clauses that say how many runs reached the container's floor (none left out when
    none did): after "a damped floor," and after "Of the N runs that stopped in the bed"."""
    reached = "no run of this campaign" if floor_runs == 0 else f"{floor_runs} run"
    plural = "s" if floor_runs > 1 else ""
    return {
        "FloorRunsClause": f"which {reached}{plural} reached",
        "FloorRemainder": f" (the remaining {floor_runs} reached the floor)" if floor_runs else "",
    }


def grid_position(grid: list[float], used: float, best: float, what: str) -> str:
    """Where the setting ``used`` lies on the scanned ``grid`` against the window ``best`` of
    smallest error of ``what``, in words ("one grid step below the optimum of ..."). A best
    window at an end of the grid is no optimum (the error may fall further outside): it is
    called the scan's edge."""
    if best in (grid[0], grid[-1]):
        target = f"the scan's edge, where the error of {what} is smallest"
    else:
        target = f"the optimum of {what}"
    if used not in grid:
        return f"off the grid scanned for {what} (smallest error at {100 * best:g}\\,\\%)"
    steps = grid.index(best) - grid.index(used)
    if steps == 0:
        return f"at {target}"
    words = ("one", "two", "three", "four", "five", "six", "seven", "eight", "nine")
    count = words[abs(steps) - 1] if abs(steps) <= len(words) else str(abs(steps))
    count += " grid step" + ("s" if abs(steps) > 1 else "")
    return f"{count} {'below' if steps > 0 else 'above'} {target}"


def numerics_values(numerics: dict, stability: dict, width_fraction: float) -> dict[str, str]:
    """Work-precision of the default integrator, the analysis chain's error budget (where the
    smoothing ``width_fraction`` used lies against its optima) and the count of stiff and
    extreme cases."""
    full = numerics["work_precision"]["full_model"]["default"]
    smooth = numerics["work_precision"]["constant_f_h"]["default"]
    chain = numerics["chain"]
    widths = chain["at_width_fraction"]
    grid = sorted(float(w) for w in widths)
    optimum = chain["optimal_width_fraction"]
    runs = chain["runs_per_group_median"]
    rate, per_group = "chain.frame_rate_hz", "chain.runs_per_group_median"
    precision, ev, best = "work_precision", "default.evaluations", "chain.optimal_width_fraction"
    int_h, t_stop = "int_h_max_rel_error", "t_stop_rms_frames"
    fewest, most = min(runs, key=int), max(runs, key=int)
    return {
        "DefaultMethod": full["method"],
        "DefaultRtol": _scientific(full["rtol"]),
        "FullModelEvaluations": _quote(numerics, "numerics", f"{precision}.full_model.{ev}"),
        "FullModelError": _scientific(full["error"]),
        "FullModelOnFront": "on" if full["on_pareto_front"] else "off",
        "ClosedFormEvaluations": _quote(numerics, "numerics", f"{precision}.constant_f_h.{ev}"),
        "ClosedFormError": _scientific(smooth["error"]),
        "ClosedFormOnFront": "on" if smooth["on_pareto_front"] else "off",
        "OptimalWidthIntHPct": _quote(numerics, "numerics", f"{best}.{int_h}", 100, 1),
        "OptimalWidthAccelPct": _quote(numerics, "numerics", f"{best}.a_rms_rel_error", 100, 1),
        "IntHErrorAtOptimumPct": _percent(
            widths[f"{optimum['int_h_max_rel_error']:g}"]["int_h_max_rel_error"]
        ),
        "AccelErrorAtOptimumPct": _percent(
            widths[f"{optimum['a_rms_rel_error']:g}"]["a_rms_rel_error"]
        ),
        "WidthAgainstOptima": " and ".join(
            grid_position(grid, width_fraction, optimum[key], what)
            for key, what in (("int_h_max_rel_error", "$\\inth$"), ("a_rms_rel_error", "$a(t)$"))
        ),
        "IntHErrorFullRatePct": _quote(numerics, "numerics", f"{rate}.30000.{int_h}", 100.0),
        "IntHErrorHalfRatePct": _quote(numerics, "numerics", f"{rate}.15000.{int_h}", 100.0),
        "IntHErrorQuarterRatePct": _quote(numerics, "numerics", f"{rate}.7500.{int_h}", 100.0),
        "TstopErrorFullRateFrames": _quote(numerics, "numerics", f"{rate}.30000.{t_stop}", 1, 2),
        "TstopErrorQuarterRateFrames": _quote(numerics, "numerics", f"{rate}.7500.{t_stop}", 1, 2),
        "ChainGroups": ", ".join(g.replace("_", " ") for g in chain["groups"]),
        "FewestRuns": fewest,
        "MostRuns": most,
        "IntHErrorFewestRunsPct": _quote(
            numerics, "numerics", f"{per_group}.{fewest}.{int_h}", 100
        ),
        "IntHErrorMostRunsPct": _quote(numerics, "numerics", f"{per_group}.{most}.{int_h}", 100),
        "NStabilityCases": str(len(stability)),
        "NStabilityRefused": str(sum(c["outcome"] == "refused" for c in stability.values())),
    }


def text_switches(
    config: QuotedParams, raw_dir: str | Path, collapse_dir: str | Path, reports_dir: str | Path
) -> dict[str, bool]:
    """The text's switches (main.tex declares each with ``\\newif``): ``virtual``, whether the
    virtual experiment's reports exist; ``EqFourFlat<Target>Determined``, whether eq. 4 fitted
    to the flat cylinder in that target determines b and f (fits.csv ``eq4_unconstrained``), and
    ``EqFourFlat<Target>Pinned``, whether its b ran to its upper bound (``eq4_at_bound``)."""
    runs = _table(Path(raw_dir) / "runs.csv", ("target",), "runs table")
    fits = _table(Path(collapse_dir) / "fits.csv", ("group",), "fits table")
    c = config.collapse
    switches = {"virtual": is_virtual(reports_dir)}
    for target in sorted(runs["target"].unique()):
        row = _group_fit(fits, target, c.density_slope, c.density_width_cm)
        fitted = np.isfinite(row.get("eq4_b_kg_m", np.nan))
        determined = fitted and not bool(row.get("eq4_unconstrained", True))
        at_bound = row.get("eq4_at_bound", False)
        switches[f"EqFourFlat{target.capitalize()}Determined"] = determined
        switches[f"EqFourFlat{target.capitalize()}Pinned"] = bool(pd.notna(at_bound) and at_bound)
    return switches


def write_values(values: dict[str, str], path: str | Path, switches: dict[str, bool]) -> None:
    """The text's switches (``\\virtualtrue``, ``\\virtualfalse`` ...), then one ``\\newcommand``
    per value, sorted by name; a value that prints a metric key (``Quoted``) is preceded by a
    comment naming that key (``Key.describe``)."""
    for name in [*values, *switches]:
        if not re.fullmatch(r"[A-Za-z]+", name):
            raise ManuscriptError(f"{path}: macro name {name!r} must be letters only")
    lines = ["% Generated by granular_impact.manuscript: every number the text quotes."]
    lines += [f"\\{k}{'true' if switches[k] else 'false'}" for k in sorted(switches)]
    for k in sorted(values):
        if isinstance(values[k], Quoted):
            lines.append(f"% {k}: {values[k].key.describe()}")
        lines.append(f"\\newcommand{{\\{k}}}{{{values[k]}}}")
    with atomic_path(path) as tmp:
        tmp.write_text("\n".join(lines) + "\n")


def is_virtual(reports_dir: str | Path) -> bool:
    """Whether the virtual experiment's stages wrote their reports into ``reports_dir``."""
    return any((Path(reports_dir) / f"{name}.json").exists() for name in VIRTUAL_METRICS)


def virtual_metrics(reports_dir: str | Path) -> dict[str, dict]:
    """The virtual experiment's reports by name: all of them, or none (a lab's build). Some but
    not all stop the build, so that a half-built set cannot reach the text."""
    paths = {name: Path(reports_dir) / f"{name}.json" for name in VIRTUAL_METRICS}
    missing = [str(path) for path in paths.values() if not path.exists()]
    if not is_virtual(reports_dir):
        return {}
    if missing:
        raise ManuscriptError(
            f"{', '.join(missing)} {'is' if len(missing) == 1 else 'are'} missing while the "
            "virtual experiment's other reports are there: run its stages (dvc repro), or "
            "remove them all for a lab's paper"
        )
    return {name: json.loads(path.read_text()) for name, path in paths.items()}


def collect_values(
    config: QuotedParams,
    raw_dir: str | Path,
    kin_dir: str | Path,
    drag_dir: str | Path,
    collapse_dir: str | Path,
    reports_dir: str | Path,
) -> dict[str, str]:
    """Every macro of values.tex from the stage outputs; the virtual experiment's settings and
    checks where its reports exist."""
    runs = read_runs(Path(raw_dir) / "runs.csv", RUN_COLUMNS)
    summary = _table(Path(kin_dir) / "summary.csv", SUMMARY_COLUMNS, "kinematics summary")
    collapse = json.loads((Path(reports_dir) / "collapse.json").read_text())
    fits = _table(Path(collapse_dir) / "fits.csv", FIT_COLUMNS, "fits table")
    tips = _table(Path(collapse_dir) / "tip.csv", TIP_COLUMNS, "tip table")
    drag = _table(Path(drag_dir) / "summary.csv", DRAG_COLUMNS, "drag summary")
    out = (
        campaign_values(runs, summary, config)
        | target_values(runs)
        | deep_repeat_values(runs)
        | drag_values(drag)
        | curve_end_values(drag, config)
        | collapse_values(collapse, fits)
        | exponent_values(collapse)
        | plateau_values(runs, summary, config)
        | stopping_law_values(fits, runs, config)
        | repeat_values(runs, collapse)
        | tip_values(tips, config)
        | flat_drag_values(tips, config)
    )
    virtual = virtual_metrics(reports_dir)
    if virtual:
        out |= (
            settings_values(virtual["virtual_experiment"])
            | drag_error_values(virtual["validation"])
            | validation_values(virtual["validation"])
            | numerics_values(
                virtual["numerics"], virtual["stability"], config.smoothing.width_fraction
            )
            | ensemble_values(
                virtual["ensemble"],
                group_label(config.collapse.shape_target, 0.0, config.collapse.shape_width_cm),
            )
            | ensemble_outlier_values(virtual["ensemble"])
            | shape_trend_values(
                virtual["ensemble"],
                [
                    group_label(config.collapse.shape_target, s, config.collapse.shape_width_cm)
                    for s in shape_slopes(runs, config.collapse)
                ],
            )
        )
    return out


def summary_metrics(reports_dir: str | Path) -> dict[str, float]:
    """The headline numbers (``HEADLINES``) from the stages' reports, flat and finite only: a
    number that could not be measured (null in its report) is left out, not written as null."""
    reports = {"collapse": json.loads((Path(reports_dir) / "collapse.json").read_text())}
    reports |= virtual_metrics(reports_dir)
    summary = {}
    for key, (report, path, factor) in HEADLINES.items():
        if report not in reports:
            continue
        value = reports[report]
        for name in path.split("."):
            value = value[name]
        if value is not None and np.isfinite(value):
            summary[key] = float(f"{value * factor:.4g}")
    return summary


#: How the text states an exponent test's verdict on the hypothesis, before it is named.
VERDICT_WORDS = {
    "consistent": "consistent with",
    "tension": "in tension (2 to 3 standard errors) with",
    "rejected": "rejecting",
    "undetermined": "without an error to test",
}


def exponent_values(collapse: dict) -> dict[str, str]:
    """Each family's recovered exponent, its error and its verdict on eq. 8's."""
    out = {}
    for family, test in collapse["exponents"].items():
        name = family.capitalize()
        path = f"exponents.{family}"
        out[f"{name}Exponent"] = _quote(collapse, "collapse", f"{path}.value", 1.0, 2)
        out[f"{name}ExponentErr"] = _quote(collapse, "collapse", f"{path}.err", 1.0, 2)
        out[f"{name}ExponentPull"] = _quote(collapse, "collapse", f"{path}.pull", 1.0, 1)
        out[f"{name}ExponentVerdict"] = VERDICT_WORDS[test["verdict"]]
    return out


#: Headline numbers the text quotes with their ensemble error: macro, key of ensemble.csv.
ENSEMBLE_ERRORS = {
    "WidthSpreadScaledErr": "width_spread_w2",
    "DensitySpreadScaledErr": "density_spread_rho",
    "ShapeHSpreadScaledErr": "shape_h_spread_1_plus_s2",
    "ShapeHSpreadTipErr": "shape_h_spread_with_tip",
    "ShapeSpreadScaledErr": "shape_spread_1_plus_s2",
    "ShapeVolumeSpreadErr": "shape_spread_1_plus_s2_volume",
    "ShapeVolumeSpreadTipErr": "shape_spread_with_tip_volume",
    "ZstopSpreadRhoErr": "z_stop_spread_rho",
    "TstopSpreadRhoHalfErr": "t_stop_spread_rho_half",
    "TstopSpreadRhoErr": "t_stop_spread_rho",
}


#: What the text calls each number of ``ENSEMBLE_ERRORS`` where it names the campaigns that
#: make its error.
ENSEMBLE_ERROR_NAMES = {
    "width_spread_w2": "the width collapse",
    "density_spread_rho": "the density collapse",
    "shape_h_spread_1_plus_s2": "the spread of $h$ across cones",
    "shape_h_spread_with_tip": "the spread of $h$ across cones with the tip term",
    "shape_spread_1_plus_s2": "the shape collapse beyond the longest tip",
    "shape_spread_1_plus_s2_volume": "the shape collapse at equal displaced volume",
    "shape_spread_with_tip_volume": "the shape collapse at equal volume with the tip term",
    "z_stop_spread_rho": "the spread of $\\rho_g\\zstop$",
    "t_stop_spread_rho_half": "the spread of $\\rho_g^{1/2}\\tstop$",
    "t_stop_spread_rho": "the spread of $\\rho_g\\tstop$",
}


def ensemble_outlier_values(ensemble: dict) -> dict[str, str]:
    """``EnsembleOutliers``: the sentence that names the quoted ensemble errors that include
    campaigns far out (beyond the report's ``outlier_mads`` of the median), each with how many
    of the reference bed's campaigns they are and its error without them; that none does, if
    none does. A report without the counts (from before they were kept) gives no sentence."""
    if "outlier_mads" not in ensemble:
        return {"EnsembleOutliers": ""}
    headline = ensemble["headline"]
    total = ensemble["campaigns"][ensemble["reference_bed"]]
    outlying = []
    for key in ENSEMBLE_ERRORS.values():
        count = headline.get(key, {}).get("outliers", 0)
        if count:
            them = "it" if count == 1 else "them"
            bulk = _percent(headline[key]["std_bulk"], 1)
            outlying.append(
                f"{ENSEMBLE_ERROR_NAMES[key]} ({count} of the {total} campaigns; {bulk} points "
                f"without {them})"
            )
    beyond = f"beyond {ensemble['outlier_mads']:g} median absolute deviations of the median"
    if not outlying:
        return {"EnsembleOutliers": f"No quoted error includes a campaign {beyond}."}
    return {
        "EnsembleOutliers": f"The errors of some numbers include campaigns {beyond}: "
        f"{'; '.join(outlying)}."
    }


def shape_trend_values(ensemble: dict, groups: list[str]) -> dict[str, str]:
    """The range of the stopping time's trend (ms per decade of K_i) over the shape family's
    ``groups`` that the bed itself gives (the ensemble's means), and the range of one campaign's
    scatter about it (their standard deviations)."""
    headline = ensemble["headline"]
    stats = [headline.get(f"t_stop_trend_{g}_s_per_decade", {}) for g in groups]
    means = [1000 * x["mean"] for x in stats if "mean" in x]
    scatter = [1000 * x["std"] for x in stats if "std" in x]
    return {
        "TstopTrendShapeBedMin": _number(min(means, default=np.nan), 1),
        "TstopTrendShapeBedMax": _number(max(means, default=np.nan), 1),
        "TstopTrendShapeScatterMin": _number(min(scatter, default=np.nan), 1),
        "TstopTrendShapeScatterMax": _number(max(scatter, default=np.nan), 1),
    }


def _power_tex(base: str, exponent: float) -> str:
    return base if exponent == 1.0 else f"{base}^{{{exponent:g}}}"


#: Each family's law with a bed's exponent, in math mode (w^b, 1/(1 + s^q), rho_g^a).
ALTERNATIVE_LAWS = {
    "width": lambda b: _power_tex("w", b),
    "shape": lambda q: f"1/(1+{_power_tex('s', q)})",
    "density": lambda a: _power_tex("\\rho_g", a),
}


def ensemble_values(ensemble: dict, flat_group: str) -> dict[str, str]:
    """The ensemble's size, the power of each exponent test, the ensemble errors of the
    headline numbers (percentage points for the spreads) and where ``flat_group``'s drag curve
    ends over the ensemble (K_p there)."""
    campaigns = ensemble["campaigns"]
    reference = ensemble["reference_bed"]
    others = [n for bed, n in campaigns.items() if bed != reference]
    out = {
        "EnsembleCampaigns": str(campaigns[reference]),
        "EnsembleAltCampaigns": str(min(others)) if others else "0",
        "EnsembleBeds": str(len(others)),
        "DropsPerIntruder": _quote(ensemble, "ensemble", "drops_per_intruder", 1, None),
        "TrackerNoisePx": _quote(ensemble, "ensemble", "tracker_error_px.noise", 1, None),
        "TrackerOffsetPx": _quote(ensemble, "ensemble", "tracker_error_px.offset", 1, None),
    }
    for family, power in ensemble["power"].items():
        name = family.capitalize()
        key = f"power.{family}"
        out[f"PowerTwoSigma{name}"] = _quote(
            ensemble, "ensemble", f"{key}.difference_2_sigma", 1, 2
        )
        out[f"PowerThreeSigma{name}"] = _quote(
            ensemble, "ensemble", f"{key}.difference_3_sigma", 1, 2
        )
        out[f"EnsembleSigma{name}"] = _quote(ensemble, "ensemble", f"{key}.sigma", 1, 2)
        out[f"FormalErr{name}"] = _quote(ensemble, "ensemble", f"{key}.formal_err_mean", 1, 2)
        # A campaign too small to give an exponent an error (two drops per intruder) has none.
        needed = [
            a["drops_per_intruder_3_sigma"]
            for a in power["alternatives"].values()
            if a["drops_per_intruder_3_sigma"] is not None
        ]
        out[f"DropsNeeded{name}"] = str(int(np.ceil(max(needed)))) if needed else "--"
        verdicts = ensemble["verdicts"]
        false = verdicts[f"{reference}/{family}"]["rejected_fraction"]
        out[f"FalseRejected{name}"] = _percent(false)
        alternatives = [
            v
            for k, v in verdicts.items()
            if k.endswith(f"/{family}") and v["true_exponent"] != v["hypothesis"]
        ]
        if alternatives:
            alt = alternatives[0]
            width = power["difference_3_sigma"]
            told = width is not None and width <= abs(alt["true_exponent"] - alt["hypothesis"])
            out[f"Resolved{name}"] = "tells" if told else "does not tell"
            out[f"Rejected{name}"] = _percent(alternatives[0]["rejected_fraction"])
            out[f"AltExponent{name}"] = _number(alternatives[0]["exponent_mean"], 2)
            out[f"AltExponentSigma{name}"] = _number(alternatives[0]["exponent_std"], 2)
            out[f"AltTrue{name}"] = f"{alt['true_exponent']:g}"
            out[f"AltLaw{name}"] = ALTERNATIVE_LAWS[family](alt["true_exponent"])
    headline = ensemble["headline"]
    for macro, key in ENSEMBLE_ERRORS.items():
        # A headline the ensemble did not measure (its group missing) prints a dash.
        measured = key in headline
        out[macro] = (
            _quote(ensemble, "ensemble", f"headline.{key}.std", 100.0, 1) if measured else "--"
        )
    kp_end = headline.get(f"kp_end_{flat_group}", {})
    out["KpEndFlatMean"] = _number(kp_end.get("mean"), 3)
    out["KpEndFlatStd"] = _number(kp_end.get("std"), 3)
    pulls = [abs(p) for p in ensemble["committed_pulls"].values()]
    out["CommittedNumbers"] = str(len(pulls))
    out["CommittedInsideTwoSigma"] = str(sum(p <= 2.0 for p in pulls))
    out["CommittedMaxPull"] = _number(max(pulls, default=float("nan")), 1)
    return out
