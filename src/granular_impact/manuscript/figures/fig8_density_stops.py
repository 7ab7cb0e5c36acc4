"""Figure 8: z_stop and t_stop of the flat intruder in both targets, raw and scaled by rho_g and
rho_g^(1/2)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events, group_runs
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    TARGET_COLORS,
    TARGET_MARKERS,
    figure,
    panel_label,
)


def draw(family: pd.DataFrame, plateau_energy_j: float) -> Figure:
    """``family``: events of one intruder in every target (stopped runs are drawn)."""
    fig, axes = figure(PAGE_IN, 4.4, nrows=2, ncols=2, sharex=True)
    (ax_z, ax_zr), (ax_t, ax_tr) = axes
    for target, rows in sorted(family[family["stopped"]].groupby("target")):
        rho = float(rows["grain_density_g_cm3"].iloc[0])
        style = {
            "marker": TARGET_MARKERS.get(target, "s"),
            "color": TARGET_COLORS.get(target, "tab:gray"),
            "linestyle": "none",
            "label": rf"{target} ($\rho_g$={rho:g} g/cm$^3$)",
        }
        k = rows["K_i_J"]
        ax_z.plot(k, rows["z_stop_cm"], **style)
        ax_zr.plot(k, rows["z_stop_cm"] * rho, **style)
        ax_t.plot(k, rows["t_stop_s"], **style)
        ax_tr.plot(k, rows["t_stop_s"] * np.sqrt(rho), **style)
    for ax in (ax_t, ax_tr):
        ax.axvline(plateau_energy_j, color="0.5", lw=0.5, ls=":")
        ax.set_xlabel("$K_i$ (J)")
    for ax in axes.ravel():
        ax.set_xscale("log")
    ax_z.set_ylabel("$z_{stop}$ (cm)")
    ax_zr.set_ylabel(r"$\rho_g\,z_{stop}$ (g cm$^{-2}$)")
    ax_t.set_ylabel("$t_{stop}$ (s)")
    ax_tr.set_ylabel(r"$\rho_g^{1/2}\,t_{stop}$ (s g$^{1/2}$ cm$^{-3/2}$)")
    ax_zr.legend(frameon=False, loc="lower right")
    for ax, letter in zip(axes.ravel(), "abcd", strict=True):
        panel_label(ax, letter, "upper left" if letter in "ab" else "upper right")
    return fig


def make(params_path: str, raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 8 for the density family named in ``collapse``."""
    config = params.load(params_path).collapse
    family = group_runs(
        events(raw_dir, kin_dir), None, config.density_slope, config.density_width_cm
    )
    fig = draw(family, config.plateau_energy_j)
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv"])
    return fig
