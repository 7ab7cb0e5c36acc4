"""Figure 5: from K(z) of single drops to the pair ratio K_p, int h dz and h(z)."""

from __future__ import annotations

from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import drag_curve, events, group_runs
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    band,
    figure,
    panel_label,
    slope_color,
    slope_norm,
)


def draw(group: pd.DataFrame, pairs: pd.DataFrame, curve: pd.DataFrame, kp_cutoff: float) -> Figure:
    """``group``: events of one intruder in one target; ``pairs`` and ``curve``: the drag stage's
    pair table (``pairs/<group>.csv``) and curve (``<group>.csv``) of it."""
    k_i = group["K_i_J"].to_numpy()
    z_cm = pairs["z_cm"]
    # In the order of the figure's own sorted runs, so that the PDF does not depend on the row
    # order of runs.csv (run ids hold no spaces).
    by_pair = {frozenset(c.split()[1:]): c for c in pairs.columns if c.startswith("K_p ")}
    kp_columns = [
        by_pair[frozenset(pair)]
        for pair in combinations(group["run"], 2)
        if frozenset(pair) in by_pair
    ]
    fig, axes = figure(COLUMN_IN, 6.0, nrows=3, sharex=True)
    ax_kp, ax_int, ax_h = axes[:, 0]
    for column in kp_columns:
        ax_kp.plot(z_cm, pairs[column], color="0.55", lw=0.3, zorder=0)
    band(ax_kp, curve["z_cm"], curve["kp_pairs_mean"], curve["kp_pairs_std"], label="mean of pairs")
    ax_kp.plot(curve["z_cm"], curve["kp"], "--", color="tab:blue", label="least-squares $K_p$")
    ax_kp.axhline(kp_cutoff, color="black", lw=0.5, ls=":")
    ax_kp.set(ylabel="$K_p$", ylim=(0.0, 1.05))
    ax_kp.legend(frameon=False, loc="lower left", fontsize=6)
    inset = ax_kp.inset_axes([0.55, 0.5, 0.42, 0.42])
    norm = slope_norm(np.log(k_i))
    for run, k in zip(group["run"], k_i, strict=True):
        inset.plot(z_cm, pairs[f"K_J {run}"], color=slope_color(np.log(k), norm), lw=0.7)
    inset.set_xlabel("$z$ (cm)", fontsize=6, labelpad=1)
    inset.set_ylabel("$K$ (J)", fontsize=6, labelpad=1)
    inset.tick_params(labelsize=5)
    band(ax_int, curve["z_cm"], curve["int_h_kg"], curve["int_h_std_kg"])
    ax_int.set_ylabel(r"$\int h\,dz$ (kg)")
    ax_h.plot(curve["z_cm"], curve["h_kg_m"], color="black")
    ax_h.set(xlabel="$z$ (cm)", ylabel="$h$ (kg/m)")
    ax_h.set_ylim(0.0, None)
    first = group.iloc[0]
    ax_kp.set_title(
        f"$s$={first['slope']:g}, $w$={first['width_cm']:g} cm into {first['target']}, "
        f"{len(group)} drops, {len(kp_columns)} pairs",
        fontsize=7,
    )
    for ax, letter in zip(axes[:, 0], "abc", strict=True):
        panel_label(ax, letter, "lower right")
    return fig


def make(
    params_path: str, raw_dir: str, kin_dir: str, drag_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 5 for the intruder named in ``figures``."""
    config = params.load(params_path)
    chosen = config.figures
    group = group_runs(
        events(raw_dir, kin_dir), chosen.pairs_target, chosen.pairs_slope, chosen.pairs_width_cm
    )
    intruder = (chosen.pairs_target, chosen.pairs_slope, chosen.pairs_width_cm)
    curve_path = drag_curve(drag_dir, *intruder)
    pairs_path = drag_curve(drag_dir, *intruder, pairs=True)
    fig = draw(group, pd.read_csv(pairs_path), pd.read_csv(curve_path), config.drag.kp_cutoff)
    inputs = [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv", curve_path, pairs_path]
    save(fig, output, notebook, inputs)
    return fig
