"""The house style of the figures: page widths, fonts, the colour scale of the cone slope, the
gray band, insets placed clear of the data, panel labels and the scaled-with-inset drawing that
figures 7 and 9 share."""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import BoundaryNorm, ListedColormap, Normalize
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
    """A new figure in the house style with a grid of axes (``plt.subplots`` arguments).

    The figure is released from pyplot at once: a notebook that draws it panel by panel, a cell
    each, shows it where it asks (``fig`` on a cell's last line) and never half-built at the end
    of a cell. Drawing a half-built figure would leave the constrained layout where it settled
    for the first panels, and the saved PDF would differ in its last digits from ``make``'s."""
    matplotlib.rcParams.update(STYLE)  # labels and legends added later read the global style
    fig, axes = plt.subplots(
        figsize=(width_in, height_in), squeeze=False, layout="constrained", **grid
    )
    plt.close(fig)
    return fig, axes


def slope_norm(slopes: Iterable[float]) -> Normalize:
    """The colour scale of s shared by every panel that colours by slope."""
    values = list(slopes)
    return Normalize(vmin=min(values), vmax=max(values) if max(values) > min(values) else 1.0)


def slope_color(slope: float, norm: Normalize) -> tuple[float, ...]:
    return matplotlib.colormaps[SLOPE_CMAP](norm(slope))


def slope_colorbar(fig: Figure, axes, slopes: Iterable[float]) -> None:
    """A colour bar labelled s beside ``axes``, one block per slope drawn: the slopes are a few
    discrete values, and a continuous bar makes neighbours (1.4, 1.7) look alike."""
    values = sorted(set(slopes))
    norm = slope_norm(values)
    colours = ListedColormap([slope_color(s, norm) for s in values])
    edges = np.arange(len(values) + 1) - 0.5
    mappable = matplotlib.cm.ScalarMappable(norm=BoundaryNorm(edges, len(values)), cmap=colours)
    # Long and thin (aspect): the bar spans every panel of a column figure too.
    bar = fig.colorbar(
        mappable, ax=axes, pad=0.02, fraction=0.05, aspect=50, ticks=range(len(values))
    )
    bar.ax.set_yticklabels([f"{s:g}" for s in values])
    bar.ax.tick_params(length=0)
    bar.set_label("$s$")


def band(ax: Axes, x, mean, half_width, **line) -> None:
    """A curve with its gray band of ``half_width`` either side (the caller says which band)."""
    ax.fill_between(
        x, mean - half_width, mean + half_width, color=BAND_COLOR, linewidth=0, zorder=1
    )
    ax.plot(x, mean, zorder=2, **{"color": "black", **line})


#: Corners an inset may take, in axes fractions (x0, y0) for a given width and height.
CORNERS = {
    "upper right": lambda w, h: (0.97 - w, 0.95 - h),
    "lower right": lambda w, h: (0.97 - w, 0.13),
    "upper left": lambda w, h: (0.20, 0.95 - h),
    "lower left": lambda w, h: (0.20, 0.13),
}


def data_points(ax: Axes) -> np.ndarray:
    """Every plotted vertex of ``ax`` (lines, markers, bands, error bars) in axes fractions."""
    ax.autoscale_view()
    parts = [line.get_xydata() for line in ax.get_lines()]
    parts += [path.vertices for c in ax.collections for path in c.get_paths()]
    points = np.concatenate(
        [np.asarray(p, float).reshape(-1, 2) for p in parts] or [np.empty((0, 2))]
    )
    points = points[np.isfinite(points).all(axis=1)]
    to_axes = ax.transData + ax.transAxes.inverted()
    return to_axes.transform(points)


#: The step, in fractions of its size, by which an inset shrinks in search of a clear corner.
SHRINK_STEP = 0.05


def clear_inset(
    ax: Axes, width: float, height: float, corners: Iterable[str], smallest: float = 1.0
) -> Axes:
    """An inset of ``width`` x ``height`` (axes fractions) in the first of ``corners`` where
    no plotted point of ``ax`` lies under it, shrunk (keeping its aspect, by ``SHRINK_STEP``)
    down to ``smallest`` times its size while no corner is clear; if none is clear even then,
    the first corner at full size, with the y range widened until it is. Tick labels of the
    inset sit inside it (margins of the corners), so they cover nothing either."""
    corners = list(corners)
    points = data_points(ax)
    steps = int(round((1.0 - smallest) / SHRINK_STEP))
    for scale in 1.0 - SHRINK_STEP * np.arange(steps + 1):
        w, h = scale * width, scale * height
        for corner in corners:
            x0, y0 = CORNERS[corner](w, h)
            if not _covers(points, x0, y0, w, h):
                return ax.inset_axes([x0, y0, w, h])
    x0, y0 = CORNERS[corners[0]](width, height)
    lo, hi = ax.get_ylim()
    for _ in range(50):
        if not _covers(data_points(ax), x0, y0, width, height):
            break
        span = hi - lo
        lo, hi = (lo, hi + 0.1 * span) if y0 > 0.5 - height / 2 else (lo - 0.1 * span, hi)
        ax.set_ylim(lo, hi)
    return ax.inset_axes([x0, y0, width, height])


#: What an inset takes beyond its own box, in axes fractions: its tick and axis labels on the
#: left and below, a small gap elsewhere. On the left, five-character tick labels ("0.050") and
#: the y label of a column figure take about 0.17 (measured on figure 7): a left corner starts
#: beyond that, so the labels stay off the main panel's spine and ticks.
INSET_MARGINS = {"left": 0.19, "bottom": 0.12, "right": 0.02, "top": 0.02}


def inset_footprint(x0: float, y0: float, width: float, height: float) -> tuple[float, ...]:
    """The box (x0, y0, x1, y1) an inset with its labels covers, in axes fractions."""
    m = INSET_MARGINS
    return (x0 - m["left"], y0 - m["bottom"], x0 + width + m["right"], y0 + height + m["top"])


def _covers(points: np.ndarray, x0: float, y0: float, width: float, height: float) -> bool:
    left, bottom, right, top = inset_footprint(x0, y0, width, height)
    inside = (
        (points[:, 0] >= left)
        & (points[:, 0] <= right)
        & (points[:, 1] >= bottom)
        & (points[:, 1] <= top)
    )
    return bool(inside.any())


#: One curve of figures 7 and 9: its legend label, colour, drag table and the scale int h dz is
#: divided by.
Series = tuple[str, str, pd.DataFrame, float]


def series_table(series: list[Series]) -> pd.DataFrame:
    """Per series: its scale, the deepest z of its curve, and int h dz as measured and divided
    by the scale at the deepest z that every curve reaches (a collapse brings the last column
    together)."""
    curves = [curve.dropna(subset=["int_h_kg"]) for _, _, curve, _ in series]
    depth = min(float(curve["z_cm"].iloc[-1]) for curve in curves)
    at_depth = [float(np.interp(depth, curve["z_cm"], curve["int_h_kg"])) for curve in curves]
    return pd.DataFrame(
        {
            "label": [label for label, _, _, _ in series],
            "scale": [scale for _, _, _, scale in series],
            "z_max_cm": [float(curve["z_cm"].iloc[-1]) for curve in curves],
            "z_cm": depth,
            "int_h_kg": at_depth,
            "int_h_scaled": [
                value / scale for value, (_, _, _, scale) in zip(at_depth, series, strict=True)
            ],
        }
    )


def scaled_layout() -> tuple[Figure, Axes]:
    """The one panel of a scaled-with-inset figure."""
    fig, axes = figure(COLUMN_IN, 3.0)
    return fig, axes[0, 0]


#: A band is drawn while its half width is at most this fraction of its curve.
READABLE_BAND = 0.5


def readable_depths(value: np.ndarray, half: np.ndarray, limit: float = READABLE_BAND) -> int:
    """How many depths of a band to draw: up to where, past its narrowest relative width, it
    first exceeds ``limit`` of the value. Beyond, where few runs remain, seven such bands
    overlap into one gray area and hide the curves they belong to."""
    with np.errstate(invalid="ignore", divide="ignore"):
        relative = np.where(value > 0, half / value, np.nan)
    if not np.isfinite(relative).any():
        return 0
    past = np.arange(value.size) >= np.nanargmin(relative)
    wide = past & ~(relative <= limit)
    return int(np.argmax(wide)) if wide.any() else value.size


def draw_scaled_series(ax: Axes, series: list[Series], ylabel: str) -> None:
    """int h dz of each series divided by its scale, with its 2-sigma band in its colour where
    it is readable (``readable_depths``)."""
    for label, color, curve, scale in series:
        y = curve["int_h_kg"].to_numpy() / scale
        half = curve["int_h_band_kg"].to_numpy() / scale
        z = curve["z_cm"].to_numpy()
        shown = readable_depths(y, half)
        ax.fill_between(
            z[:shown], (y - half)[:shown], (y + half)[:shown], color=color, alpha=0.2, lw=0
        )
        ax.plot(z, y, color=color, label=label)
    ax.set(xlabel="$z$ (cm)", ylabel=ylabel)
    ax.set_ylim(0.0, None)


def scaled_legend(ax: Axes, title: str) -> None:
    """The legend above the panel, in one row (up to three entries a row, read left to right),
    under ``title``."""
    handles, labels = ax.get_legend_handles_labels()
    columns = min(len(labels), 3)
    # matplotlib fills a legend column by column: reorder so that its rows read in order.
    order = [i for c in range(columns) for i in range(c, len(labels), columns)]
    ax.legend(
        [handles[i] for i in order],
        [labels[i] for i in order],
        frameon=False,
        loc="lower left",
        bbox_to_anchor=(0.0, 1.0),
        ncols=columns,
        title=title,
        fontsize=6,
        title_fontsize=7,
        borderaxespad=0.2,
    )


def draw_unscaled_inset(ax: Axes, series: list[Series]) -> Axes:
    """int h dz of each series as measured, in an inset where no curve or band of ``ax``
    passes."""
    inset = clear_inset(ax, 0.36, 0.36, ["upper left", "lower right"])
    for _, color, curve, _ in series:
        inset.plot(curve["z_cm"], curve["int_h_kg"], color=color)
    inset.set_xlabel("$z$ (cm)", fontsize=6, labelpad=1)
    inset.set_ylabel(r"$\int h\,dz$ (kg)", fontsize=6, labelpad=2)
    inset.tick_params(labelsize=5, pad=1.5)
    inset.yaxis.set_major_locator(matplotlib.ticker.MaxNLocator(3))
    return inset


def scaled_with_inset(series: list[Series], ylabel: str, title: str) -> Figure:
    """int h dz of each (label, colour, drag table, scale) divided by its scale, with its 2-sigma
    band (main panel), and unscaled (inset): a collapse and what it collapses. The legend sits
    above the panel and the inset where no curve or band passes."""
    fig, ax = scaled_layout()
    draw_scaled_series(ax, series, ylabel)
    scaled_legend(ax, title)
    draw_unscaled_inset(ax, series)
    return fig


def panel_label(ax: Axes, letter: str, corner: str = "upper left") -> None:
    """(a), (b), ... in a corner of the panel."""
    vertical, horizontal = corner.split()
    x = 0.03 if horizontal == "left" else 0.97
    y = 0.95 if vertical == "upper" else 0.05
    va = "top" if vertical == "upper" else "bottom"
    ax.text(x, y, f"({letter})", transform=ax.transAxes, va=va, ha=horizontal)
