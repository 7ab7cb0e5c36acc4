"""The numerics report's files: work-precision and analysis-chain figures, the tables as CSV and
the numbers of its metrics; all byte-for-byte reproducible (the stiff and extreme cases are the
``stability`` stage's, in ``checks.stability``). The
wall times are not measured here: they come from a committed benchmark file
(``benchmarks/results/timings.json``, written by ``benchmarks/timings.py``, machine and date
recorded), read as data like any other input."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from matplotlib.axis import Axis  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import (  # noqa: E402
    FuncFormatter,
    LogLocator,
    MaxNLocator,
    NullLocator,
    ScalarFormatter,
)

from granular_impact.checks.work_precision import (  # noqa: E402
    Setting,
    default_point,
    pareto_mask,
)
from granular_impact.io.outputs import write_csv, write_pdf  # noqa: E402

#: PDF metadata without the dates and versions that would change the bytes from run to run.
PDF_METADATA = {"CreationDate": None, "Producer": None, "Creator": None}
#: The chain's errors (metric keys) with the axis label and the factor to its unit.
CHAIN_ERRORS = {
    "int_h_max_rel_error": (r"max rel. error of $\int h\,dz$ (%)", 100.0),
    "t_stop_rms_frames": (r"RMS error of $t_{stop}$ (frames)", 1.0),
    "a_rms_rel_error": (r"RMS rel. error of $a(t)$ (%)", 100.0),
}
#: Printed widths (inches): revtex's two-column \textwidth for the work-precision figures and
#: the 0.8 of it main.tex gives each row of the chain figure. Drawn at that size, the fonts print
#: at their nominal size.
TEXT_WIDTH_IN = 7.06
CHAIN_WIDTH_IN = 0.8 * TEXT_WIDTH_IN
STYLE = {"svg.hashsalt": "numerics", "font.size": 8, "legend.fontsize": 7}
#: The share of a problem's settings the benchmark must have timed for its wall-time panel.
MIN_TIMED_FRACTION = 0.5
MARKERS = {"RK45": "o", "DOP853": "s", "Radau": "^", "BDF": "v", "LSODA": "D"}
#: Significant digits of the CSV tables: last-bit differences between machines in sums over
#: many integrations must not change the files (as for the stage's JSON report).
TABLE_FORMAT = "%.6g"


def load_timings(path: Path) -> dict:
    """The benchmark's result file: integrator and tracker timings, the machine and the date."""
    timings = json.loads(Path(path).read_text())
    for key in ("date_utc", "machine", "integrators", "trackers"):
        if key not in timings:
            raise ValueError(f"{path}: no {key!r}; rewrite it with benchmarks/timings.py --write")
    return timings


def with_wall_times(table: pd.DataFrame, timings: dict, key: str, campaign: str) -> pd.DataFrame:
    """``table`` (one problem's work-precision) with the benchmark's ``wall_ms`` of each setting.

    A setting gets its time only if the benchmark measured the same problem (the campaign's, for
    the full model) with the same method, rtol and number of evaluations, i.e. the same
    computation; otherwise it is NaN, never a time measured on something else.
    """
    rows = pd.DataFrame(timings["integrators"]["rows"])
    if rows.empty:
        return table.assign(wall_ms=np.nan)
    rows = rows[rows["problem"] == key]
    if key == "full_model":
        rows = rows[rows["campaign"] == campaign]
    merged = table.merge(
        rows[["method", "rtol", "evaluations", "wall_ms"]],
        on=["method", "rtol", "evaluations"],
        how="left",
        validate="many_to_one",
    )
    return merged


def tracker_timings(timings: dict) -> pd.DataFrame:
    """The trackers' ms per frame and RMS residual (px), as the benchmark measured them."""
    return pd.DataFrame(timings["trackers"]["rows"])


def _plot_methods(ax, table: pd.DataFrame, cost: str) -> None:
    """Error against ``cost`` (a column of ``table``), one marked line per method."""
    for method, rows in table.groupby("method", sort=False):
        ax.loglog(
            rows[cost], rows["error"], marker=MARKERS.get(method, "o"), ms=3, lw=0.8, label=method
        )


def _plot_front_and_default(ax, table: pd.DataFrame, cost: str, front: np.ndarray,
                            default: Setting) -> None:  # fmt: skip
    """The Pareto front (mask ``front``) of error against ``cost`` and the default setting."""
    line = table[front].sort_values(cost)
    ax.loglog(line[cost], line["error"], color="k", lw=2.5, alpha=0.2, label="Pareto front")
    point = default_point(table, default)
    ax.loglog(point[cost], point["error"], marker="*", ms=11, mfc="none", mec="k", ls="none",
              label=f"default ({default.method}, rtol {log_tick_label(default.rtol)})")  # fmt: skip


def _legend_below(fig: Figure, ax, ncol: int | None = None) -> None:
    """``ax``'s legend once, below the panels (inside one it covers curves)."""
    handles, names = ax.get_legend_handles_labels()
    fig.legend(handles, names, loc="outside lower center", ncol=ncol or len(names),
               frameon=False, handlelength=1.8, columnspacing=1.2)  # fmt: skip


def check_timed(tables: dict[str, pd.DataFrame]) -> None:
    """Refuse a wall-time figure whose panels the benchmark barely timed: it measured other
    computations (the problems or the code changed since), and a panel of one or two points
    says nothing."""
    for key, table in tables.items():
        computed = table[~table["skipped"]]
        timed = int(np.isfinite(computed["wall_ms"]).sum())
        if timed < MIN_TIMED_FRACTION * len(computed):
            raise ValueError(
                f"benchmarks/results/timings.json times {timed} of the {len(computed)} settings "
                f"of {key}: it measured other computations; rerun "
                "benchmarks/timings.py --write benchmarks/results/timings.json"
            )


def plot_work_precision_time(
    tables: dict[str, pd.DataFrame],
    titles: dict[str, str],
    labels: dict[str, str],
    default: Setting,
    path: Path,
) -> None:
    """Error against measured wall time, the integrators on each problem (the trackers' times,
    from the same benchmark, are a table: they measure another thing). The machine and date
    are the benchmark file's, quoted by the caption, not drawn."""
    check_timed(tables)
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(tables), figsize=(TEXT_WIDTH_IN, 2.7),
                                 layout="constrained", squeeze=False)  # fmt: skip
        for ax, (key, table) in zip(axes[0], tables.items(), strict=True):
            timed = table[np.isfinite(table["wall_ms"])]
            _plot_methods(ax, timed, "wall_ms")
            if np.isfinite(default_point(table, default)["wall_ms"]):
                _plot_front_and_default(ax, timed, "wall_ms", pareto_in(timed, "wall_ms"), default)
            ax.set_title(titles[key], fontsize=8)
            ax.set_xlabel("wall time (ms)")
            ax.set_ylabel(labels[key])
        _legend_below(fig, axes[0][0])
        readable_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def log_tick_label(value: float, powers: bool | None = None) -> str:
    """A tick label of a logarithmic axis: plain (0.05, 2, 30000), or as a power of ten
    ($10^{-6}$, $2\\times10^{-6}$) where ``powers`` or, by default, outside 0.001 to 99999;
    never 1e-06."""
    if not (powers if powers is not None else not 1e-3 <= value < 1e5):
        return f"{value:g}"
    exponent = int(np.floor(np.log10(value) + 1e-9))
    mantissa = float(f"{value / 10.0**exponent:.2g}")
    if mantissa == 1.0:
        return f"$10^{{{exponent}}}$"
    return f"${mantissa:g}\\times10^{{{exponent}}}$"


def labelled_minors(low: float, high: float) -> tuple[int, ...]:
    """The mantissas of the minor ticks a log axis from ``low`` to ``high`` labels: the fewest
    (none, 2 3 5, or all) that give it two labels with the decades, so that no axis reads from
    one label and labels crowd only on short axes."""
    decades = np.arange(np.floor(np.log10(low)), np.ceil(np.log10(high)) + 1)
    for minors in ((), (2, 3, 5), tuple(range(2, 10))):
        ticks = [m * 10.0**d for d in decades for m in (1, *minors)]
        if sum(low <= t * (1 + 1e-9) and t <= high * (1 + 1e-9) for t in ticks) >= 2:
            return minors
    return tuple(range(2, 10))


def _log_ticks(axis: Axis, low: float, high: float) -> None:
    """Every decade a labelled major tick, the minors of ``labelled_minors`` labelled too; one
    form on the axis, powers of ten if any of its labels needs one (not 0.001 beside 10^-4)."""
    minors = labelled_minors(low, high)
    powers = not (low >= 1e-3 and high < 1e5)

    def minor(value: float, _: int) -> str:
        mantissa = round(value / 10.0 ** np.floor(np.log10(value) + 1e-9))
        return log_tick_label(value, powers) if mantissa in minors else ""

    axis.set_major_locator(LogLocator(base=10, numticks=30))
    axis.set_major_formatter(FuncFormatter(lambda value, _: log_tick_label(value, powers)))
    axis.set_minor_formatter(FuncFormatter(minor))


def readable_ticks(fig: Figure) -> None:
    """Tick labels of every axis of ``fig`` as a journal prints them: a log axis labels each
    decade, plainly or as a power of ten (``log_tick_label``), and enough minors that it
    reads; a linear axis never moves its values into an offset or a factor at its end."""
    for ax in fig.axes:
        for axis, limits in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            if axis.get_scale() == "log":
                _log_ticks(axis, *sorted(limits))
            elif isinstance(axis.get_major_formatter(), ScalarFormatter):
                axis.get_major_formatter().set_useOffset(False)
                axis.get_major_formatter().set_scientific(False)


def pareto_in(table: pd.DataFrame, cost: str) -> np.ndarray:
    """The Pareto front of ``table``'s error against the column ``cost``."""
    return pareto_mask(table[cost].to_numpy(), table["error"].to_numpy())


def report_tables(
    work_precision: dict[str, pd.DataFrame],
    trackers: pd.DataFrame,
    widths: pd.DataFrame,
    frame_rates: pd.DataFrame,
    runs: pd.DataFrame,
) -> dict[str, pd.DataFrame]:
    """The report's tables by file name, as a reviewer opens them (``write_tables``)."""
    wp = pd.concat(
        [table.assign(problem=key) for key, table in work_precision.items()], ignore_index=True
    )
    wp["pareto_wall_time"] = False
    for key in work_precision:
        rows = wp["problem"] == key
        wp.loc[rows, "pareto_wall_time"] = pareto_in(wp[rows], "wall_ms")
    wp = wp.rename(columns={"pareto": "pareto_evaluations"})
    first = ["problem", "method", "rtol", "atol_m", "skipped", "evaluations", "wall_ms", "error"]
    wp = wp[first + [c for c in wp.columns if c not in first]]
    return {
        "work_precision.csv": wp,
        "tracker_timings.csv": trackers,
        "chain_width.csv": widths,
        "chain_frame_rate.csv": frame_rates,
        "chain_runs.csv": runs,
    }


def write_tables(tables: dict[str, pd.DataFrame], folder: Path) -> None:
    """Each table as ``folder/<name>``, at TABLE_FORMAT."""
    for name, table in tables.items():
        write_csv(table, Path(folder) / name, float_format=TABLE_FORMAT)


def plot_work_precision(
    tables: dict[str, pd.DataFrame],
    titles: dict[str, str],
    labels: dict[str, str],
    default: Setting,
    path: Path,
) -> None:
    """Error against force-law evaluations, one panel per problem; front and default marked."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, len(tables), figsize=(TEXT_WIDTH_IN, 2.7),
                                 layout="constrained", squeeze=False)  # fmt: skip
        for ax, (key, table) in zip(axes[0], tables.items(), strict=True):
            _plot_methods(ax, table, "evaluations")
            _plot_front_and_default(ax, table, "evaluations", table["pareto"].to_numpy(), default)
            ax.set_title(titles[key], fontsize=8)
            ax.set_xlabel("force-law evaluations")
            ax.set_ylabel(labels[key])
        _legend_below(fig, axes[0][0])
        readable_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def at_scan_edge(best: float, scanned: pd.Series) -> bool:
    """Whether the window of smallest error is an end of the scanned range: then it is no
    optimum, the error may fall further outside."""
    return bool(np.isclose(best, scanned.min()) or np.isclose(best, scanned.max()))


def optimum_title(best: float, scanned: pd.Series) -> str:
    """A panel's title for the window of smallest error, naming an edge of the scan as such."""
    percent = f"{best * 100:g} %"
    if at_scan_edge(best, scanned):
        return f"smallest at scan's edge, {percent}"
    return f"minimum at {percent}"


def plot_width_sweep(sweep: pd.DataFrame, optima: dict[str, float], path: Path) -> None:
    """The three errors against the Gaussian window per group, with their mean over the groups
    and the window of its smallest value (an optimum only inside the scanned range)."""
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(CHAIN_WIDTH_IN, 2.3), layout="constrained")
        for ax, (column, (label, scale)) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                ax.plot(rows["width_fraction"] * 100, rows[column] * scale, marker="o", ms=3,
                        lw=1, label=group_title(str(group)))  # fmt: skip
            mean = sweep.groupby("width_fraction")[column].mean()
            ax.plot(mean.index * 100, mean.to_numpy() * scale, color="k", lw=1.2,
                    label="mean over groups")  # fmt: skip
            ax.axvline(optima[column] * 100, color="k", ls=":", lw=1,
                       label="smallest mean error")  # fmt: skip
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("window (% of record)")
            ax.set_ylabel(label)
            ax.set_title(optimum_title(optima[column], sweep["width_fraction"]), fontsize=7)
        _legend_below(fig, axes[0], ncol=2)
        readable_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def group_title(label: str) -> str:
    """A group's label as a legend reads it: ``sand_s0_w3.8`` as "sand, s = 0, w = 3.8 cm"."""
    target, rest = label.rsplit("_s", 1)
    slope, width = rest.split("_w", 1)
    return f"{target}, s = {slope}, w = {width} cm"


def plot_against(sweep: pd.DataFrame, x: str, xlabel: str, path: Path, x_scale: float = 1.0
                 ) -> None:  # fmt: skip
    """The three errors against ``x`` (frame rate or runs, times ``x_scale``), median per group,
    with the quartiles as bars where there are several draws (random subsets of runs); one value
    per point (each frame rate) is drawn without bars, its legend glyph too. A few values of
    ``x`` are its ticks; many get integer ticks."""
    values = np.sort(sweep[x].unique()) * x_scale
    with plt.rc_context(STYLE):
        fig, axes = plt.subplots(1, 3, figsize=(CHAIN_WIDTH_IN, 2.1), layout="constrained")
        for ax, (column, (label, scale)) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                stats = rows.groupby(x)[column].quantile([0.25, 0.5, 0.75]).unstack() * scale
                at = stats.index.to_numpy() * x_scale
                style = {"marker": "o", "ms": 3, "lw": 1, "label": group_title(str(group))}
                if rows.groupby(x).size().max() > 1:
                    low, high = stats[0.5] - stats[0.25], stats[0.75] - stats[0.5]
                    ax.errorbar(at, stats[0.5], yerr=[low, high], capsize=2, elinewidth=0.8,
                                **style)  # fmt: skip
                else:
                    ax.plot(at, stats[0.5], **style)
            ax.set_yscale("log")
            if len(values) <= 6:
                ax.set_xticks(values, [f"{v:g}" for v in values])
                ax.xaxis.set_minor_locator(NullLocator())
            else:
                ax.xaxis.set_major_locator(MaxNLocator(nbins=5, integer=True))
            ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
        _legend_below(fig, axes[0])
        readable_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def summary_metrics(
    work_precision: dict[str, pd.DataFrame],
    default: Setting,
    widths: pd.DataFrame,
    optima: dict[str, float],
    frame_rates: pd.DataFrame,
    runs: pd.DataFrame,
) -> dict:
    """The numbers of the report: Pareto fronts and the default, and the chain's errors (with,
    for each, whether its window of smallest error is an end of the scan, so no optimum)."""
    wp = {}
    for key, table in work_precision.items():
        point = default_point(table, default)
        front = table[table["pareto"]].sort_values("evaluations")
        wp[key] = {
            "default": {
                "method": default.method,
                "rtol": default.rtol,
                "evaluations": point["evaluations"],
                "error": point["error"],
                "on_pareto_front": bool(point["pareto"]),
            },
            "pareto_front": front[["method", "rtol", "evaluations", "error"]].to_dict("records"),
        }
    mean_width = widths.groupby("width_fraction")[list(CHAIN_ERRORS)].mean()
    return {
        "work_precision": wp,
        "chain": {
            "optimal_width_fraction": optima,
            "optimum_at_scan_edge": {
                column: at_scan_edge(best, widths["width_fraction"])
                for column, best in optima.items()
            },
            "at_width_fraction": {f"{w:g}": row.to_dict() for w, row in mean_width.iterrows()},
            "frame_rate_hz": {
                f"{rate:g}": row.to_dict()
                for rate, row in frame_rates.groupby("frame_rate_hz")[list(CHAIN_ERRORS)]
                .mean()
                .iterrows()
            },
            "runs_per_group_median": {
                str(n): row.to_dict()
                for n, row in runs.groupby("runs")[list(CHAIN_ERRORS)].median().iterrows()
            },
            "groups": sorted(widths["group"].unique()),
        },
    }
