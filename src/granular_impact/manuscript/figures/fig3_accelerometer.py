"""Figure 3: the acceleration from the images against the accelerometer on the same drop."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events, stage_table
from granular_impact.manuscript.figures.style import COLUMN_IN, figure

#: How long after the stop the panel goes on, s.
AFTER_STOP_S = 0.02


@dataclass(frozen=True)
class Inputs:
    """The run that carried the accelerometer, its kinematics and the sensor's record, g, and
    the files read."""

    run: pd.Series
    kinematics: pd.DataFrame
    accel: pd.DataFrame
    g: float
    paths: list[Path] = field(default_factory=list)


def accelerometer_run(events: pd.DataFrame) -> pd.Series:
    """The one run that carried the accelerometer (its row of runs.csv + kinematics summary)."""
    carried = events[events["accelerometer"].notna() & (events["accelerometer"] != "")]
    if carried.empty:
        raise ValueError("figure 3 needs a run with an accelerometer: none in runs.csv")
    return carried.iloc[0]


def load(params_path: str, raw_dir: str, kin_dir: str) -> Inputs:
    """The first run of runs.csv with an accelerometer record, its smoothed track and the
    sensor's samples."""
    run = accelerometer_run(events(raw_dir, kin_dir, ("accelerometer",)))
    return Inputs(
        run,
        stage_table(Path(kin_dir) / f"{run['run']}.csv", ("t_s", "a_m_s2"), "kinematics table"),
        stage_table(
            Path(raw_dir) / run["accelerometer"],
            ("t_s", "specific_force_g"),
            "accelerometer record",
        ),
        params.section(params_path, "constants", params.ConstantsConfig).g_m_s2,
        [Path(raw_dir) / "runs.csv", Path(raw_dir) / run["accelerometer"], Path(kin_dir)],
    )


def accelerations(inputs: Inputs) -> tuple[pd.DataFrame, pd.DataFrame]:
    """What is drawn, up to ``AFTER_STOP_S`` after the stop: a(t) from the smoothed track, and
    g (1 + specific force) from the sensor. The sensor samples the camera clock; both are put
    on the clock of the detected impact."""
    kin, accel, run = inputs.kinematics, inputs.accel, inputs.run
    t_end = run["t_stop_s"] + AFTER_STOP_S
    t_accel = accel["t_s"] - run["t_impact_s"]
    shown = kin["t_s"] <= t_end
    sensor = t_accel <= t_end
    imaging = pd.DataFrame({"t_s": kin.loc[shown, "t_s"], "a_m_s2": kin.loc[shown, "a_m_s2"]})
    measured = pd.DataFrame(
        {
            "t_s": t_accel[sensor],
            "a_m_s2": inputs.g * (1.0 + accel.loc[sensor, "specific_force_g"]),
        }
    )
    return imaging, measured


def layout() -> tuple[Figure, Axes]:
    """One panel."""
    fig, axes = figure(COLUMN_IN, 2.4)
    return fig, axes[0, 0]


def draw_imaging(ax: Axes, imaging: pd.DataFrame) -> None:
    """a(t) from the images (black line)."""
    ax.plot(imaging["t_s"], imaging["a_m_s2"], color="black", label="imaging")


def draw_sensor(ax: Axes, measured: pd.DataFrame) -> None:
    """The accelerometer's samples (red dots, not joined: a line would draw values between
    samples that the sensor never gave)."""
    ax.plot(
        measured["t_s"],
        measured["a_m_s2"],
        color="tab:red",
        marker="o",
        markersize=2.5,
        linestyle="none",
        label="accelerometer",
        zorder=3,
    )


def label(ax: Axes, inputs: Inputs) -> None:
    """Axes, the drop in the title, and the legend."""
    run = inputs.run
    ax.set(xlabel="$t$ (s)", ylabel=r"$\ddot z$ (m/s$^2$)")
    ax.set_title(
        f"$s$={run['slope']:g} into {run['target']} from {run['release_height_cm']:g} cm",
        fontsize=7,
    )
    ax.legend(frameon=False)


def draw(inputs: Inputs) -> Figure:
    """The figure, step by step (the notebook makes the same calls)."""
    imaging, measured = accelerations(inputs)
    fig, ax = layout()
    draw_imaging(ax, imaging)
    draw_sensor(ax, measured)
    label(ax, inputs)
    return fig


def make(params_path: str, raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 3 from the run that carried the accelerometer."""
    inputs = load(params_path, raw_dir, kin_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
