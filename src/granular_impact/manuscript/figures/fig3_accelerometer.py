"""Figure 3: the acceleration from the images against the accelerometer on the same drop."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events
from granular_impact.manuscript.figures.style import COLUMN_IN, figure


def accelerometer_run(events: pd.DataFrame) -> pd.Series:
    """The one run that carried the accelerometer (its row of runs.csv + kinematics summary)."""
    carried = events[events["accelerometer"].notna() & (events["accelerometer"] != "")]
    if carried.empty:
        raise ValueError("figure 3 needs a run with an accelerometer: none in runs.csv")
    return carried.iloc[0]


def draw(run: pd.Series, raw_dir: str | Path, kin_dir: str | Path, g: float) -> Figure:
    """a(t) from the smoothed track (black) and g (1 + specific force) from the sensor (red).

    The sensor samples the camera clock; both are put on the clock of the detected impact.
    """
    kin = pd.read_csv(Path(kin_dir) / f"{run['run']}.csv")
    accel = pd.read_csv(Path(raw_dir) / run["accelerometer"])
    t_accel = accel["t_s"] - run["t_impact_s"]
    t_end = run["t_stop_s"] + 0.02
    fig, axes = figure(COLUMN_IN, 2.4)
    ax = axes[0, 0]
    shown = kin["t_s"] <= t_end
    ax.plot(kin.loc[shown, "t_s"], kin.loc[shown, "a_m_s2"], color="black", label="imaging")
    sensor = t_accel <= t_end
    ax.plot(
        t_accel[sensor],
        g * (1.0 + accel.loc[sensor, "specific_force_g"]),
        color="tab:red",
        marker="o",
        markersize=2.0,
        label="accelerometer",
    )
    ax.set(xlabel="$t$ (s)", ylabel=r"$\ddot z$ (m/s$^2$)")
    ax.set_title(
        f"$s$={run['slope']:g} into {run['target']} from {run['release_height_cm']:g} cm",
        fontsize=7,
    )
    ax.legend(frameon=False)
    return fig


def make(params_path: str, raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 3 from the run that carried the accelerometer."""
    run = accelerometer_run(events(raw_dir, kin_dir))
    fig = draw(run, raw_dir, kin_dir, params.load(params_path).constants.g_m_s2)
    inputs = [Path(raw_dir) / "runs.csv", Path(raw_dir) / run["accelerometer"], Path(kin_dir)]
    save(fig, output, notebook, inputs)
    return fig
