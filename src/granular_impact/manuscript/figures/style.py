"""The house style of the figures: page widths, fonts, the colour scale of the cone slope, the
gray one-standard-deviation band, panel labels and the scaled-with-inset drawing that figures 7
and 9 share."""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

#: Single-column and two-column widths of a revtex4-1 page, inches.
COLUMN_IN = 3.4
PAGE_IN = 7.0
SLOPE_CMAP = "viridis"
BAND_COLOR = "0.75"
TARGET_COLORS = {"sand": "tab:red", "couscous": "black"}
TARGET_MARKERS = {"sand": "D", "couscous": "o"}

STYLE = {
    "font.size": 8,
    "axes.labelsize": 8,
    "axes.titlesize": 8,
    "legend.fontsize": 7,
    "xtick.labelsize": 7,
    "ytick.labelsize": 7,
    "lines.linewidth": 1.0,
    "lines.markersize": 3.5,
    "axes.linewidth": 0.6,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "pdf.fonttype": 42,
    "svg.hashsalt": "granular-impact",
    "path.simplify": False,
}


def figure(width_in: float, height_in: float, **grid) -> tuple[Figure, np.ndarray]:
    """A new figure in the house style with a grid of axes (``plt.subplots`` arguments)."""
    matplotlib.rcParams.update(STYLE)  # labels and legends added later read the global style
    fig, axes = plt.subplots(
        figsize=(width_in, height_in), squeeze=False, layout="constrained", **grid
    )
    return fig, axes


def slope_norm(slopes: Iterable[float]) -> Normalize:
    """The colour scale of s shared by every panel that colours by slope."""
    values = list(slopes)
    return Normalize(vmin=min(values), vmax=max(values) if max(values) > min(values) else 1.0)


def slope_color(slope: float, norm: Normalize) -> tuple[float, ...]:
    return matplotlib.colormaps[SLOPE_CMAP](norm(slope))


def slope_colorbar(fig: Figure, axes, norm: Normalize) -> None:
    """A colour bar labelled s beside ``axes``."""
    mappable = matplotlib.cm.ScalarMappable(norm=norm, cmap=SLOPE_CMAP)
    bar = fig.colorbar(mappable, ax=axes, pad=0.02, fraction=0.05)
    bar.set_label("$s$")


def band(ax: Axes, x: np.ndarray, mean: np.ndarray, std: np.ndarray, **line) -> None:
    """A curve with its gray band of one standard deviation."""
    ax.fill_between(x, mean - std, mean + std, color=BAND_COLOR, linewidth=0, zorder=1)
    ax.plot(x, mean, zorder=2, **{"color": "black", **line})


def scaled_with_inset(
    series: list[tuple[str, str, pd.DataFrame, float]], ylabel: str, title: str
) -> Figure:
    """int h dz of each (label, colour, drag table, scale) divided by its scale (main panel) and
    unscaled (inset): a collapse and what it collapses."""
    fig, axes = figure(COLUMN_IN, 2.8)
    ax = axes[0, 0]
    inset = ax.inset_axes([0.58, 0.1, 0.38, 0.4])
    for label, color, curve, scale in series:
        ax.plot(curve["z_cm"], curve["int_h_kg"] / scale, color=color, label=label)
        inset.plot(curve["z_cm"], curve["int_h_kg"], color=color)
    ax.set(xlabel="$z$ (cm)", ylabel=ylabel)
    ax.legend(frameon=False, loc="upper left")
    ax.set_title(title, fontsize=7)
    inset.set_xlabel("$z$ (cm)", fontsize=6, labelpad=1)
    inset.set_ylabel(r"$\int h\,dz$ (kg)", fontsize=6, labelpad=1)
    inset.tick_params(labelsize=5)
    return fig


def panel_label(ax: Axes, letter: str, corner: str = "upper left") -> None:
    """(a), (b), ... in a corner of the panel."""
    vertical, horizontal = corner.split()
    x = 0.03 if horizontal == "left" else 0.97
    y = 0.95 if vertical == "upper" else 0.05
    va = "top" if vertical == "upper" else "bottom"
    ax.text(x, y, f"({letter})", transform=ax.transAxes, va=va, ha=horizontal)
