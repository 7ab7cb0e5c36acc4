"""Figure 2: z(t), v(t) and a(t) of repeated drops, mean and one standard deviation."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import mean_and_std, repeated_runs
from granular_impact.manuscript.figures.style import COLUMN_IN, band, figure, panel_label

QUANTITIES = [
    ("z_cm", "$z$ (cm)"),
    ("v_m_s", r"$\dot z$ (m/s)"),
    ("a_m_s2", r"$\ddot z$ (m/s$^2$)"),
]


@dataclass(frozen=True)
class Inputs:
    """The runs of the repeatability series, their kinematics, the camera's frame rate and the
    files read."""

    chosen: pd.DataFrame
    kinematics: dict[str, pd.DataFrame]
    frame_rate_hz: float
    paths: list[Path] = field(default_factory=list)


def load(raw_dir: str, kin_dir: str) -> Inputs:
    """The repeatability series of runs.csv and each of its drops' kinematics (t = 0 at the
    drop's impact)."""
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    chosen = repeated_runs(runs)
    files = [Path(kin_dir) / f"{run}.csv" for run in chosen["run"]]
    return Inputs(
        chosen,
        {run: pd.read_csv(path) for run, path in zip(chosen["run"], files, strict=True)},
        float(chosen["frame_rate_hz"].iloc[0]),
        [Path(raw_dir) / "runs.csv", *files],
    )


def statistics(inputs: Inputs) -> pd.DataFrame:
    """Mean and standard deviation over the drops of z, v and a, on a shared clock of one
    frame's step, where every drop has data."""
    tables = list(inputs.kinematics.values())
    return mean_and_std(tables, "t_s", [q for q, _ in QUANTITIES], 1.0 / inputs.frame_rate_hz)


def layout() -> tuple[Figure, np.ndarray]:
    """Three panels over a shared time axis."""
    fig, axes = figure(COLUMN_IN, 4.6, nrows=3, sharex=True)
    return fig, axes[:, 0]


def draw_mean(ax: Axes, stats: pd.DataFrame, column: str) -> None:
    """One quantity's mean over the drops with its one-standard-deviation band."""
    band(ax, stats["t_s"], stats[column], stats[f"{column}_std"])
    ax.set_ylabel(dict(QUANTITIES)[column])


def label_panels(axes: np.ndarray, inputs: Inputs) -> None:
    """Depth downward, the time axis, the series in the title and the panel letters."""
    for ax, letter, corner in zip(
        axes, "abc", ["upper right", "upper right", "lower right"], strict=True
    ):
        panel_label(ax, letter, corner)
    axes[0].invert_yaxis()  # depth grows downward, as in the bed
    axes[-1].set_xlabel("$t$ (s)")
    first = inputs.chosen.iloc[0]
    axes[0].set_title(
        f"$s$={first['slope']:g}, $w$={first['width_cm']:g} cm into {first['target']}, "
        f"{len(inputs.chosen)} drops from {first['release_height_cm']:g} cm",
        fontsize=7,
    )


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    stats = statistics(inputs)
    fig, axes = layout()
    for ax, (column, _) in zip(axes, QUANTITIES, strict=True):
        draw_mean(ax, stats, column)
    label_panels(axes, inputs)
    return fig


def make(raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 2 from the repeatability series."""
    inputs = load(raw_dir, kin_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
