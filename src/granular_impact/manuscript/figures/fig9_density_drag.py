"""Figure 9: int h dz of the flat intruder in both targets (inset) and divided by rho_g.

Bands: 2-sigma of int h dz from the drag stage (a delete-one-run jackknife, Student's t on the
effective degrees of freedom, 95.45 %, widened to hold the whole curve), scaled as the curve.
Shaded: the depths past the end of the shortest curve, where not every target remains and the
collapse is not tested.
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
    TARGET_COLORS,
    Series,
    draw_scaled_series,
    draw_unscaled_inset,
    scaled_layout,
    scaled_legend,
    series_table,
)

YLABEL = r"$\int h\,dz\,/\,\rho_g$ (cm$^3$)"
#: kg / (g/cm^3) = 1000 cm^3: int h dz over rho_g is a volume, drawn in cm^3.
CM3_PER_KG_CM3_G = 1000.0
#: The span of depths where the collapse is not tested: lighter than the bands it lies behind.
UNTESTED_COLOR = "0.92"


@dataclass(frozen=True)
class Inputs:
    """The drag table of each target, its grain density (g/cm^3), the intruder's slope, and
    the files read."""

    curves: dict[str, pd.DataFrame]
    density: dict[str, float]
    slope: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, drag_dir: str) -> Inputs:
    """The density family named in ``collapse``: one intruder in every target."""
    config = params.section(params_path, "collapse", CollapseConfig)
    runs = runs_table(raw_dir, ("grain_density_g_cm3",))
    family = group_runs(runs, None, config.density_slope, config.density_width_cm)
    density = dict(zip(family["target"], family["grain_density_g_cm3"], strict=False))
    paths = {
        t: drag_curve(drag_dir, t, config.density_slope, config.density_width_cm) for t in density
    }
    return Inputs(
        {t: stage_table(p, CURVE_COLUMNS, "drag table") for t, p in paths.items()},
        density,
        config.density_slope,
        [Path(raw_dir) / "runs.csv", *paths.values()],
    )


def series(inputs: Inputs) -> list[Series]:
    """Per target, in name order: its label, colour, drag table and scale rho_g (g/cm^3, as
    kg per 1000 cm^3, so that the scaled curve is in cm^3)."""
    return [
        (
            rf"{target}, $\rho_g$={inputs.density[target]:g} g/cm$^3$",
            TARGET_COLORS.get(target, "tab:gray"),
            curve,
            inputs.density[target] / CM3_PER_KG_CM3_G,
        )
        for target, curve in sorted(inputs.curves.items())
    ]


def layout() -> tuple[Figure, Axes]:
    return scaled_layout()


def draw_collapse(ax: Axes, drawn: list[Series]) -> None:
    """(main) int h dz / rho_g of every target with its 2-sigma band."""
    draw_scaled_series(ax, drawn, YLABEL)


def draw_untested(ax: Axes, inputs: Inputs) -> None:
    """(main) A light gray span from the end of the shortest curve to the end of the longest,
    labelled with the targets that remain there: one target's curve alone tests no collapse,
    and its shape there is no result of the scaling."""
    ends = series_table(series(inputs)).assign(target=sorted(inputs.curves))
    start, stop = float(ends["z_cm"].iloc[0]), float(ends["z_max_cm"].max())
    if stop <= start:
        return
    ax.axvspan(start, stop, color=UNTESTED_COLOR, lw=0, zorder=0, gid="untested")
    left = " and ".join(ends.loc[ends["z_max_cm"] > start, "target"])
    ax.text(
        0.5 * (start + stop),
        0.97,
        f"{left}\nonly",
        transform=ax.get_xaxis_transform(),  # x in cm, y in axes fractions
        ha="center",
        va="top",
        fontsize=6,
        color="0.35",
    )


def draw_inset(ax: Axes, drawn: list[Series]) -> Axes:
    """(inset) int h dz as measured, where no curve or band of the main panel passes."""
    return draw_unscaled_inset(ax, drawn)


def label(ax: Axes, inputs: Inputs) -> None:
    """The legend above the panel, titled with the intruder's slope."""
    scaled_legend(ax, f"$s$={inputs.slope:g}")


def draw(inputs: Inputs) -> Figure:
    """The figure, step by step (the notebook makes the same calls)."""
    drawn = series(inputs)
    fig, ax = layout()
    draw_collapse(ax, drawn)
    draw_untested(ax, inputs)
    label(ax, inputs)
    draw_inset(ax, drawn)
    return fig


def make(params_path: str, raw_dir: str, drag_dir: str, output: str, notebook: str) -> Figure:
    """Figure 9 for the density family named in ``collapse``."""
    inputs = load(params_path, raw_dir, drag_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
