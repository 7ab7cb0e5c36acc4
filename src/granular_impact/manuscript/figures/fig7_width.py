"""Figure 7: int h dz of one cone at three widths (inset) and scaled by w^2 (main panel)."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import drag_curve, group_runs
from granular_impact.manuscript.figures.style import scaled_with_inset

WIDTH_COLORS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]


def draw(curves: dict[float, pd.DataFrame], target: str, slope: float) -> Figure:
    """``curves``: the drag table of each width (cm)."""
    series = [
        (f"$w$={w:g} cm", color, curve, w**2)
        for (w, curve), color in zip(sorted(curves.items()), WIDTH_COLORS, strict=False)
    ]
    ylabel = r"$\int h\,dz\,/\,w^2$ (kg/cm$^2$)"
    return scaled_with_inset(series, ylabel, f"$s$={slope:g} into {target}")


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
