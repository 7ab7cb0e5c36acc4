"""Figure 1: the setup from above, the collision of a cone face with a force chain, and the
silhouettes of the intruders, drawn by the geometry code the virtual experiment uses."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Ellipse, FancyArrowPatch, Polygon, Rectangle

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.geometry import Intruder
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import group_runs, runs_table
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    figure,
    panel_label,
    slope_color,
    slope_norm,
)

BODY_HEIGHT_CM = 2.5  # cylinder drawn above the tip; the real body is taller


@dataclass(frozen=True)
class Inputs:
    """The slopes of the shape family as run, their width and mass, the other widths of the
    width family and its slope, and the files read."""

    slopes: list[float]
    width_cm: float
    mass_kg: float
    widths: list[float] = field(default_factory=list)
    width_slope: float = 1.0
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str) -> Inputs:
    """The shape and width families named in ``collapse`` (as run in runs.csv)."""
    config = params.section(params_path, "collapse", CollapseConfig)
    runs = runs_table(raw_dir, ("mass_kg",))
    family = group_runs(runs, config.shape_target, None, config.shape_width_cm)
    widths = group_runs(runs, config.width_target, config.width_slope, None)["width_cm"]
    return Inputs(
        [float(s) for s in sorted(family["slope"].unique())],
        config.shape_width_cm,
        float(family["mass_kg"].iloc[0]),
        [float(w) for w in sorted(widths.unique()) if not np.isclose(w, config.shape_width_cm)],
        config.width_slope,
        [Path(raw_dir) / "runs.csv"],
    )


def shapes(inputs: Inputs) -> pd.DataFrame:
    """Per intruder of panel (c): its slope, tip length l_tip = s w / 2 and the angle theta
    between a face's normal and the velocity (cos^2 theta = 1 / (1 + s^2))."""
    intruders = [Intruder(s, inputs.width_cm, inputs.mass_kg) for s in inputs.slopes]
    return pd.DataFrame(
        {
            "slope": [i.slope for i in intruders],
            "width_cm": [i.width_cm for i in intruders],
            "tip_length_cm": [i.tip_length_cm for i in intruders],
            "theta_deg": [np.degrees(np.arctan(i.slope)) for i in intruders],
        }
    )


def layout() -> tuple[Figure, np.ndarray]:
    """Three panels in a row, the silhouettes widest."""
    fig, axes = figure(PAGE_IN, 2.0, ncols=3, gridspec_kw={"width_ratios": [1.1, 1.0, 1.9]})
    return fig, axes[0]


def _arrow(ax: Axes, start, end, **style) -> None:
    ax.add_patch(FancyArrowPatch(start, end, arrowstyle="-|>", mutation_scale=7, lw=0.8, **style))


def draw_top_view(ax: Axes) -> None:
    """(a) Camera, backlight, the bed with the intruder and the 45-degree mirror, from above.
    The bed is the reference's rectangular box, drawn in its proportions (38 x 49 cm)."""
    ax.add_patch(Rectangle((-0.78, -1.0), 1.56, 2.0, fill=False, lw=0.8))
    ax.text(0.0, -1.25, "granular bed", ha="center", fontsize=6)
    ax.add_patch(Circle((0, 0), 0.12, color="0.3"))
    # Outside the bed's box, clear of the light paths that cross it and of the panel label.
    ax.annotate(
        "intruder",
        xy=(-0.1, 0.08),
        xytext=(0.55, 1.12),
        ha="left",
        va="bottom",
        fontsize=6,
        arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.3"},
    )
    ax.add_patch(Rectangle((-0.25, -2.6), 0.5, 0.55, color="0.2"))
    ax.add_patch(Polygon([[-0.12, -2.05], [0.12, -2.05], [0.2, -1.85], [-0.2, -1.85]], color="0.4"))
    ax.text(0.35, -2.4, "high-speed\ncamera", fontsize=6, va="center")
    ax.add_patch(Rectangle((-0.6, 1.4), 1.2, 0.12, color="gold"))
    ax.text(0.0, 1.62, "backlight", ha="center", fontsize=6)
    ax.plot([0.9, 1.5], [-0.3, 0.3], color="tab:blue", lw=2.0)
    ax.text(1.55, 0.35, "mirror\n(45°)", fontsize=6)
    _arrow(ax, (0, -1.8), (0, -0.2), color="0.5", linestyle="--")
    _arrow(ax, (1.2, 0.0), (0.2, 0.0), color="0.5", linestyle="--")
    _arrow(ax, (1.2, -1.8), (1.2, -0.05), color="0.5", linestyle="--")
    ax.set(xlim=(-1.6, 2.3), ylim=(-2.8, 1.9), aspect="equal")
    ax.axis("off")


def draw_collision(ax: Axes, slope: float = 1.0) -> None:
    """(b) A cone face of slope s meets a chain of grains: the chain pushes along the face normal n,
    at the angle theta to the velocity v, with cos^2 theta = 1 / (1 + s^2)."""
    half = 1.0
    tip = slope * half
    ax.add_patch(
        Polygon(
            [[0, 0], [half, tip], [half, tip + 0.6], [-half, tip + 0.6], [-half, tip]],
            closed=True,
            color="0.6",
        )
    )
    normal = np.array([slope, -1.0]) / np.hypot(slope, 1.0)
    contact = np.array([0.5 * half, 0.5 * tip])
    chain_center = contact + 0.45 * normal
    angle = np.degrees(np.arctan2(normal[1], normal[0]))
    ax.add_patch(Ellipse(chain_center, 0.9, 0.3, angle=angle, color="tab:orange", alpha=0.8))
    for k in range(4):
        ax.add_patch(Circle(contact + (0.12 + 0.22 * k) * normal, 0.1, fill=False, lw=0.5))
    _arrow(ax, contact, contact + 0.7 * normal, color="black")
    ax.text(*(contact + 0.8 * normal + [0.05, 0.0]), r"$\hat n$")
    _arrow(ax, (-0.45, tip + 0.2), (-0.45, tip - 0.6), color="tab:red")
    ax.text(-0.4, tip - 0.55, r"$\vec v$", color="tab:red")
    ax.plot([contact[0], contact[0]], [contact[1], contact[1] - 0.6], color="black", lw=0.6, ls=":")
    # Left of the vertical, where neither the chain nor the face is drawn.
    ax.text(contact[0] - 0.1, contact[1] - 0.45, r"$\theta$", ha="right")
    # Room left of the body for the panel label, which would otherwise sit on the cone.
    ax.set(xlim=(-1.6, 1.9), ylim=(-0.8, tip + 0.8), aspect="equal")
    ax.axis("off")


def draw_silhouettes(ax: Axes, inputs: Inputs) -> None:
    """(c) Side views of the intruders, tip down, coloured by s as in the later figures: the
    shape series, then the width series' narrower intruders (labelled by their widths)."""
    slopes, width_cm, mass_kg = inputs.slopes, inputs.width_cm, inputs.mass_kg
    norm = slope_norm(slopes)
    gap = 1.0
    offset = 0.0
    for s in sorted(slopes):
        x, y = Intruder(s, width_cm, mass_kg).silhouette_cm(BODY_HEIGHT_CM)
        ax.fill(x + offset, y, color=slope_color(s, norm), lw=0.5, ec="black")
        ax.text(offset, -0.5, f"{s:g}", ha="center", va="top", fontsize=6)
        offset += width_cm + gap
    ax.text(-0.5 * width_cm - 0.3, -0.5, "$s$ =", ha="right", va="top", fontsize=6)
    if inputs.widths:
        offset += gap - 0.5 * width_cm  # a wider gap parts the width series from the shape's
        start = offset
        for w in inputs.widths:
            offset += 0.5 * w
            x, y = Intruder(inputs.width_slope, w, mass_kg).silhouette_cm(BODY_HEIGHT_CM)
            ax.fill(x + offset, y, color=slope_color(inputs.width_slope, norm), lw=0.5, ec="black")
            ax.text(offset, -0.5, f"{w:g}", ha="center", va="top", fontsize=6)
            offset += 0.5 * w + gap
        label = f"$w$ (cm), $s$={inputs.width_slope:g}"
        ax.text(0.5 * (start + offset - gap), -1.6, label, ha="center", va="top", fontsize=6)
    bar_y = BODY_HEIGHT_CM + 2.2 * width_cm / 2 + 0.6
    ax.plot([0, 1.0], [bar_y, bar_y], color="black", lw=1.2)
    ax.text(0.5, bar_y + 0.2, "1 cm", ha="center", va="bottom", fontsize=6)
    ax.set(aspect="equal")
    ax.axis("off")


def label_panels(axes: np.ndarray) -> None:
    for ax, letter in zip(axes, "abc", strict=True):
        panel_label(ax, letter)


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    fig, axes = layout()
    draw_top_view(axes[0])
    draw_collision(axes[1])
    draw_silhouettes(axes[2], inputs)
    label_panels(axes)
    return fig


def make(params_path: str, raw_dir: str, output: str, notebook: str) -> Figure:
    """Figure 1 for the shape family named in ``collapse`` (its slopes as run in runs.csv)."""
    inputs = load(params_path, raw_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
