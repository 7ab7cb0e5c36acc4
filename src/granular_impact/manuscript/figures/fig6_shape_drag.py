"""Figure 6: int h dz of the cone family, raw, scaled by (1 + s^2), and with the tip term; the
inset of (c) sets the recovered tip term h_tip(s) beside the virtual bed's.

Bands: 2-sigma of int h dz from the drag stage (a delete-one-run jackknife, Student's t on the
effective degrees of freedom, 95.45 %, widened to hold the whole curve), scaled as the curve.
Inset error bars: the collapse stage's standard error of h_tip (``h_tip_err_kg_m``), where it
gives one.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.analysis.collapse import tip_factor
from granular_impact.analysis.config import CollapseConfig
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import (
    CURVE_COLUMNS,
    drag_curve,
    group_runs,
    runs_table,
    stage_table,
)
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    clear_inset,
    figure,
    panel_label,
    readable_depths,
    slope_color,
    slope_colorbar,
    slope_norm,
)

#: The validation stage's table of the true tip terms, in the reports folder (virtual build only).
TRUE_TIPS = "validation_tip.csv"
#: The size of the inset of (c), in axes fractions (width, height), and the fraction of it
#: that it may shrink to in search of a corner clear of the curves.
TIP_INSET = (0.26, 0.40)
TIP_INSET_SMALLEST = 0.6


@dataclass(frozen=True)
class Inputs:
    """The drag table of each slope, the collapse stage's tip terms, and the files read."""

    curves: dict[float, pd.DataFrame]
    tips: pd.DataFrame
    target: str
    width_cm: float
    paths: list[Path] = field(default_factory=list)


def load(
    params_path: str, raw_dir: str, drag_dir: str, collapse_dir: str, reports_dir: str
) -> Inputs:
    """The shape family named in ``collapse``: every slope at its width in its target, and,
    where the virtual experiment's validation wrote them (``validation_tip.csv`` in
    ``reports_dir``), the true tip terms beside the recovered ones."""
    shape = params.section(params_path, "collapse", CollapseConfig)
    runs = runs_table(raw_dir)
    family = group_runs(runs, shape.shape_target, None, shape.shape_width_cm)
    paths = {
        s: drag_curve(drag_dir, shape.shape_target, s, shape.shape_width_cm)
        for s in sorted(family["slope"].unique())
    }
    tip_path = Path(collapse_dir) / "tip.csv"
    tips = stage_table(tip_path, ("slope", "h_side_kg_m", "h_tip_kg_m"), "tip table")
    read = [Path(raw_dir) / "runs.csv", *paths.values(), tip_path]
    truth_path = Path(reports_dir) / TRUE_TIPS
    if truth_path.exists():
        columns = ["slope", "h_tip_true_kg_m"]
        truth = stage_table(truth_path, tuple(columns), "true tip table")[columns]
        tips = tips.merge(truth, on="slope", how="left")
        read.append(truth_path)
    return Inputs(
        {s: stage_table(p, CURVE_COLUMNS, "drag table") for s, p in paths.items()},
        tips,
        shape.shape_target,
        shape.shape_width_cm,
        read,
    )


def scale_factors(inputs: Inputs) -> pd.DataFrame:
    """Per slope, what panels (b) and (c) multiply int h dz by: 1 + s^2, and 1 + s^2 over
    1 + h_tip / h_side."""
    rows = inputs.tips.set_index("slope")
    return pd.DataFrame(
        {
            "slope": sorted(inputs.curves),
            "one_plus_s2": [1.0 + s * s for s in sorted(inputs.curves)],
            "with_tip": [
                tip_factor(s, rows.loc[s, "h_side_kg_m"], rows.loc[s, "h_tip_kg_m"])
                for s in sorted(inputs.curves)
            ],
        }
    )


#: Seven bands share each panel: each is drawn only while its half width stays below this
#: fraction of its curve (figs. 7 and 9, with two or three, keep ``READABLE_BAND``).
SHAPE_READABLE_BAND = 0.3


def layout(inputs: Inputs) -> tuple[Figure, np.ndarray]:
    fig, axes = figure(COLUMN_IN, 6.0, nrows=3, sharex=True)
    slope_colorbar(fig, axes, inputs.curves)
    return fig, axes[:, 0]


def draw_scaled(ax: Axes, inputs: Inputs, factors: dict[float, float], ylabel: str) -> None:
    """int h dz of every slope times its factor, with its 2-sigma band in the slope's colour
    where it is readable (``readable_depths``)."""
    norm = slope_norm(inputs.curves)
    top = 0.0
    for s, curve in sorted(inputs.curves.items()):
        color, k = slope_color(s, norm), factors[s]
        y = k * curve["int_h_kg"].to_numpy()
        half = k * curve["int_h_band_kg"].to_numpy()
        z = curve["z_cm"].to_numpy()
        shown = readable_depths(y, half, SHAPE_READABLE_BAND)
        ax.fill_between(
            z[:shown], (y - half)[:shown], (y + half)[:shown], color=color, alpha=0.2, lw=0
        )
        ax.plot(z, y, color=color)
        top = max(top, float(np.nanmax(y)), float(np.nanmax((y + half)[:shown], initial=0.0)))
    ax.set_ylabel(ylabel)
    ax.set_ylim(0.0, 1.05 * top)


def draw_tip_inset(ax: Axes, tips: pd.DataFrame) -> Axes | None:
    """(c, inset) h_tip(s) of the cones with a tip term: recovered (with its error bar where the
    collapse stage gives one) beside the virtual bed's (``h_tip_true_kg_m``, if present)."""
    cones = tips[tips["h_tip_kg_m"] != 0].sort_values("slope")
    if cones.empty:
        return None
    # Tall and narrow, and shrunk rather than widening (c)'s y range: the room above the
    # curves is a triangle, high at the surface.
    width, height = TIP_INSET
    inset = clear_inset(
        ax, width, height, ["upper left", "lower right"], smallest=TIP_INSET_SMALLEST
    )
    error = cones.get("h_tip_err_kg_m")
    inset.errorbar(
        cones["slope"],
        cones["h_tip_kg_m"],
        yerr=error,
        fmt="o",
        color="black",
        markersize=2.5,
        capsize=1.5,
        lw=0.6,
        label="recovered",
    )
    if "h_tip_true_kg_m" in cones:
        inset.plot(
            cones["slope"],
            cones["h_tip_true_kg_m"],
            "s",
            mfc="none",
            color="tab:red",
            markersize=3,
            label="true",
        )
    inset.axhline(0.0, color="0.6", lw=0.4)
    inset.set_xlabel("$s$", fontsize=6, labelpad=1)
    inset.set_ylabel("$h_{tip}$ (kg/m)", fontsize=6, labelpad=2)
    inset.tick_params(labelsize=5, pad=1.5)
    # The end slopes off the spines.
    inset.margins(x=0.15)
    # In its own frame, above the points, one entry a row: the y range grows to leave the room.
    low, high = inset.get_ylim()
    inset.set_ylim(low, high + 0.6 * (high - low))
    inset.legend(
        frameon=False,
        fontsize=5,
        loc="upper left",
        handlelength=1.0,
        handletextpad=0.3,
        borderaxespad=0.2,
        labelspacing=0.2,
    )
    return inset


def label_panels(axes: np.ndarray, inputs: Inputs) -> None:
    axes[0].set_title(f"{inputs.target}, $w$={inputs.width_cm:g} cm", fontsize=7)
    axes[-1].set_xlabel("$z$ (cm)")
    # Every curve starts at 0 at the surface, so the upper left is free (the inset takes (c)'s).
    for ax, letter, corner in zip(
        axes, "abc", ["upper left", "upper left", "upper right"], strict=True
    ):
        panel_label(ax, letter, corner)


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    factors = scale_factors(inputs).set_index("slope")
    fig, axes = layout(inputs)
    draw_scaled(axes[0], inputs, {s: 1.0 for s in inputs.curves}, r"$\int h\,dz$ (kg)")
    draw_scaled(axes[1], inputs, factors["one_plus_s2"].to_dict(), r"$(1+s^2)\int h\,dz$ (kg)")
    draw_scaled(
        axes[2],
        inputs,
        factors["with_tip"].to_dict(),
        r"$\dfrac{1+s^2}{1+h_{tip}/h_{side}}\int h\,dz$ (kg)",
    )
    draw_tip_inset(axes[2], inputs.tips)
    label_panels(axes, inputs)
    return fig


def make(
    params_path: str,
    raw_dir: str,
    drag_dir: str,
    collapse_dir: str,
    reports_dir: str,
    output: str,
    notebook: str,
) -> Figure:
    """Figure 6 for the shape family named in ``collapse``."""
    inputs = load(params_path, raw_dir, drag_dir, collapse_dir, reports_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
