"""Figure 2: z(t), v(t) and a(t) of repeated drops, mean and one standard deviation."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import mean_and_std, repeated_runs
from granular_impact.manuscript.figures.style import COLUMN_IN, band, figure, panel_label

QUANTITIES = [
    ("z_cm", "$z$ (cm)"),
    ("v_m_s", r"$\dot z$ (m/s)"),
    ("a_m_s2", r"$\ddot z$ (m/s$^2$)"),
]


def draw(chosen: pd.DataFrame, kin_dir: str | Path, frame_rate_hz: float) -> Figure:
    """Mean and standard deviation over ``chosen`` runs of their kinematics, on a shared clock
    (t = 0 at each run's impact)."""
    kinematics = [pd.read_csv(Path(kin_dir) / f"{run}.csv") for run in chosen["run"]]
    stats = mean_and_std(kinematics, "t_s", [q for q, _ in QUANTITIES], 1.0 / frame_rate_hz)
    fig, axes = figure(COLUMN_IN, 4.6, nrows=3, sharex=True)
    corners = ["upper right", "upper right", "lower right"]
    for ax, (column, label), letter, corner in zip(
        axes[:, 0], QUANTITIES, "abc", corners, strict=True
    ):
        band(ax, stats["t_s"], stats[column], stats[f"{column}_std"])
        ax.set_ylabel(label)
        panel_label(ax, letter, corner)
    axes[0, 0].invert_yaxis()  # depth grows downward, as in the bed
    axes[-1, 0].set_xlabel("$t$ (s)")
    first = chosen.iloc[0]
    axes[0, 0].set_title(
        f"$s$={first['slope']:g}, $w$={first['width_cm']:g} cm into {first['target']}, "
        f"{len(chosen)} drops from {first['release_height_cm']:g} cm",
        fontsize=7,
    )
    return fig


def make(raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 2 from the repeatability series."""
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    chosen = repeated_runs(runs)
    fig = draw(chosen, kin_dir, float(chosen["frame_rate_hz"].iloc[0]))
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", *_inputs(chosen, kin_dir)])
    return fig


def _inputs(chosen: pd.DataFrame, kin_dir: str) -> list[Path]:
    return [Path(kin_dir) / f"{run}.csv" for run in chosen["run"]]
