"""Figure 6: int h dz of the cone family, raw, scaled by (1 + s^2), and with the tip term."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.analysis.collapse import tip_factor
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import drag_curve, group_runs
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    figure,
    panel_label,
    slope_color,
    slope_colorbar,
    slope_norm,
)


def draw(
    curves: dict[float, pd.DataFrame], tips: pd.DataFrame, target: str, width_cm: float
) -> Figure:
    """``curves``: the drag table of each slope; ``tips``: the collapse stage's tip terms."""
    norm = slope_norm(curves)
    tip_rows = tips.set_index("slope")
    fig, axes = figure(COLUMN_IN, 6.0, nrows=3, sharex=True)
    ax_raw, ax_scaled, ax_tip = axes[:, 0]
    for s, curve in sorted(curves.items()):
        color = slope_color(s, norm)
        z, y = curve["z_cm"], curve["int_h_kg"]
        row = tip_rows.loc[s]
        ax_raw.plot(z, y, color=color)
        ax_scaled.plot(z, y * (1 + s * s), color=color)
        ax_tip.plot(z, y * tip_factor(s, row["h_side_kg_m"], row["h_tip_kg_m"]), color=color)
    ax_raw.set_ylabel(r"$\int h\,dz$ (kg)")
    ax_scaled.set_ylabel(r"$(1+s^2)\int h\,dz$ (kg)")
    ax_tip.set_ylabel(r"$\frac{1+s^2}{1+h_{tip}/h_{side}}\int h\,dz$ (kg)")
    ax_tip.set_xlabel("$z$ (cm)")
    ax_raw.set_title(f"{target}, $w$={width_cm:g} cm", fontsize=7)
    for ax, letter in zip(axes[:, 0], "abc", strict=True):
        panel_label(ax, letter, "upper left")
    slope_colorbar(fig, axes, norm)
    return fig


def make(
    params_path: str, raw_dir: str, drag_dir: str, collapse_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 6 for the shape family named in ``collapse``."""
    config = params.load(params_path).collapse
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    family = group_runs(runs, config.shape_target, None, config.shape_width_cm)
    paths = {
        s: drag_curve(drag_dir, config.shape_target, s, config.shape_width_cm)
        for s in sorted(family["slope"].unique())
    }
    tips = Path(collapse_dir) / "tip.csv"
    curves = {s: pd.read_csv(p) for s, p in paths.items()}
    fig = draw(curves, pd.read_csv(tips), config.shape_target, config.shape_width_cm)
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", *paths.values(), tips])
    return fig
