"""Figure 7: int h dz of one cone at three widths (inset) and scaled by w^2 (main panel).

Bands: 2-sigma of int h dz from the drag stage (a delete-one-run jackknife, Student's t on the
effective degrees of freedom, 95.45 %, widened to hold the whole curve), scaled as the curve.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact import params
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
    Series,
    draw_scaled_series,
    draw_unscaled_inset,
    scaled_layout,
    scaled_legend,
)

WIDTH_COLORS = ["tab:red", "tab:blue", "tab:green", "tab:purple", "tab:orange"]
YLABEL = r"$\int h\,dz\,/\,w^2$ (kg/cm$^2$)"


@dataclass(frozen=True)
class Inputs:
    """The drag table of each width (cm) of the width family, its target and slope, and the
    files read."""

    curves: dict[float, pd.DataFrame]
    target: str
    slope: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, drag_dir: str) -> Inputs:
    """The width family named in ``collapse``: every width of its cone in its target."""
    config = params.section(params_path, "collapse", CollapseConfig)
    runs = runs_table(raw_dir)
    family = group_runs(runs, config.width_target, config.width_slope, None)
    paths = {
        float(w): drag_curve(drag_dir, config.width_target, config.width_slope, w)
        for w in sorted(family["width_cm"].unique())
    }
    return Inputs(
        {w: stage_table(p, CURVE_COLUMNS, "drag table") for w, p in paths.items()},
        config.width_target,
        config.width_slope,
        [Path(raw_dir) / "runs.csv", *paths.values()],
    )


def series(inputs: Inputs) -> list[Series]:
    """Per width, narrowest first: its label, colour, drag table and scale w^2 (cm^2)."""
    return [
        (f"$w$={w:g} cm", color, curve, w**2)
        for (w, curve), color in zip(sorted(inputs.curves.items()), WIDTH_COLORS, strict=False)
    ]


def layout() -> tuple[Figure, Axes]:
    return scaled_layout()


def draw_collapse(ax: Axes, drawn: list[Series]) -> None:
    """(main) int h dz / w^2 of every width with its 2-sigma band."""
    draw_scaled_series(ax, drawn, YLABEL)


def draw_inset(ax: Axes, drawn: list[Series]) -> Axes:
    """(inset) int h dz as measured, where no curve or band of the main panel passes."""
    return draw_unscaled_inset(ax, drawn)


def label(ax: Axes, inputs: Inputs) -> None:
    """The legend above the panel, titled with the cone and its target."""
    scaled_legend(ax, f"$s$={inputs.slope:g} into {inputs.target}")


def draw(inputs: Inputs) -> Figure:
    """The figure, step by step (the notebook makes the same calls)."""
    drawn = series(inputs)
    fig, ax = layout()
    draw_collapse(ax, drawn)
    label(ax, inputs)
    draw_inset(ax, drawn)
    return fig


def make(params_path: str, raw_dir: str, drag_dir: str, output: str, notebook: str) -> Figure:
    """Figure 7 for the width family named in ``collapse``."""
    inputs = load(params_path, raw_dir, drag_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
