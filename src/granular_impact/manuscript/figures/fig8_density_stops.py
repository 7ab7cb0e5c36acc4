"""Figure 8: z_stop and t_stop of the flat intruder in both targets, raw and scaled by rho_g and
rho_g^(1/2).

Error bars: one standard deviation of z_stop and t_stop over the repeatability series (the same
drop repeated, figure 2), as a fraction of each value, scaled as the value.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events, group_runs, repeat_scatter
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    TARGET_COLORS,
    TARGET_MARKERS,
    figure,
    panel_label,
)


def draw(family: pd.DataFrame, scatter: dict[str, float], plateau_energy_j: float) -> Figure:
    """``family``: events of one intruder in every target (stopped runs are drawn); ``scatter``:
    the relative error bar of ``z_stop_cm`` and ``t_stop_s`` (``selection.repeat_scatter``)."""
    fig, axes = figure(PAGE_IN, 4.4, nrows=2, ncols=2, sharex=True)
    (ax_z, ax_zr), (ax_t, ax_tr) = axes
    for target, rows in sorted(family[family["stopped"]].groupby("target")):
        rho = float(rows["grain_density_g_cm3"].iloc[0])
        style = {
            "marker": TARGET_MARKERS.get(target, "s"),
            "color": TARGET_COLORS.get(target, "tab:gray"),
            "linestyle": "none",
            "capsize": 1.5,
            "lw": 0.6,
            "label": rf"{target} ($\rho_g$={rho:g} g/cm$^3$)",
        }
        k, z, t = rows["K_i_J"], rows["z_stop_cm"], rows["t_stop_s"]
        dz, dt = scatter["z_stop_cm"] * z, scatter["t_stop_s"] * t
        ax_z.errorbar(k, z, yerr=dz, **style)
        ax_zr.errorbar(k, z * rho, yerr=dz * rho, **style)
        ax_t.errorbar(k, t, yerr=dt, **style)
        ax_tr.errorbar(k, t * np.sqrt(rho), yerr=dt * np.sqrt(rho), **style)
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
    table = events(raw_dir, kin_dir)
    family = group_runs(table, None, config.density_slope, config.density_width_cm)
    fig = draw(family, repeat_scatter(table, ["z_stop_cm", "t_stop_s"]), config.plateau_energy_j)
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv"])
    return fig
