"""Figure 7: int h dz of one cone at three widths (inset) and scaled by w^2 (main panel)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from .. import params
from .common import COLUMN_IN, drag_curve, figure, group_runs, save

WIDTH_COLORS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]


def draw(curves: dict[float, pd.DataFrame], target: str, slope: float) -> Figure:
    """``curves``: the drag table of each width (cm)."""
    fig, axes = figure(COLUMN_IN, 2.8)
    ax = axes[0, 0]
    inset = ax.inset_axes([0.58, 0.1, 0.38, 0.4])
    for (w, curve), color in zip(sorted(curves.items()), WIDTH_COLORS, strict=False):
        ax.plot(curve["z_cm"], curve["int_h_kg"] / w**2, color=color, label=f"$w$={w:g} cm")
        inset.plot(curve["z_cm"], curve["int_h_kg"], color=color)
    ax.set(xlabel="$z$ (cm)", ylabel=r"$\int h\,dz\,/\,w^2$ (kg/cm$^2$)")
    ax.legend(frameon=False, loc="upper left")
    ax.set_title(f"$s$={slope:g} into {target}", fontsize=7)
    inset.set_xlabel("$z$ (cm)", fontsize=6, labelpad=1)
    inset.set_ylabel(r"$\int h\,dz$ (kg)", fontsize=6, labelpad=1)
    inset.tick_params(labelsize=5)
    return fig


def make(params_path: str, raw_dir: str, drag_dir: str, output: str, notebook: str) -> Figure:
    """Figure 7 for the width family named in ``collapse``."""
    config = params.load(params_path).collapse
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    family = group_runs(runs, config.width_target, config.width_slope, None)
    paths = {
        w: drag_curve(drag_dir, config.width_target, config.width_slope, w)
        for w in sorted(family["width_cm"].unique())
    }
    fig = draw(
        {w: pd.read_csv(p) for w, p in paths.items()}, config.width_target, config.width_slope
    )
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", *paths.values()])
    return fig
