"""Figure 2: z(t), v(t) and a(t) of repeated drops, mean and one standard deviation."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import (
    events,
    mean_and_std,
    repeated_runs,
    stage_table,
)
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
    chosen = repeated_runs(events(raw_dir, kin_dir, ("series", "frame_rate_hz")))
    files = [Path(kin_dir) / f"{run}.csv" for run in chosen["run"]]
    return Inputs(
        chosen,
        {
            run: stage_table(path, ("t_s", *(q for q, _ in QUANTITIES)), "kinematics table")
            for run, path in zip(chosen["run"], files, strict=True)
        },
        float(chosen["frame_rate_hz"].iloc[0]),
        [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv", *files],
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


def mark_stop(axes: np.ndarray, chosen: pd.DataFrame) -> None:
    """The drops' stopping time: their mean (dotted) and one standard deviation (shaded)."""
    t_stop = chosen["t_stop_s"].dropna().to_numpy()
    if not t_stop.size:
        return
    mean, std = float(t_stop.mean()), float(t_stop.std())
    for ax in axes:
        ax.axvspan(mean - std, mean + std, color="0.9", lw=0, zorder=0)
        ax.axvline(mean, color="black", lw=0.5, ls=":", zorder=0)
    axes[1].annotate(
        r"$t_{\mathrm{stop}}$",
        (mean, 0.85),
        xycoords=("data", "axes fraction"),
        xytext=(-3, 0),
        textcoords="offset points",
        ha="right",
        fontsize=7,
    )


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
    mark_stop(axes, inputs.chosen)
    label_panels(axes, inputs)
    return fig


def make(raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 2 from the repeatability series."""
    inputs = load(raw_dir, kin_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
