"""Figure 5: from K(z) of single drops to the pair ratio K_p, int h dz and h(z).

Bands: (a) the pairs' K_p, mean +- one standard deviation over the pairs (the reference's way of
showing them); (b, c) int h dz and h(z) with their 2-sigma bands from the drag stage (a
delete-one-run jackknife, Student's t on the effective degrees of freedom, 95.45 %, widened to
hold the whole curve).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.analysis.config import DragConfig
from granular_impact.manuscript.config import FiguresConfig
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import (
    CURVE_COLUMNS,
    drag_curve,
    events,
    group_runs,
    stage_table,
)
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    band,
    clear_inset,
    figure,
    panel_label,
    slope_color,
    slope_norm,
)

#: (c)'s axis reaches this many times the largest h: the band near the curve's end, where few
#: runs remain, can be ten times the signal and would flatten the curve into the axis.
H_AXIS_FACTOR = 2.5
#: What panels (a) to (c) draw of the drag table, besides ``CURVE_COLUMNS``.
PAIR_CURVE_COLUMNS = ("kp_pairs_mean", "kp_pairs_std", "kp", "h_kg_m", "h_band_kg_m")


@dataclass(frozen=True)
class Inputs:
    """What figure 5 draws: the group's events, its pair table and curve, and the files read."""

    group: pd.DataFrame
    pairs: pd.DataFrame
    curve: pd.DataFrame
    kp_cutoff: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, kin_dir: str, drag_dir: str) -> Inputs:
    """The runs of the intruder named in ``figures`` and the drag stage's tables of it."""
    chosen = params.section(params_path, "figures", FiguresConfig)
    kp_cutoff = params.section(params_path, "drag", DragConfig).kp_cutoff
    intruder = (chosen.pairs_target, chosen.pairs_slope, chosen.pairs_width_cm)
    group = group_runs(events(raw_dir, kin_dir), *intruder)
    curve_path = drag_curve(drag_dir, *intruder)
    pairs_path = drag_curve(drag_dir, *intruder, pairs=True)
    paths = [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv", curve_path, pairs_path]
    return Inputs(
        group,
        stage_table(pairs_path, ("z_cm",), "pair table"),
        stage_table(curve_path, (*CURVE_COLUMNS, *PAIR_CURVE_COLUMNS), "drag table"),
        kp_cutoff,
        paths,
    )


def pair_columns(inputs: Inputs) -> list[str]:
    """The pair table's K_p columns in the order of the figure's own sorted runs, so that the
    PDF does not depend on the row order of runs.csv (run ids hold no spaces)."""
    by_pair = {frozenset(c.split()[1:]): c for c in inputs.pairs.columns if c.startswith("K_p ")}
    return [
        by_pair[frozenset(pair)]
        for pair in combinations(inputs.group["run"], 2)
        if frozenset(pair) in by_pair
    ]


def layout() -> tuple[Figure, np.ndarray]:
    """Three panels over a shared depth axis."""
    fig, axes = figure(COLUMN_IN, 6.0, nrows=3, sharex=True)
    return fig, axes[:, 0]


def draw_pairs(ax: Axes, inputs: Inputs) -> None:
    """(a) Every pair's K_p (gray), their mean and spread, the least-squares K_p, the cutoff."""
    curve = inputs.curve
    columns = pair_columns(inputs)
    for column in columns:
        ax.plot(inputs.pairs["z_cm"], inputs.pairs[column], color="0.55", lw=0.3, zorder=0)
    band(ax, curve["z_cm"], curve["kp_pairs_mean"], curve["kp_pairs_std"], label="mean of pairs")
    ax.plot(curve["z_cm"], curve["kp"], "--", color="tab:blue", label="least-squares $K_p$")
    ax.axhline(inputs.kp_cutoff, color="black", lw=0.5, ls=":")
    end = float(curve["z_cm"].iloc[-1])
    # At the left, where every K_p is still near 1: the line is read where no curve crosses it.
    ax.text(0.02 * end, inputs.kp_cutoff, f"cutoff {inputs.kp_cutoff:g}", fontsize=6, va="bottom")
    ax.set(ylabel="$K_p$", ylim=(0.0, 1.05), xlim=(0.0, 1.02 * end))
    # Above the pair lines (all start at 1) and left of the inset.
    ax.legend(frameon=False, loc="upper left", bbox_to_anchor=(0.08, 1.0), fontsize=6)
    first = inputs.group.iloc[0]
    ax.set_title(
        f"$s$={first['slope']:g}, $w$={first['width_cm']:g} cm into {first['target']}, "
        f"{len(inputs.group)} drops, {len(columns)} pairs",
        fontsize=7,
    )


def draw_energies_inset(ax: Axes, inputs: Inputs) -> Axes:
    """(a, inset) K(z) of every drop, coloured by ln K_i, where no pair curve passes."""
    k_i = inputs.group["K_i_J"].to_numpy()
    inset = clear_inset(ax, 0.4, 0.4, ["upper right", "lower right"])
    norm = slope_norm(np.log(k_i))
    for run, k in zip(inputs.group["run"], k_i, strict=True):
        energy = inputs.pairs[f"K_J {run}"]
        inset.plot(inputs.pairs["z_cm"], energy, color=slope_color(np.log(k), norm), lw=0.7)
    inset.set_xlabel("$z$ (cm)", fontsize=6, labelpad=1)
    inset.set_ylabel("$K$ (J)", fontsize=6, labelpad=1)
    # Inside, top right, where every K(z) has fallen: above the inset it would meet the panel's
    # frame. The precision is the one the text gives the campaign's energies.
    inset.text(
        0.97,
        0.95,
        f"colour: $K_i$,\n{k_i.min():.2f} (dark) to {k_i.max():.1f} J",
        transform=inset.transAxes,
        ha="right",
        va="top",
        fontsize=5,
    )
    inset.tick_params(labelsize=5, pad=1.5)
    return inset


def draw_integral(ax: Axes, curve: pd.DataFrame) -> None:
    """(b) int h dz with its 2-sigma band, down to where the drag stage ended it."""
    band(ax, curve["z_cm"], curve["int_h_kg"], curve["int_h_band_kg"])
    ax.set_ylabel(r"$\int h\,dz$ (kg)")
    ax.set_ylim(0.0, None)


def draw_drag(ax: Axes, curve: pd.DataFrame) -> None:
    """(c) h(z) with its 2-sigma band."""
    band(ax, curve["z_cm"], curve["h_kg_m"], curve["h_band_kg_m"])
    ax.set(xlabel="$z$ (cm)", ylabel="$h$ (kg/m)")
    ax.set_ylim(0.0, H_AXIS_FACTOR * float(curve["h_kg_m"].max()))


def label_panels(axes: np.ndarray) -> None:
    for ax, letter, corner in zip(
        axes, "abc", ["upper left", "lower right", "lower right"], strict=True
    ):
        panel_label(ax, letter, corner)


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    fig, axes = layout()
    draw_pairs(axes[0], inputs)
    draw_energies_inset(axes[0], inputs)
    draw_integral(axes[1], inputs.curve)
    draw_drag(axes[2], inputs.curve)
    label_panels(axes)
    return fig


def make(
    params_path: str, raw_dir: str, kin_dir: str, drag_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 5 for the intruder named in ``figures``."""
    inputs = load(params_path, raw_dir, kin_dir, drag_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
