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

Every macro says where it comes from, in comments above it in values.tex (``source_lines``), so
that a reader, and the tests, can trace each number to exactly its source. A number is a
``Quoted`` text carrying its one key: a ``Key`` of a stage report (dotted path, or a reduction
over a mapping's items), a ``ParamKey`` of params.yaml or a ``TableKey`` (a reduction of a stage
table's column over the rows of a pandas query); each prints the key's value times its factor
in its form (``Form``). Words chosen from numbers are a ``Clause`` carrying the keys that
decided them and the keys whose values they quote.
"""

from __future__ import annotations

import json
import math
import operator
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


#: How a key's value is printed: decimals, None for Python's general format (``:g``),
#: "scientific" (m\\times 10^{e}, two significant digits), "thousands" (0 decimals, thin
#: spaces between thousands) or "ceiling" (the next whole number up, as a count needed).
Form = int | str | None


def _form_name(digits: Form) -> str:
    if digits is None:
        return "general format"
    return digits if isinstance(digits, str) else f"{digits} decimals"


def _printed(value: object, factor: float, digits: Form) -> str:
    """A key's value as its macro prints it: text as typed (underscores as spaces), a list item
    by item, a number times ``factor`` in its form; null or NaN (nothing measured) as a dash."""
    if isinstance(value, str):
        return value.replace("_", " ")
    if isinstance(value, list):
        return ", ".join(_printed(v, factor, digits) for v in value)
    if value is None or not np.isfinite(value):
        return "--"
    if digits == "scientific":
        return _scientific(factor * value)
    if digits == "ceiling":
        return f"{math.ceil(factor * value):d}"
    if digits == "thousands":
        return f"{factor * value:,.0f}".replace(",", "\\,")
    return _number(factor * value, digits)


def _dotted(data: object, path: str) -> object:
    """The item at the dotted ``path`` of a report's ``data`` (a list's items by index); a name
    that itself holds dots (a group ``sand_s0_w3.8``) is matched as the longest name there."""
    parts = path.split(".") if path else []
    while parts:
        if isinstance(data, list):
            data, parts = data[int(parts[0])], parts[1:]
            continue
        for n in range(len(parts), 0, -1):
            name = ".".join(parts[:n])
            if name in data:
                data, parts = data[name], parts[n:]
                break
        else:
            raise KeyError(f"{'.'.join(parts)} is not in the report")
    return data


#: What a ``Key`` with a ``*`` in its path makes of the items it gathers (nulls and NaNs left
#: out): how many there are, the least or the largest, or the name of the least.
REPORT_REDUCTIONS = ("count", "min", "max", "argmin")
#: The tests a ``Key`` may put each gathered item to (``only``: operator, operand).
ITEM_TESTS = {
    "<": operator.lt,
    "<=": operator.le,
    "==": operator.eq,
    "!=": operator.ne,
}


@dataclass(frozen=True)
class Key:
    """A number (or text) of a stage report: ``reports/stages/<report>.json``, dotted ``path``
    in it, printed times ``factor`` in the form ``digits`` (``Form``). A ``*`` in the path
    gathers every item of a mapping there, which ``reduce`` (``REPORT_REDUCTIONS``) makes one
    number of: of their absolute values if ``absolute``, of those that pass ``only`` if given
    (``ITEM_TESTS``), of the mapping's names read as numbers if ``names``."""

    report: str
    path: str
    factor: float = 1.0
    digits: Form = 0
    reduce: str = ""
    absolute: bool = False
    only: tuple = ()
    names: bool = False

    def __post_init__(self) -> None:
        if self.reduce and self.reduce not in REPORT_REDUCTIONS:
            raise ValueError(f"{self.report}.json: no reduction {self.reduce!r}")

    def lookup(self, data: dict) -> object:
        """The key's value in the report ``data`` (None where nothing was measured)."""
        if not self.reduce:
            return _dotted(data, self.path)
        head, tail = (part.strip(".") for part in self.path.split("*", 1))
        gathered = _dotted(data, head)
        if self.reduce == "argmin":
            named = {k: _dotted(v, tail) for k, v in gathered.items()}
            named = {k: v for k, v in named.items() if v is not None and v == v}
            return min(named, key=named.get, default=None)
        if self.names:  # counted as named, compared as numbers
            items = [name if self.reduce == "count" else float(name) for name in gathered]
        else:
            items = [_dotted(item, tail) for item in gathered.values()]
        items = [abs(v) if self.absolute else v for v in items if v is not None and v == v]
        if self.only:
            test, operand = ITEM_TESTS[self.only[0]], self.only[1]
            items = [v for v in items if test(v, operand)]
        if self.reduce == "count":
            return len(items)
        return (min if self.reduce == "min" else max)(items, default=None)

    def describe(self) -> str:
        """The key as values.tex names it above its macro."""
        gathered = ""
        if self.reduce:
            gathered = f" {self.reduce}" + (" of absolute values" if self.absolute else "")
            gathered += " of names" if self.names else ""
            if self.only:
                gathered += f" of items {self.only[0]} {self.only[1]!r}"
        return (
            f"{self.report}.json {self.path}{gathered} times {self.factor:g}, "
            f"{_form_name(self.digits)}"
        )


@dataclass(frozen=True)
class ParamKey:
    """A setting of the lab's ``params.yaml``: dotted ``path`` (section, then field)."""

    path: str
    factor: float = 1.0
    digits: Form = None

    def lookup(self, config: QuotedParams) -> object:
        """The setting in the loaded ``config``."""
        value = config
        for part in self.path.split("."):
            value = getattr(value, part)
        return value

    def describe(self) -> str:
        return f"params.yaml {self.path} times {self.factor:g}, {_form_name(self.digits)}"


#: What a ``TableKey`` makes of its column: the reductions its tests evaluate with pandas.
REDUCTIONS = (
    "count",
    "distinct",
    "first",
    "reciprocal",
    "min",
    "max",
    "mean",
    "sum",
    "list",
    "sorted",
)


@dataclass(frozen=True)
class TableKey:
    """A number of a stage's table (its path in the repository, e.g. ``data/raw/runs.csv``),
    optionally merged on ``run`` with the table ``join``: the rows that pass the pandas query
    ``where`` (all if empty), reduced over ``column`` (``REDUCTIONS``: ``distinct`` counts the
    distinct rows of the comma-separated columns, ``reciprocal`` is one over the first value, a
    frame rate's interval, ``sorted`` lists the distinct values in order), printed times
    ``factor`` in the form ``digits``."""

    table: str
    column: str
    reduce: str
    where: str = ""
    join: str = ""
    factor: float = 1.0
    digits: Form = None

    def __post_init__(self) -> None:
        if self.reduce not in REDUCTIONS:
            raise ValueError(f"{self.table}: no reduction {self.reduce!r} (one of {REDUCTIONS})")

    def lookup(self, tables: dict[str, pd.DataFrame]) -> object:
        """The reduction over the loaded ``tables`` (by path); None where no row is left."""
        frame = tables[self.table]
        if self.join:
            frame = frame.merge(tables[self.join], on="run")
        if self.where:
            frame = frame.query(self.where, engine="python")
        columns = self.column.split(",")
        if self.reduce == "count":
            return len(frame)
        if self.reduce == "distinct":
            return len(frame[columns].drop_duplicates())
        cells = frame[self.column]
        if self.reduce == "list":
            return cells.tolist()
        if self.reduce == "sorted":
            return sorted(cells.unique().tolist())
        if cells.empty:
            return None
        if self.reduce == "reciprocal":
            return 1.0 / cells.iloc[0]
        return cells.iloc[0] if self.reduce == "first" else getattr(cells, self.reduce)()

    def describe(self) -> str:
        joined = f" join {self.join}" if self.join else ""
        where = f" where {self.where}" if self.where else ""
        return (
            f"table {self.table}{joined} column {self.column} {self.reduce}{where} "
            f"times {self.factor:g}, {_form_name(self.digits)}"
        )


AnyKey = Key | ParamKey | TableKey


class Quoted(str):
    """A macro's text that prints one key's value (``key``)."""

    key: AnyKey

    def __new__(cls, text: str, key: AnyKey) -> Quoted:
        quoted = super().__new__(cls, text)
        quoted.key = key
        return quoted


def quote(key: AnyKey, source: object) -> Quoted:
    """The value of ``key`` in its ``source`` (a report's data, the params, the tables by
    path) as its macro prints it."""
    return Quoted(_printed(key.lookup(source), key.factor, key.digits), key)


class Clause(str):
    """A macro's words chosen from numbers: the keys that ``decided`` them, the keys whose
    values it ``quotes`` and the ``fixed`` pieces of its own form that hold digits (every
    number in its text is one of these)."""

    decided: tuple[AnyKey, ...]
    quotes: tuple[AnyKey, ...]
    fixed: tuple[str, ...]

    def __new__(
        cls,
        text: str,
        decided: tuple[AnyKey, ...] = (),
        quotes: tuple[AnyKey, ...] = (),
        fixed: tuple[str, ...] = (),
    ) -> Clause:
        clause = super().__new__(cls, text)
        clause.decided, clause.quotes, clause.fixed = decided, quotes, fixed
        return clause


def _value(key: AnyKey, source: object) -> float:
    """A number's key's value in ``source``; NaN where nothing was measured."""
    value = key.lookup(source)
    return np.nan if value is None else float(value)


def _quote(data: dict, report: str, path: str, factor: float = 1.0, digits: Form = 0) -> Quoted:
    """The value of ``path`` in the report ``data`` (named ``report``) as its macro prints it."""
    return quote(Key(report, path, factor, digits), data)


#: The stage tables the text quotes, by their paths in the repository (as ``TableKey`` names
#: them).
RUNS_CSV = "data/raw/runs.csv"
KINEMATICS_CSV = "data/kinematics/summary.csv"
DRAG_CSV = "data/drag/summary.csv"
FITS_CSV = "data/collapse/fits.csv"
TIP_CSV = "data/collapse/tip.csv"
#: The query of runs.csv's repeatability series (a run may belong to several, joined by "+").
REPEATABILITY = "series.str.contains('(?:^|[+])repeatability(?:[+]|$)')"

#: The lab's settings the text quotes: macro, (params.yaml path, factor).
PARAM_KEYS: dict[str, tuple[str, float]] = {
    "SmoothingPct": ("smoothing.width_fraction", 100),
    "StopFitMs": ("smoothing.stop_fit_s", 1000),
    "MaxGapFrames": ("smoothing.max_gap_frames", 1),
    "KpCutoff": ("drag.kp_cutoff", 1),
    "MinRelativeDkPct": ("drag.min_relative_dk", 100),
    "TaperCm": ("drag.taper_cm", 1),
    "MinRuns": ("drag.min_runs", 1),
    "MaxBandPct": ("drag.max_band_fraction", 100),
    "HSmoothingCm": ("drag.h_smoothing_cm", 1),
    "DzCm": ("drag.dz_cm", 1),
    "PlateauEnergy": ("collapse.plateau_energy_j", 1),
    "MinEnergyRatio": ("collapse.min_energy_ratio", 1),
}


def campaign_values(runs: pd.DataFrame, summary: pd.DataFrame, config) -> dict[str, str]:
    """What was dropped, into what and how it was filmed (runs.csv), and the analysis settings."""
    tables = {RUNS_CSV: runs, KINEMATICS_CSV: summary}
    keys = {
        "NRuns": TableKey(RUNS_CSV, "run", "count"),
        "NIntruders": TableKey(RUNS_CSV, "slope,width_cm", "distinct"),
        "NHeights": TableKey(RUNS_CSV, "release_height_cm", "distinct"),
        "NRepeats": TableKey(RUNS_CSV, "run", "count", REPEATABILITY),
        "SlopeList": TableKey(RUNS_CSV, "slope", "sorted"),
        "WidthList": TableKey(RUNS_CSV, "width_cm", "sorted"),
        "HeightMin": TableKey(RUNS_CSV, "release_height_cm", "min"),
        "HeightMax": TableKey(RUNS_CSV, "release_height_cm", "max"),
        "KiMin": TableKey(RUNS_CSV, "K_i_J", "min", join=KINEMATICS_CSV, digits=2),
        "KiMax": TableKey(RUNS_CSV, "K_i_J", "max", join=KINEMATICS_CSV, digits=1),
        "MassG": TableKey(RUNS_CSV, "mass_kg", "first", factor=1000),
        "FrameRate": TableKey(RUNS_CSV, "frame_rate_hz", "first", digits="thousands"),
        "CmPerPx": TableKey(RUNS_CSV, "cm_per_px", "first"),
        "ShutterUs": TableKey(RUNS_CSV, "shutter_s", "first", factor=1e6),
    }
    keys["FrameUs"] = TableKey(RUNS_CSV, "frame_rate_hz", "reciprocal", factor=1e6, digits=1)
    return {name: quote(key, tables) for name, key in keys.items()} | {
        name: quote(ParamKey(path, factor), config) for name, (path, factor) in PARAM_KEYS.items()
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


def _ladder_query(target: str, slope: float, width: float, height: float) -> str:
    """The runs.csv query of one intruder's drops from one height, repeatability series out."""
    return (
        f"not ({REPEATABILITY}) and target == {str(target)!r} and slope == {float(slope)!r} "
        f"and width_cm == {float(width)!r} and release_height_cm == {float(height)!r}"
    )


def deep_repeat_values(runs: pd.DataFrame) -> dict[str, str]:
    """How often the intruders are dropped from their highest heights: the fewest repeats, and
    the intruders dropped more often than that (in words, as the text lists them), each count
    keyed to the runs.csv rows of its intruder's most repeated height."""
    repeats = deep_repeats(runs)
    if repeats.empty:  # no ladder: none repeated
        ladders = (TableKey(RUNS_CSV, "release_height_cm", "distinct"),)
        return {
            "NDeepRepeats": Clause("0", decided=ladders, fixed=("0",)),
            "DeepRepeatsMoreClause": Clause("", decided=ladders),
        }
    repeatability = runs.eval(REPEATABILITY, engine="python")
    heights = (
        runs[~repeatability].groupby(["target", "slope", "width_cm", "release_height_cm"]).size()
    )

    def rows(intruder: tuple) -> str:
        height = heights.loc[intruder].idxmax()
        return _ladder_query(*intruder, float(height))

    fewest = repeats.idxmin()
    more = repeats[repeats > repeats.min()]
    parts, quotes = [], []
    for (target, slope, width), n in more.items():
        where = rows((target, slope, width))
        quotes += [TableKey(RUNS_CSV, c, "first", where) for c in ("slope", "width_cm")]
        quotes.append(TableKey(RUNS_CSV, "run", "count", where))
        parts.append(f", the $s={slope:g}$, $w={width:g}$~cm intruder in {target} {n} times")
    return {
        "NDeepRepeats": quote(TableKey(RUNS_CSV, "run", "count", rows(fewest)), {RUNS_CSV: runs}),
        "DeepRepeatsMoreClause": Clause("".join(parts), quotes=tuple(quotes)),
    }


def target_values(runs: pd.DataFrame) -> dict[str, str]:
    """Grain density (g/cm^3) and diameter (mm) of each target of runs.csv, e.g. ``\\RhoSand``."""
    out = {}
    for name in runs["target"].unique():
        label, where = str(name).capitalize(), f"target == {str(name)!r}"
        density = TableKey(RUNS_CSV, "grain_density_g_cm3", "first", where)
        out[f"Rho{label}"] = quote(density, {RUNS_CSV: runs})
        diameter = TableKey(RUNS_CSV, "grain_diameter_mm", "first", where)
        out[f"Grain{label}Mm"] = quote(diameter, {RUNS_CSV: runs})
    return out


def no_pair_sentence(drag_summary: pd.DataFrame) -> str:
    """The sentence on the groups in which no pair was possible, led by a space; none when every
    group had pairs."""
    none = "pairs_used == 0"
    groups = drag_summary.query(none)["group"]
    keys = (TableKey(DRAG_CSV, "group", "count", none), TableKey(DRAG_CSV, "group", "list", none))
    if groups.empty:
        return Clause("", decided=keys[:1])
    names = ", ".join(g.replace("_", " ") for g in groups)
    which = "group" if len(groups) == 1 else "groups"
    return Clause(
        f" In {len(groups)} {which} ({names}) no pair was possible: no two runs differ enough "
        "in impact energy, so $K_p$ is undefined there, and the paper reports no drag curve for "
        f"{'it' if len(groups) == 1 else 'them'}.",
        quotes=keys,
    )


def drag_values(drag_summary: pd.DataFrame) -> dict[str, str]:
    """How many groups had pairs, how many pairs were used and dropped, and the range of the
    factor that widened the groups' pointwise bands to whole-curve ones (groups with a band)."""
    used, widened = "pairs_used > 0", "pairs_used > 0 and band_widening > 1.0"
    keys = {
        "BandWideningMin": TableKey(DRAG_CSV, "band_widening", "min", widened, digits=2),
        "BandWideningMax": TableKey(DRAG_CSV, "band_widening", "max", widened, digits=2),
        "NDragGroups": TableKey(DRAG_CSV, "group", "count", used),
        "PairsUsed": TableKey(DRAG_CSV, "pairs_used", "sum", used),
        "PairsDropped": TableKey(DRAG_CSV, "pairs_dropped_ill_conditioned", "sum", used),
        "NoPairGroups": TableKey(DRAG_CSV, "group", "count", "pairs_used == 0"),
    }
    out = {name: quote(key, {DRAG_CSV: drag_summary}) for name, key in keys.items()}
    return out | {"NoPairSentence": no_pair_sentence(drag_summary)}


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
    where = f"group == {label!r}"
    depth = TableKey(DRAG_CSV, "z_max_cm", "first", where, digits=1)
    if label not in rows.index or not np.isfinite(rows.loc[label, "z_max_cm"]):
        return {
            "ZEndFlatCm": Clause("--", decided=(depth,)),
            "KpEndFlat": Clause("--", decided=(depth,)),
            "EndReasonFlat": Clause("no curve", decided=(depth,)),
            "KpEndFlatClause": Clause("without a curve", decided=(depth,)),
        }
    reason = str(rows.loc[label, "ends_at"])
    why = (TableKey(DRAG_CSV, "ends_at", "first", where),)
    words = next((v for k, v in END_REASONS.items() if reason.startswith(k)), reason)
    cutoff = ParamKey("drag.kp_cutoff")
    text = (
        f"at the reference's cutoff {config.drag.kp_cutoff:g}"
        if reason.startswith("K_p at")
        else f"short of the reference's cutoff {config.drag.kp_cutoff:g}: beyond the stops of "
        "the second-highest drops only runs of one energy remain, and the regression has "
        "nothing to separate $K_p$ from the static term with"
    )
    tables = {DRAG_CSV: drag_summary}
    return {
        "ZEndFlatCm": quote(depth, tables),
        "KpEndFlat": quote(TableKey(DRAG_CSV, "kp_end", "first", where, digits=3), tables),
        "EndReasonFlat": Clause(words, decided=why),
        "KpEndFlatClause": Clause(text, decided=why, quotes=(cutoff,)),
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
    words, with both spreads (to the decimals of their ensemble errors)."""
    half, full = plateau["spread_rho_half"], plateau["spread_rho"]
    by_half = f"the reference's $\\rho_g^{{1/2}}\\tstop$ ({_percent(half, ERROR_DIGITS)}\\,\\%)"
    by_rho = f"$\\rho_g\\tstop$ ({_percent(full, ERROR_DIGITS)}\\,\\%)"
    better, worse = (by_half, by_rho) if half < full else (by_rho, by_half)
    return f"collapse better under {better} than under {worse}"


#: Decimals of a spread quoted with its ensemble error: those of the error (``ENSEMBLE_ERRORS``,
#: percentage points), so that a value and its error end at the same place.
ERROR_DIGITS = 1
#: The spreads the text quotes with their ensemble errors: macro of the value, of its error.
WITH_ERRORS = {
    "WidthSpreadScaled": "WidthSpreadScaledErr",
    "DensitySpreadScaled": "DensitySpreadScaledErr",
    "ShapeHSpreadScaled": "ShapeHSpreadScaledErr",
    "ShapeHSpreadTip": "ShapeHSpreadTipErr",
    "ShapeSpreadScaled": "ShapeSpreadScaledErr",
    "ShapeVolumeSpreadScaled": "ShapeVolumeSpreadErr",
    "ShapeVolumeSpreadTip": "ShapeVolumeSpreadTipErr",
    "ZstopSpreadRho": "ZstopSpreadRhoErr",
    "TstopSpreadRhoHalf": "TstopSpreadRhoHalfErr",
    "TstopSpreadRho": "TstopSpreadRhoErr",
}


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
    keys = {
        name: Key("collapse", path, 100.0, ERROR_DIGITS if name in WITH_ERRORS else 0)
        for name, path in direct.items()
    }
    out: dict[str, str] = {name: quote(key, collapse) for name, key in keys.items()}
    out["LongestTipCm"] = _quote(collapse, "collapse", "shape_1_plus_s2.range_cm.0", 1.0, 1)

    def verb(before: str, after: str, *words: str) -> Clause:
        values = (keys[before].lookup(collapse), keys[after].lookup(collapse))
        return Clause(spread_verb(*values, *words), decided=(keys[before], keys[after]))

    stops = collapse["density_stops"]
    half, rho = keys["TstopSpreadRhoHalf"], keys["TstopSpreadRho"]
    out |= {
        "TstopRhoHalfEffect": Clause(
            spread_change(stops["t_stop_plateau"], "spread_rho_half"),
            decided=(keys["TstopSpreadRaw"], half),
        ),
        "ZstopRhoEffect": Clause(
            spread_change(stops["z_stop"], "spread_rho"),
            decided=(keys["ZstopSpreadRaw"], keys["ZstopSpreadRho"]),
        ),
        "ShapeHSpreadChange": verb("ShapeHSpreadRaw", "ShapeHSpreadScaled"),
        "ShapeHTipSpreadChange": verb("ShapeHSpreadScaled", "ShapeHSpreadTip"),
        "WidthSpreadChange": verb("WidthSpreadRaw", "WidthSpreadScaled", "falling", "rising"),
        "DensitySpreadChange": verb("DensitySpreadRaw", "DensitySpreadScaled", "drops", "rises"),
        "TstopScalingVerdict": Clause(
            stop_scaling_verdict(stops["t_stop_plateau"]),
            decided=(half, rho),
            quotes=(half, rho),
            fixed=("^{1/2}",),
        ),
    }
    fitted = "eq3_b_kg_m.notna()"
    pinned = f"{fitted} and eq4_at_bound == True"
    # The flat cylinder in sand; a campaign without that fit (too few energies) prints dashes.
    flat = f"{fitted} and group.str.match('sand_s0_w')"
    keys = {
        "NFitGroups": TableKey(FITS_CSV, "group", "count", fitted),
        "EqFourPinned": TableKey(FITS_CSV, "group", "count", pinned),
        "EqThreeB": TableKey(FITS_CSV, "eq3_b_kg_m", "first", flat, digits=1),
        "EqThreeBErr": TableKey(FITS_CSV, "eq3_b_err", "first", flat, digits=1),
        "EqThreeF": TableKey(FITS_CSV, "eq3_f_N", "first", flat, digits=2),
        "EqThreeFErr": TableKey(FITS_CSV, "eq3_f_err", "first", flat, digits=2),
        "EqThreeRmsPct": TableKey(FITS_CSV, "eq3_rms_rel", "first", flat, factor=100, digits=1),
    }
    return out | {name: quote(key, {FITS_CSV: fits}) for name, key in keys.items()}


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


def _group_rows(*labels: str) -> str:
    """The fits.csv (or drag summary) query of the rows of the groups ``labels``."""
    return f"group == {labels[0]!r}" if len(labels) == 1 else f"group in {list(labels)!r}"


def _names(key: TableKey, tables: dict[str, pd.DataFrame]) -> str:
    """The groups ``key`` lists, as the text names them; "none" if it lists none."""
    return quote(key, tables) if key.lookup(tables) else Clause("none", decided=(key,))


def stopping_law_values(fits: pd.DataFrame, runs: pd.DataFrame, config) -> dict[str, str]:
    """Eq. 4 for the flat cylinder in each target, eq. 3 for the sharpest cone of the shape
    family, the stopping time's trend above the plateau energy (ms per decade of K_i) and the
    groups whose eq. 4 fit is pinned at a bound."""
    c = config.collapse
    tables = {FITS_CSV: fits, RUNS_CSV: runs}
    keys: dict[str, TableKey] = {}
    for target in sorted(runs["target"].unique()):
        where = _group_rows(group_label(target, c.density_slope, c.density_width_cm))
        label = target.capitalize()
        for name, column, factor, digits in (
            (f"EqFourB{label}", "eq4_b_kg_m", 1, 0),
            (f"EqFourB{label}Err", "eq4_b_err", 1, 0),
            (f"EqFourF{label}", "eq4_f_N", 1, 2),
            (f"EqFourF{label}Err", "eq4_f_err", 1, 2),
            (f"EqFourRms{label}Pct", "eq4_rms_rel", 100, 1),
            (f"TstopTrend{label}", "t_stop_trend_s_per_decade", 1000, 1),
            (f"TstopTrend{label}Err", "t_stop_trend_err", 1000, 1),
        ):
            keys[name] = TableKey(FITS_CSV, column, "first", where, factor=factor, digits=digits)
    shape = f"target == {c.shape_target!r} and width_cm == {float(c.shape_width_cm)!r}"
    slopes = shape_slopes(runs, c)
    family = _group_rows(*(group_label(c.shape_target, s, c.shape_width_cm) for s in slopes))
    sharpest = _group_rows(
        group_label(c.shape_target, max(slopes, default=np.nan), c.shape_width_cm)
    )
    flat = _group_rows(group_label(c.shape_target, c.density_slope, c.density_width_cm))
    widths = f"target == {c.width_target!r}"
    narrowest = TableKey(RUNS_CSV, "width_cm", "min", widths)
    thinnest = narrowest.lookup(tables)
    thinnest = np.nan if thinnest is None else float(thinnest)
    thin = _group_rows(group_label(c.width_target, c.width_slope, thinnest))
    trend = "t_stop_trend_s_per_decade"
    keys |= {
        "SharpestSlope": TableKey(RUNS_CSV, "slope", "max", shape),
        "EqThreeRmsSharpPct": TableKey(
            FITS_CSV, "eq3_rms_rel", "first", sharpest, factor=100, digits=1
        ),
        "TstopPlateauShapeMin": TableKey(
            FITS_CSV, "t_stop_plateau_s", "min", family, factor=1000, digits=1
        ),
        "TstopPlateauShapeMax": TableKey(
            FITS_CSV, "t_stop_plateau_s", "max", family, factor=1000, digits=1
        ),
        "TstopTrendShapeMin": TableKey(FITS_CSV, trend, "min", family, factor=1000, digits=0),
        "TstopTrendShapeMax": TableKey(FITS_CSV, trend, "max", family, factor=1000, digits=0),
        "TstopTrendNarrowest": TableKey(FITS_CSV, trend, "first", thin, factor=1000, digits=0),
        "NarrowestWidthCm": narrowest,
        "EqFourUnconstrained": TableKey(FITS_CSV, "group", "count", "eq4_unconstrained == True"),
    }
    out = {name: quote(key, tables) for name, key in keys.items()}
    slope_key, err_key = (TableKey(FITS_CSV, k, "first", flat) for k in (trend, "t_stop_trend_err"))
    slope, err = (k.lookup(tables) for k in (slope_key, err_key))
    within = slope is not None and abs(slope) <= 2 * err
    pinned, others = "eq4_at_bound == True", "eq4_unconstrained == True and eq4_at_bound != True"
    why = [
        TableKey(FITS_CSV, "group", reduce, where)
        for where in (pinned, others)
        for reduce in ("count", "list")
        if TableKey(FITS_CSV, "group", "count", where).lookup(tables)
    ]
    return out | {
        "TstopTrendFlatWords": Clause(
            ("" if within else "not ") + "flat within two standard errors",
            decided=(slope_key, err_key),
        ),
        "EqFourPinnedGroups": _names(TableKey(FITS_CSV, "group", "list", pinned), tables),
        "EqFourUnconstrainedGroups": _names(
            TableKey(FITS_CSV, "group", "list", "eq4_unconstrained == True"), tables
        ),
        "EqFourGroupsClause": Clause(
            eq4_groups_clause(
                TableKey(FITS_CSV, "group", "list", pinned).lookup(tables),
                TableKey(FITS_CSV, "group", "list", "eq4_unconstrained == True").lookup(tables),
            ),
            quotes=tuple(why),
        ),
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
    mean = Key("collapse", "repeat_series.t_stop_mean_s", 1000.0, 1)
    late = 1000 * mean.lookup(collapse) > REFERENCE_REPEAT_TSTOP_MS
    return {
        "TstopRepeatVersusReference": Clause("later than" if late else "within", decided=(mean,)),
        "TstopRepeatMs": quote(mean, collapse),
        "TstopRepeatStdMs": _quote(collapse, "collapse", "repeat_series.t_stop_std_s", 1000.0, 1),
        "RepeatHeightCm": quote(
            TableKey(RUNS_CSV, "release_height_cm", "first", REPEATABILITY), {RUNS_CSV: runs}
        ),
    }


def tip_values(tips: pd.DataFrame, config) -> dict[str, str]:
    """The tip terms recovered for the cones sharper than ``collapse.tip_slope`` (kg/m)."""
    sharp = f"slope > {config.collapse.tip_slope!r}"
    tables = {TIP_CSV: tips}
    quotes = [
        TableKey(TIP_CSV, column, "first", f"slope == {slope!r}", digits=2)
        for slope in TableKey(TIP_CSV, "slope", "list", sharp).lookup(tables)
        for column in ("h_tip_kg_m", "h_tip_err_kg_m")
    ]
    pairs = zip(quotes[::2], quotes[1::2], strict=True)
    return {
        "TipSlopes": quote(TableKey(TIP_CSV, "slope", "list", sharp), tables),
        "TipRecovered": Clause(
            ", ".join(f"${quote(h, tables)}\\pm{quote(e, tables)}$" for h, e in pairs),
            quotes=tuple(quotes),
        ),
    }


def flat_drag_values(tips: pd.DataFrame, config) -> dict[str, str]:
    """h of the flat intruder in the shape family's target, the slope of its int h dz (kg/m)."""
    label = config.collapse.shape_target.capitalize()
    key = TableKey(TIP_CSV, "h_plateau_kg_m", "first", "slope == 0", digits=2)
    return {f"HPlateauFlat{label}": quote(key, {TIP_CSV: tips})}


def plateau_values(runs: pd.DataFrame, summary: pd.DataFrame, config) -> dict[str, str]:
    """Mean t_stop above the plateau energy of the flat intruder, per target (ms)."""
    c = config.collapse
    tables = {RUNS_CSV: runs, KINEMATICS_CSV: summary}
    flat = (
        f"slope == {float(c.density_slope)!r} and width_cm == {float(c.density_width_cm)!r} "
        f"and stopped == True and K_i_J > {float(c.plateau_energy_j)!r}"
    )
    keys = {
        str(t): TableKey(
            RUNS_CSV,
            "t_stop_s",
            "mean",
            f"{flat} and target == {str(t)!r}",
            KINEMATICS_CSV,
            factor=1000,
            digits=1,
        )
        for t in runs["target"].unique()
    }
    out = {f"TstopPlateau{t.capitalize()}Ms": quote(k, tables) for t, k in keys.items()}
    means = {t: 1000 * _value(k, tables) for t, k in keys.items()}
    if {"sand", "couscous"} <= means.keys():
        longer = means["couscous"] > means["sand"]
        out["TstopCouscousVersusSand"] = Clause(
            "longer" if longer else "shorter", decided=(keys["couscous"], keys["sand"])
        )
    if "sand" in means:
        inside = abs(means["sand"] - REFERENCE_TSTOP_MS[0]) <= REFERENCE_TSTOP_MS[1]
        out["TstopSandVersusReference"] = Clause(
            "within" if inside else "outside", decided=(keys["sand"],)
        )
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
    covered = tuple(Key("validation", f"drag.{g}.coverage_2_sigma", 100.0) for g in coverage)
    # A campaign of two-drop groups has no error band anywhere: its coverage is not defined.
    worst = min(coverage, key=coverage.get) if coverage else None
    worst_key = Key("validation", f"drag.{worst}.coverage_2_sigma", 100.0) if worst else None
    below = Key("validation", "drag.*.coverage_2_sigma", reduce="count", only=("<", 0.9))
    least = Key("validation", "drag.*.coverage_2_sigma", reduce="argmin")
    error = "drag.*.median_rel_error"
    everywhere = Key("validation", "drag_coverage_2_sigma_all_groups", 100.0)
    clause = coverage_clause(
        everywhere.lookup(validation),
        coverage[worst] if worst else None,
        worst.replace("_", " ") if worst else "none",
    )
    return {
        "CoverageMin": quote(worst_key, validation) if worst else Clause("--", decided=covered),
        "CoverageMinGroup": (
            quote(least, validation) if worst else Clause("none", decided=covered)
        ),
        "GroupsBelowNinety": Clause(
            count_clause(below.lookup(validation), "group"),
            decided=(below,),
            quotes=(below,) if below.lookup(validation) else (),
        ),
        "CoverageClause": Clause(
            clause,
            decided=(worst_key,) if worst else covered,
            quotes=(everywhere, worst_key, least) if worst and "every depth" not in clause else (),
        ),
        **{
            name: quote(Key("validation", error, 100.0, 1, reduce, absolute=True), validation)
            for name, reduce in (("DragMedianErrorMin", "min"), ("DragMedianErrorMax", "max"))
        },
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
    track = validation["tracking"]
    # The depth from which int h dz was scored; the validation stage records it with every group.
    from_cm = {group["from_cm"] for group in validation["drag"].values()}
    first = next(iter(validation["drag"]), None)
    stopped = Key("validation", "stops.runs")
    # As many decimals as it takes not to read a fraction short of one as 100.
    kept = percent_short_of_one(track["frames_kept_fraction"], 2)
    digits = len(kept.partition(".")[2])
    return {
        "ValidationFromCm": (
            quote(Key("validation", f"drag.{first}.from_cm", 1, None), validation)
            if len(from_cm) == 1
            else Clause("--", decided=(Key("validation", "drag.*.from_cm", reduce="count"),))
        ),
        **{name: _quote(validation, "validation", *key) for name, key in VALIDATION_KEYS.items()},
        "TrackKeptPct": _quote(
            validation, "validation", "tracking.frames_kept_fraction", 100, digits
        ),
        "NStopRuns": quote(stopped, validation),
        **floor_clauses(validation),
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


def floor_clauses(validation: dict) -> dict[str, str]:
    """The clauses that say how many runs reached the container's floor (none left out when
    none did): after "a damped floor," and after "Of the N runs that stopped in the bed"."""
    key = Key("validation", "stops.floor_runs")
    floor_runs = key.lookup(validation)
    count = quote(key, validation)
    reached = "no run of this campaign" if floor_runs == 0 else f"{count} run"
    plural = "s" if floor_runs > 1 else ""
    remainder = f" (the remaining {count} reached the floor)" if floor_runs else ""
    quotes = (key,) if floor_runs else ()
    return {
        "FloorRunsClause": Clause(f"which {reached}{plural} reached", (key,), quotes),
        "FloorRemainder": Clause(remainder, (key,), quotes),
    }


def grid_position(grid: list[float], used: float, best: float, what: str, at_edge: bool) -> str:
    """Where the setting ``used`` lies on the scanned ``grid`` against the window ``best`` of
    smallest error of ``what``, in words ("one grid step below the optimum of ..."). A best
    window at an end of the grid (``at_edge``, the numerics report's flag) is no optimum (the
    error may fall further outside): it is called the scan's edge."""
    if at_edge:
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


def edge_note(at_edge: bool) -> str:
    """The clause after a window of smallest error: at an end of the scan it is no optimum."""
    return ", an end of the scanned range, so no minimum is bracketed" if at_edge else ""


def rival_clause(numerics: dict, problem: str) -> Clause:
    """What beats the default integrator on ``problem``'s Pareto front (``problem`` a dotted
    path of the numerics report), in words: of the front's settings with at most the default's
    error and fewer evaluations, the cheapest; nothing when none does (the default is then on
    the front or only ties it)."""
    default = (
        Key("numerics", f"{problem}.default.error", digits="scientific"),
        Key("numerics", f"{problem}.default.evaluations"),
    )
    error, evaluations = (_dotted(numerics, key.path) for key in default)
    front = _dotted(numerics, f"{problem}.pareto_front")
    better = [
        i
        for i, point in enumerate(front)
        if point["error"] <= error and point["evaluations"] < evaluations
    ]
    if not better:
        return Clause("", decided=default)
    point = f"{problem}.pareto_front.{min(better, key=lambda i: front[i]['evaluations'])}"
    keys = (
        Key("numerics", f"{point}.method"),
        Key("numerics", f"{point}.rtol", digits="scientific"),
        Key("numerics", f"{point}.error", digits="scientific"),
        Key("numerics", f"{point}.evaluations"),
    )
    method, rtol, reached, count = (quote(key, numerics) for key in keys)
    return Clause(
        f", where {method} at $\\mathrm{{rtol}}={rtol}$ reaches ${reached}$ in {count} evaluations",
        decided=default,
        quotes=keys,
    )


def numerics_values(numerics: dict, stability: dict, width_fraction: float) -> dict[str, str]:
    """Work-precision of the default integrator, the analysis chain's error budget (where the
    smoothing ``width_fraction`` used lies against its optima) and the count of stiff and
    extreme cases."""
    chain = numerics["chain"]
    grid = sorted(float(w) for w in chain["at_width_fraction"])
    optimum = chain["optimal_width_fraction"]
    rate, per_group = "chain.frame_rate_hz", "chain.runs_per_group_median"
    precision, ev, best = "work_precision", "default.evaluations", "chain.optimal_width_fraction"
    int_h, t_stop = "int_h_max_rel_error", "t_stop_rms_frames"
    full, smooth = f"{precision}.full_model.default", f"{precision}.constant_f_h.default"
    fewest = Key("numerics", f"{per_group}.*", 1, None, "min", names=True)
    most = Key("numerics", f"{per_group}.*", 1, None, "max", names=True)
    fewest_runs, most_runs = (f"{k.lookup(numerics):g}" for k in (fewest, most))
    used = ParamKey("smoothing.width_fraction")
    optima = {
        key: Key("numerics", f"{best}.{key}", 100, None) for key in (int_h, "a_rms_rel_error")
    }
    edge = {
        key: Key("numerics", f"chain.optimum_at_scan_edge.{key}")
        for key in (int_h, "a_rms_rel_error")
    }
    position = " and ".join(
        grid_position(grid, width_fraction, optimum[key], what, chain["optimum_at_scan_edge"][key])
        for key, what in ((int_h, "$\\inth$"), ("a_rms_rel_error", "$a(t)$"))
    )
    at_optimum = {
        key: Key("numerics", f"chain.at_width_fraction.{optimum[key]:g}.{key}", 100)
        for key in (int_h, "a_rms_rel_error")
    }
    keys = {
        "DefaultMethod": Key("numerics", f"{full}.method"),
        "DefaultRtol": Key("numerics", f"{full}.rtol", digits="scientific"),
        "FullModelEvaluations": Key("numerics", f"{precision}.full_model.{ev}"),
        "FullModelError": Key("numerics", f"{full}.error", digits="scientific"),
        "ClosedFormEvaluations": Key("numerics", f"{precision}.constant_f_h.{ev}"),
        "ClosedFormError": Key("numerics", f"{smooth}.error", digits="scientific"),
        "OptimalWidthIntHPct": Key("numerics", f"{best}.{int_h}", 100, 1),
        "OptimalWidthAccelPct": Key("numerics", f"{best}.a_rms_rel_error", 100, 1),
        "IntHErrorAtOptimumPct": at_optimum[int_h],
        "AccelErrorAtOptimumPct": at_optimum["a_rms_rel_error"],
        "IntHErrorFullRatePct": Key("numerics", f"{rate}.30000.{int_h}", 100.0),
        "IntHErrorHalfRatePct": Key("numerics", f"{rate}.15000.{int_h}", 100.0),
        "IntHErrorQuarterRatePct": Key("numerics", f"{rate}.7500.{int_h}", 100.0),
        "TstopErrorFullRateFrames": Key("numerics", f"{rate}.30000.{t_stop}", 1, 2),
        "TstopErrorQuarterRateFrames": Key("numerics", f"{rate}.7500.{t_stop}", 1, 2),
        "ChainGroups": Key("numerics", "chain.groups"),
        "FewestRuns": fewest,
        "MostRuns": most,
        "IntHErrorFewestRunsPct": Key("numerics", f"{per_group}.{fewest_runs}.{int_h}", 100),
        "IntHErrorMostRunsPct": Key("numerics", f"{per_group}.{most_runs}.{int_h}", 100),
    }
    refused = Key("stability", "*.outcome", reduce="count", only=("==", "refused"))
    return {name: quote(key, numerics) for name, key in keys.items()} | {
        "FullModelOnFront": Clause(
            "on" if _dotted(numerics, f"{full}.on_pareto_front") else "off",
            decided=(Key("numerics", f"{full}.on_pareto_front"),),
        ),
        "ClosedFormOnFront": Clause(
            "on" if _dotted(numerics, f"{smooth}.on_pareto_front") else "off",
            decided=(Key("numerics", f"{smooth}.on_pareto_front"),),
        ),
        "ClosedFormRival": rival_clause(numerics, f"{precision}.constant_f_h"),
        "IntHWidthEdgeNote": Clause(edge_note(_dotted(numerics, edge[int_h].path)), (edge[int_h],)),
        "AccelWidthEdgeNote": Clause(
            edge_note(_dotted(numerics, edge["a_rms_rel_error"].path)), (edge["a_rms_rel_error"],)
        ),
        "WidthAgainstOptima": Clause(
            position,
            decided=(used, *optima.values(), *edge.values()),
            quotes=tuple(optima.values()) if "off the grid" in position else (),
        ),
        "NStabilityCases": quote(Key("stability", "*", reduce="count"), stability),
        "NStabilityRefused": quote(refused, stability),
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


def source_lines(name: str, value: str) -> list[str]:
    """The comments values.tex puts above the macro ``name``: the key a ``Quoted`` number
    prints; the keys that decided a ``Clause`` and those whose values it quotes; that a clause
    without keys is a constant of the text. Any other value stops the build: every macro says
    where it comes from."""
    if isinstance(value, Quoted):
        return [f"% {name}: {value.key.describe()}"]
    if not isinstance(value, Clause):
        raise ManuscriptError(f"macro {name}: {value!r} names no key it comes from")
    lines = [f"% {name}: decided by {key.describe()}" for key in value.decided]
    lines += [f"% {name}: quotes {key.describe()}" for key in value.quotes]
    lines += [f"% {name}: fixed text {piece}" for piece in value.fixed]
    return lines or [f"% {name}: a constant of the text"]


def write_values(values: dict[str, str], path: str | Path, switches: dict[str, bool]) -> None:
    """The text's switches (``\\virtualtrue``, ``\\virtualfalse`` ...), then one ``\\newcommand``
    per value, sorted by name, each preceded by the comments naming its sources
    (``source_lines``)."""
    for name in [*values, *switches]:
        if not re.fullmatch(r"[A-Za-z]+", name):
            raise ManuscriptError(f"{path}: macro name {name!r} must be letters only")
    lines = ["% Generated by granular_impact.manuscript: every number the text quotes."]
    lines += [f"\\{k}{'true' if switches[k] else 'false'}" for k in sorted(switches)]
    for k in sorted(values):
        lines += source_lines(k, values[k])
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
        out[f"{name}ExponentVerdict"] = Clause(
            VERDICT_WORDS[test["verdict"]], decided=(Key("collapse", f"{path}.verdict"),)
        )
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
        return {"EnsembleOutliers": Clause("", decided=(Key("ensemble", "outlier_mads"),))}
    headline = ensemble["headline"]
    mads = Key("ensemble", "outlier_mads", digits=None)
    total = Key("ensemble", f"campaigns.{ensemble['reference_bed']}")
    counts = tuple(Key("ensemble", f"headline.{k}.outliers") for k in ENSEMBLE_ERRORS.values())
    outlying, quotes = [], [mads]
    for key in ENSEMBLE_ERRORS.values():
        count = headline.get(key, {}).get("outliers", 0)
        if count:
            them = "it" if count == 1 else "them"
            bulk = Key("ensemble", f"headline.{key}.std_bulk", 100.0, 1)
            quotes += [Key("ensemble", f"headline.{key}.outliers"), total, bulk]
            outlying.append(
                f"{ENSEMBLE_ERROR_NAMES[key]} ({count} of the {quote(total, ensemble)} "
                f"campaigns; {quote(bulk, ensemble)} points without {them})"
            )
    beyond = f"beyond {quote(mads, ensemble)} median absolute deviations of the median"
    if not outlying:
        text = f"No quoted error includes a campaign {beyond}."
    else:
        text = f"The errors of some numbers include campaigns {beyond}: {'; '.join(outlying)}."
    present = tuple(k for k in counts if "outliers" in headline.get(k.path.split(".")[1], {}))
    # The names' own exponents (rho_g^{1/2} t_stop) are digits of the text, not numbers.
    fixed = ("^{1/2}",) * text.count("^{1/2}")
    return {"EnsembleOutliers": Clause(text, decided=present, quotes=tuple(quotes), fixed=fixed)}


def shape_trend_values(ensemble: dict, groups: list[str]) -> dict[str, str]:
    """The range of the stopping time's trend (ms per decade of K_i) over the shape family's
    ``groups`` that the bed itself gives (the ensemble's means), and the range of one campaign's
    scatter about it (their standard deviations), each keyed to the group at that end."""
    headline = ensemble["headline"]
    out = {}
    for stat, name in (("mean", "Bed"), ("std", "Scatter")):
        keys = [
            Key("ensemble", f"headline.t_stop_trend_{g}_s_per_decade.{stat}", 1000.0, 1)
            for g in groups
            if stat in headline.get(f"t_stop_trend_{g}_s_per_decade", {})
        ]
        ends = {"Min": min, "Max": max}
        for end, pick in ends.items():
            macro = f"TstopTrendShape{name}{end}"
            if keys:
                out[macro] = quote(pick(keys, key=lambda k: k.lookup(ensemble)), ensemble)
            else:
                out[macro] = Clause("--")
    return out


def _power_tex(base: str, exponent: float) -> str:
    return base if exponent == 1.0 else f"{base}^{{{exponent:g}}}"


#: Each family's law with a bed's exponent, in math mode (w^b, 1/(1 + s^q), rho_g^a).
ALTERNATIVE_LAWS = {
    "width": lambda b: _power_tex("w", b),
    "shape": lambda q: f"1/(1+{_power_tex('s', q)})",
    "density": lambda a: _power_tex("\\rho_g", a),
}
#: The digits of each law's own form, not of an exponent (the ones of 1/(1+s)).
LAW_DIGITS = {"width": (), "shape": ("1/(1+",), "density": ()}


def ensemble_values(ensemble: dict, flat_group: str) -> dict[str, str]:
    """The ensemble's size, the power of each exponent test, the ensemble errors of the
    headline numbers (percentage points for the spreads) and where ``flat_group``'s drag curve
    ends over the ensemble (K_p there)."""
    campaigns = ensemble["campaigns"]
    reference = ensemble["reference_bed"]
    others = [bed for bed in campaigns if bed != reference]
    fewest = min(others, key=campaigns.get) if others else None
    keys = {
        "EnsembleCampaigns": Key("ensemble", f"campaigns.{reference}"),
        "EnsembleBeds": Key(
            "ensemble", "campaigns.*", reduce="count", only=("!=", reference), names=True
        ),
        "DropsPerIntruder": Key("ensemble", "drops_per_intruder", 1, None),
        "TrackerNoisePx": Key("ensemble", "tracker_error_px.noise", 1, None),
        "TrackerOffsetPx": Key("ensemble", "tracker_error_px.offset", 1, None),
        "CommittedNumbers": Key("ensemble", "committed_pulls.*", reduce="count"),
        "CommittedInsideTwoSigma": Key(
            "ensemble", "committed_pulls.*", reduce="count", absolute=True, only=("<=", 2.0)
        ),
        "CommittedMaxPull": Key("ensemble", "committed_pulls.*", 1, 1, "max", absolute=True),
    }
    if fewest:
        keys["EnsembleAltCampaigns"] = Key("ensemble", f"campaigns.{fewest}")
    verdicts = ensemble["verdicts"]
    no_bed = Clause("0", decided=(keys["EnsembleBeds"],), fixed=("0",))
    out: dict[str, str] = {} if fewest else {"EnsembleAltCampaigns": no_bed}
    for family, power in ensemble["power"].items():
        name = family.capitalize()
        key = f"power.{family}"
        keys |= {
            f"PowerTwoSigma{name}": Key("ensemble", f"{key}.difference_2_sigma", 1, 2),
            f"PowerThreeSigma{name}": Key("ensemble", f"{key}.difference_3_sigma", 1, 2),
            f"EnsembleSigma{name}": Key("ensemble", f"{key}.sigma", 1, 2),
            f"FormalErr{name}": Key("ensemble", f"{key}.formal_err_mean", 1, 2),
            # A campaign too small to give an exponent an error (two drops per intruder) has
            # none: the count needed prints a dash.
            f"DropsNeeded{name}": Key(
                "ensemble",
                f"{key}.alternatives.*.drops_per_intruder_3_sigma",
                digits="ceiling",
                reduce="max",
            ),
            f"FalseRejected{name}": Key(
                "ensemble", f"verdicts.{reference}/{family}.rejected_fraction", 100
            ),
        }
        alternatives = [
            k
            for k, v in verdicts.items()
            if k.endswith(f"/{family}") and v["true_exponent"] != v["hypothesis"]
        ]
        if alternatives:
            alt = f"verdicts.{alternatives[0]}"
            true = Key("ensemble", f"{alt}.true_exponent", 1, None)
            hypothesis = Key("ensemble", f"{alt}.hypothesis", 1, None)
            width = Key("ensemble", f"{key}.difference_3_sigma")
            gap = abs(true.lookup(ensemble) - hypothesis.lookup(ensemble))
            told = power["difference_3_sigma"] is not None and power["difference_3_sigma"] <= gap
            out[f"Resolved{name}"] = Clause(
                "tells" if told else "does not tell", decided=(width, true, hypothesis)
            )
            keys |= {
                f"Rejected{name}": Key("ensemble", f"{alt}.rejected_fraction", 100),
                f"AltExponent{name}": Key("ensemble", f"{alt}.exponent_mean", 1, 2),
                f"AltExponentSigma{name}": Key("ensemble", f"{alt}.exponent_std", 1, 2),
                f"AltTrue{name}": true,
            }
            law = ALTERNATIVE_LAWS[family](true.lookup(ensemble))
            out[f"AltLaw{name}"] = Clause(
                law,
                decided=(true,),
                quotes=(true,) if true.lookup(ensemble) != 1.0 else (),
                fixed=LAW_DIGITS[family],
            )
    headline = ensemble["headline"]
    for macro, key in ENSEMBLE_ERRORS.items():
        # A headline the ensemble did not measure (its group missing) prints a dash.
        if key in headline:
            keys[macro] = Key("ensemble", f"headline.{key}.std", 100.0, ERROR_DIGITS)
        else:
            out[macro] = Clause("--")
    kp_end = f"headline.kp_end_{flat_group}"
    for macro, stat in (("KpEndFlatMean", "mean"), ("KpEndFlatStd", "std")):
        if stat in headline.get(f"kp_end_{flat_group}", {}):
            keys[macro] = Key("ensemble", f"{kp_end}.{stat}", 1, 3)
        else:
            out[macro] = Clause("--")
    return out | {name: quote(key, ensemble) for name, key in keys.items()}
