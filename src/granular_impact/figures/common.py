"""What every figure shares: style, the colour scale of the cone slope, the one-standard-deviation
band, the input digest and a deterministic PDF writer."""

from __future__ import annotations

import hashlib
from collections.abc import Iterable
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from ..outputs import atomic_path
from ..runs import group_label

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


def mean_and_std(
    frames: list[pd.DataFrame], x: str, columns: list[str], step: float
) -> pd.DataFrame:
    """Mean and standard deviation of ``columns`` over runs, on a common grid of ``x``."""
    lo = max(frame[x].iloc[0] for frame in frames)
    hi = min(frame[x].iloc[-1] for frame in frames)
    grid = np.arange(lo, hi, step)
    out = {x: grid}
    for column in columns:
        values = np.array([np.interp(grid, f[x], f[column]) for f in frames])
        out[column] = values.mean(axis=0)
        out[f"{column}_std"] = values.std(axis=0, ddof=1) if len(frames) > 1 else 0.0 * grid
    return pd.DataFrame(out)


def events(raw_dir: str | Path, kin_dir: str | Path) -> pd.DataFrame:
    """runs.csv joined with the kinematics summary: one row per run with K_i, t_stop, z_stop."""
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    return runs.merge(pd.read_csv(Path(kin_dir) / "summary.csv"), on="run")


def group_runs(
    table: pd.DataFrame,
    target: str | None = None,
    slope: float | None = None,
    width_cm: float | None = None,
) -> pd.DataFrame:
    """The rows matching the given target, slope and width (None: any), sorted by slope, width
    and release height; an empty selection is refused with what was asked for."""
    keep = np.ones(len(table), dtype=bool)
    if target is not None:
        keep &= (table["target"] == target).to_numpy()
    if slope is not None:
        keep &= np.isclose(table["slope"], slope)
    if width_cm is not None:
        keep &= np.isclose(table["width_cm"], width_cm)
    if not keep.any():
        asked = ", ".join(
            f"{name} = {value:g}" if isinstance(value, float) else f"{name} = {value}"
            for name, value in (("target", target), ("s", slope), ("w (cm)", width_cm))
            if value is not None
        )
        raise ValueError(f"no runs with {asked} in runs.csv")
    return table[keep].sort_values(["target", "slope", "width_cm", "release_height_cm", "run"])


def drag_curve(drag_dir: str | Path, target: str, slope: float, width_cm: float) -> Path:
    """The drag stage's table of one intruder in one target; refused if the stage wrote none."""
    path = Path(drag_dir) / f"{group_label(target, slope, width_cm)}.csv"
    if not path.exists():
        raise FileNotFoundError(f"{path}: the drag stage wrote no curve for this intruder")
    return path


def input_digest(paths: Iterable[str | Path]) -> str:
    """SHA-256 over the names and bytes of the files (directories walked in sorted order)."""
    digest = hashlib.sha256()
    for root in sorted(Path(p) for p in paths):
        files = sorted(f for f in root.rglob("*") if f.is_file()) if root.is_dir() else [root]
        for path in files:
            name = path.relative_to(root.parent).as_posix()
            digest.update(name.encode() + b"\0" + path.read_bytes())
    return digest.hexdigest()


def save(fig: Figure, path: str | Path, notebook: str, inputs: Iterable[str | Path]) -> None:
    """Write the figure as a PDF without dates; its metadata names the notebook and the digest
    of the inputs, so a figure drawn from other data differs in bytes too.

    The figure leaves pyplot's list of open figures, so a notebook shows it once, as the value of
    its last line, rather than a second time when the cell ends (each costs half a second)."""
    metadata = {
        "Creator": notebook,
        "Producer": None,
        "CreationDate": None,
        "Subject": f"inputs sha256 {input_digest(inputs)}",
    }
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="pdf", metadata=metadata, bbox_inches="tight", pad_inches=0.02)
    plt.close(fig)
