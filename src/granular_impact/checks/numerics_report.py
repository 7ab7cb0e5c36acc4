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
from matplotlib.figure import Figure  # noqa: E402
from matplotlib.ticker import FuncFormatter, NullFormatter  # noqa: E402

from granular_impact.checks.work_precision import (  # noqa: E402
    Setting,
    default_point,
    pareto_mask,
)
from granular_impact.io.outputs import write_csv, write_pdf  # noqa: E402

#: PDF metadata without the dates and versions that would change the bytes from run to run.
PDF_METADATA = {"CreationDate": None, "Producer": None, "Creator": None}
CHAIN_ERRORS = {
    "int_h_max_rel_error": r"max rel. error of $\int h\,dz$",
    "t_stop_rms_frames": r"RMS $t_{stop}$ error (frames at 30 kHz)",
    "a_rms_rel_error": r"RMS rel. error of $a(t)$",
}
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


def plot_work_precision_time(
    tables: dict[str, pd.DataFrame],
    titles: dict[str, str],
    labels: dict[str, str],
    default: Setting,
    timings: dict,
    path: Path,
) -> None:
    """Error against measured wall time, the integrators on each problem (the trackers' times,
    from the same benchmark, are a table: they measure another thing)."""
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(
            1, len(tables), figsize=(7.0, 2.9), layout="constrained", squeeze=False
        )
        axes = axes[0]
        for ax, (key, table) in zip(axes, tables.items(), strict=True):
            timed = table[np.isfinite(table["wall_ms"])]
            _plot_methods(ax, timed, "wall_ms")
            if not timed.empty:
                front = timed[pareto_in(timed, "wall_ms")].sort_values("wall_ms")
                ax.loglog(front["wall_ms"], front["error"], color="k", lw=2.5, alpha=0.2)
                point = default_point(table, default)
                if np.isfinite(point["wall_ms"]):
                    ax.loglog(
                        point["wall_ms"],
                        point["error"],
                        marker="*",
                        ms=11,
                        mfc="none",
                        mec="k",
                        ls="none",
                    )
            else:
                ax.text(
                    0.5,
                    0.5,
                    "no timing of this setting",
                    transform=ax.transAxes,
                    ha="center",
                    fontsize=7,
                )
            ax.set_title(titles[key], fontsize=8)
            ax.set_xlabel("wall time (ms)")
            ax.set_ylabel(labels[key])
        handles, names = axes[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncol=len(names), fontsize=6,
                   frameon=False)  # fmt: skip
        fig.suptitle(
            f"measured {timings['date_utc'][:10]} on {timings['machine']['cores']} x "
            f"{timings['machine']['cpu']} (benchmarks/timings.py)",
            fontsize=6,
        )
        plain_log_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def plain_log_ticks(fig: Figure) -> None:
    """Tick labels of every logarithmic axis of ``fig`` as plain numbers (0.06, 2, 30000), not
    6x10^-2; an axis spanning less than a decade labels its minor ticks too, else only its
    decades (minor labels would collide)."""
    plain = FuncFormatter(lambda value, _: f"{value:g}")
    for ax in fig.axes:
        for axis, limits in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
            if axis.get_scale() != "log":
                continue
            low, high = sorted(limits)
            axis.set_major_formatter(plain)
            axis.set_minor_formatter(plain if high < 10 * low else NullFormatter())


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
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(1, len(tables), figsize=(7.0, 2.6), constrained_layout=True)
        for ax, (key, table) in zip(np.atleast_1d(axes), tables.items(), strict=True):
            _plot_methods(ax, table, "evaluations")
            front = table[table["pareto"]].sort_values("evaluations")
            ax.loglog(
                front["evaluations"],
                front["error"],
                color="k",
                lw=2.5,
                alpha=0.2,
                label="Pareto front",
            )
            point = default_point(table, default)
            ax.loglog(
                point["evaluations"],
                point["error"],
                marker="*",
                ms=11,
                mfc="none",
                mec="k",
                ls="none",
                label=f"default ({default.method} {default.rtol:g})",
            )
            ax.set_title(titles[key], fontsize=8)
            ax.set_xlabel("force-law evaluations")
            ax.set_ylabel(labels[key])
        # One legend below the panels: inside the first it covered the Radau and BDF curves.
        handles, names = np.atleast_1d(axes)[0].get_legend_handles_labels()
        fig.legend(handles, names, loc="outside lower center", ncol=len(names), fontsize=6,
                   frameon=False)  # fmt: skip
        plain_log_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def plot_width_sweep(sweep: pd.DataFrame, optima: dict[str, float], path: Path) -> None:
    """The three errors against the Gaussian window per group, the optimum of each marked."""
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(1, 3, figsize=(7.0, 2.4), constrained_layout=True)
        for ax, (column, label) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                ax.plot(
                    rows["width_fraction"] * 100,
                    rows[column],
                    marker="o",
                    ms=3,
                    label=group_title(str(group)),
                )
            mean = sweep.groupby("width_fraction")[column].mean()
            ax.plot(mean.index * 100, mean.to_numpy(), color="k", lw=1.5, label="mean")
            ax.axvline(optima[column] * 100, color="k", ls=":", lw=1)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("Gaussian window (% of record)")
            ax.set_ylabel(label)
            ax.set_title(optimum_title(optima[column], sweep["width_fraction"]), fontsize=8)
        axes[0].legend(fontsize=6, frameon=False)
        plain_log_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def optimum_title(best: float, scanned: pd.Series) -> str:
    """A panel's title for the window of smallest error: an optimum only inside the scanned
    range; at its edge the error may fall further outside it."""
    percent = f"{best * 100:g} %"
    if np.isclose(best, scanned.min()) or np.isclose(best, scanned.max()):
        return f"smallest at the scan's edge, {percent}"
    return f"optimum {percent}"


def group_title(label: str) -> str:
    """A group's label as a legend reads it: ``sand_s0_w3.8`` as "sand, s = 0, w = 3.8 cm"."""
    target, rest = label.rsplit("_s", 1)
    slope, width = rest.split("_w", 1)
    return f"{target}, s = {slope}, w = {width} cm"


def plot_against(sweep: pd.DataFrame, x: str, xlabel: str, path: Path) -> None:
    """The three errors against ``x`` (frame rate or runs), median per group, with the
    quartiles as bars where there are several draws (random subsets of runs); one value per
    point (each frame rate) is drawn without bars, its legend glyph too."""
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(1, 3, figsize=(7.0, 2.4), constrained_layout=True)
        for ax, (column, label) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                stats = rows.groupby(x)[column].quantile([0.25, 0.5, 0.75]).unstack()
                style = {"marker": "o", "ms": 3, "label": group_title(str(group))}
                if rows.groupby(x).size().max() > 1:
                    low, high = stats[0.5] - stats[0.25], stats[0.75] - stats[0.5]
                    ax.errorbar(stats.index, stats[0.5], yerr=[low, high], capsize=2, **style)
                else:
                    ax.plot(stats.index, stats[0.5], **style)
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
        axes[0].legend(fontsize=6, frameon=False)
        plain_log_ticks(fig)
        write_pdf(fig, path, PDF_METADATA)


def summary_metrics(
    work_precision: dict[str, pd.DataFrame],
    default: Setting,
    widths: pd.DataFrame,
    optima: dict[str, float],
    frame_rates: pd.DataFrame,
    runs: pd.DataFrame,
) -> dict:
    """The numbers of the report: Pareto fronts and the default, and the chain's errors."""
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
