"""The numerics report's files: work-precision and analysis-chain figures, the stability table
(LaTeX) and the numbers of its metrics; all byte-for-byte reproducible (no dates, no wall
times)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from granular_impact.checks.work_precision import Setting, default_point  # noqa: E402
from granular_impact.io.outputs import write_pdf  # noqa: E402

#: PDF metadata without the dates and versions that would change the bytes from run to run.
PDF_METADATA = {"CreationDate": None, "Producer": None, "Creator": None}
CHAIN_ERRORS = {
    "int_h_max_rel_error": r"max rel. error of $\int h\,dz$",
    "t_stop_rms_frames": r"RMS $t_{stop}$ error (frames at 30 kHz)",
    "a_rms_rel_error": r"RMS rel. error of $a(t)$",
}
MARKERS = {"RK45": "o", "DOP853": "s", "Radau": "^", "BDF": "v", "LSODA": "D"}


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
            for method, rows in table.groupby("method", sort=False):
                ax.loglog(
                    rows["evaluations"],
                    rows["error"],
                    marker=MARKERS.get(method, "o"),
                    ms=3,
                    lw=0.8,
                    label=method,
                )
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
        np.atleast_1d(axes)[0].legend(fontsize=6, frameon=False)
        write_pdf(fig, path, PDF_METADATA)


def plot_width_sweep(sweep: pd.DataFrame, optima: dict[str, float], path: Path) -> None:
    """The three errors against the Gaussian window per group, the optimum of each marked."""
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(1, 3, figsize=(7.0, 2.4), constrained_layout=True)
        for ax, (column, label) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                ax.plot(rows["width_fraction"] * 100, rows[column], marker="o", ms=3, label=group)
            mean = sweep.groupby("width_fraction")[column].mean()
            ax.plot(mean.index * 100, mean.to_numpy(), color="k", lw=1.5, label="mean")
            ax.axvline(optima[column] * 100, color="k", ls=":", lw=1)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("Gaussian window (% of record)")
            ax.set_ylabel(label)
            ax.set_title(f"optimum {optima[column] * 100:g} %", fontsize=8)
        axes[0].legend(fontsize=6, frameon=False)
        write_pdf(fig, path, PDF_METADATA)


def plot_against(sweep: pd.DataFrame, x: str, xlabel: str, path: Path) -> None:
    """The three errors against ``x`` (frame rate or runs), median and quartiles per group."""
    with plt.rc_context({"svg.hashsalt": "numerics", "font.size": 8}):
        fig, axes = plt.subplots(1, 3, figsize=(7.0, 2.4), constrained_layout=True)
        for ax, (column, label) in zip(axes, CHAIN_ERRORS.items(), strict=True):
            for group, rows in sweep.groupby("group"):
                stats = rows.groupby(x)[column].quantile([0.25, 0.5, 0.75]).unstack()
                ax.errorbar(
                    stats.index,
                    stats[0.5],
                    yerr=[stats[0.5] - stats[0.25], stats[0.75] - stats[0.5]],
                    marker="o",
                    ms=3,
                    capsize=2,
                    label=group,
                )
            ax.set_yscale("log")
            ax.set_xlabel(xlabel)
            ax.set_ylabel(label)
        axes[0].legend(fontsize=6, frameon=False)
        write_pdf(fig, path, PDF_METADATA)


def _latex(text: str) -> str:
    """Plain text made safe for LaTeX."""
    table = {
        "\\": r"\textbackslash{}",
        "_": r"\_",
        "%": r"\%",
        "&": r"\&",
        "#": r"\#",
        "$": r"\$",
        "{": r"\{",
        "}": r"\}",
        "^": r"\^{}",
        "~": r"\~{}",
        "<": r"$<$",  # OT1 text fonts print < > | as other glyphs
        ">": r"$>$",
        "|": r"$|$",
    }
    return "".join(table.get(c, c) for c in text)


def _number(x: float) -> str:
    """A measured error as LaTeX, two significant digits."""
    mantissa, exponent = f"{x:.1e}".split("e")
    power = int(exponent)
    return f"${mantissa}$" if power == 0 else f"${mantissa}\\times 10^{{{power}}}$"


def stability_tex(cases: pd.DataFrame) -> str:
    """A booktabs tabular of the stability cases (for \\input into a table float)."""
    lines = [
        r"\begin{tabular}{@{}p{0.16\linewidth}p{0.34\linewidth}p{0.11\linewidth}p{0.30\linewidth}@{}}",
        r"\toprule",
        r"Case & Set-up & Outcome & Error, or the refusal \\",
        r"\midrule",
    ]
    for row in cases.itertuples():
        if row.outcome == "refused":
            result = r"\emph{" + _latex(row.message) + "}"
        else:
            result = f"{_number(row.error)} ({_latex(row.error_label)})"
        cells = [_latex(row.case), _latex(row.setup), _latex(row.outcome), result]
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def summary_metrics(
    work_precision: dict[str, pd.DataFrame],
    default: Setting,
    widths: pd.DataFrame,
    optima: dict[str, float],
    frame_rates: pd.DataFrame,
    runs: pd.DataFrame,
    stability: pd.DataFrame,
) -> dict:
    """The numbers of the report: Pareto fronts and the default, the chain's errors, the cases."""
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
        "stability": {
            row.case: {"outcome": row.outcome, "error": row.error, "error_label": row.error_label}
            for row in stability.itertuples()
        },
    }
