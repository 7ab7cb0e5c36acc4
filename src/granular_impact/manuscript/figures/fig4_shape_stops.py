"""Figure 4: trajectories and stopping of the cone family: z(t), v(t) at one release height,
z_stop(K_i) with eq. 3 fits and t_stop(K_i) with the eq. 4 fit.

Error bars: one standard deviation of z_stop and t_stop of each cone's own repeated drops (the
relative scatter at the heights it was dropped from more than once), as a fraction of each
value. A fit that does not determine its parameters is drawn dashed in its cone's colour paled
and labelled "unconstrained" (``stop_fits``): it is no measurement of b and f.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.runs import group_label
from granular_impact.manuscript.config import FiguresConfig
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import (
    events,
    group_runs,
    group_scatter,
    stage_table,
)
from granular_impact.manuscript.figures.stop_fits import draw_fit, fit_curve
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    figure,
    panel_label,
    slope_color,
    slope_colorbar,
    slope_norm,
)

#: Panels (c, d) shift each slope's markers by this factor in K_i from the next slope's, so
#: that drops of one energy do not hide each other (the axis is logarithmic).
STAGGER = 10**0.012
#: (c, d) draw each stop quantity in these units: t_stop in ms reads without four decimals.
STOP_UNITS = {"z_stop_cm": (1.0, "$z_{stop}$ (cm)"), "t_stop_s": (1e3, "$t_{stop}$ (ms)")}
#: What panels (a) and (b) draw of a run's kinematics table.
KINEMATICS_COLUMNS = ("t_s", "z_cm", "v_m_s")


@dataclass(frozen=True)
class Inputs:
    """Events of the cone family, the runs' kinematics, the stopping-law fits, each group's
    relative scatter of its repeated drops, and what else the figure needs."""

    family: pd.DataFrame
    kinematics: dict[str, pd.DataFrame]
    fits: pd.DataFrame
    scatter: dict[str, dict[str, float]]
    height_cm: float
    g: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, kin_dir: str, collapse_dir: str) -> Inputs:
    """The shape family named in ``collapse``, one drop per slope near
    ``figures.trajectory_height_cm``, the fits and each group's scatter."""
    config = params.section(params_path, "collapse", CollapseConfig)
    chosen = params.section(params_path, "figures", FiguresConfig)
    g = params.section(params_path, "constants", params.ConstantsConfig).g_m_s2
    table = events(raw_dir, kin_dir, ("mass_kg",))
    family = group_runs(table, config.shape_target, None, config.shape_width_cm)
    height = chosen.trajectory_height_cm
    drops = [
        rows.iloc[int(np.argmin(np.abs(rows["release_height_cm"] - height)))]["run"]
        for _, rows in family.groupby("slope")
    ]
    return Inputs(
        family,
        {
            run: stage_table(Path(kin_dir) / f"{run}.csv", KINEMATICS_COLUMNS, "kinematics table")
            for run in drops
        },
        stage_table(Path(collapse_dir) / "fits.csv", ("group",), "fits table"),
        group_scatter(table, ["z_stop_cm", "t_stop_s"]),
        height,
        g,
        [Path(raw_dir) / "runs.csv", Path(kin_dir), Path(collapse_dir) / "fits.csv"],
    )


def layout(inputs: Inputs) -> tuple[Figure, np.ndarray]:
    fig, axes = figure(PAGE_IN, 4.4, nrows=2, ncols=2)
    slope_colorbar(fig, axes, inputs.family["slope"].unique())
    return fig, axes


def draw_trajectories(ax_z: Axes, ax_v: Axes, inputs: Inputs) -> None:
    """(a, b) z(t) and v(t) of one drop per slope, for the first 80 ms."""
    norm = slope_norm(inputs.family["slope"].unique())
    for run, kin in inputs.kinematics.items():
        slope = float(inputs.family.set_index("run").loc[run, "slope"])
        shown = kin["t_s"] <= 0.08
        ax_z.plot(kin.loc[shown, "t_s"], kin.loc[shown, "z_cm"], color=slope_color(slope, norm))
        ax_v.plot(kin.loc[shown, "t_s"], kin.loc[shown, "v_m_s"], color=slope_color(slope, norm))
    ax_z.set(xlabel="$t$ (s)", ylabel="$z$ (cm)")
    ax_z.invert_yaxis()
    ax_v.set(xlabel="$t$ (s)", ylabel=r"$\dot z$ (m/s)")
    family = inputs.family
    ax_z.set_title(
        f"{family['target'].iloc[0]}, $w$={family['width_cm'].iloc[0]:g} cm, "
        f"drops from {inputs.height_cm:g} cm",
        fontsize=7,
    )


def draw_stops(ax: Axes, inputs: Inputs, column: str) -> None:
    """(c, d) z_stop or t_stop of every stopped run against K_i, with its cone's error bar."""
    slopes = sorted(inputs.family["slope"].unique())
    norm = slope_norm(slopes)
    unit, ylabel = STOP_UNITS[column]
    for s, rows in inputs.family[inputs.family["stopped"]].groupby("slope"):
        label = group_label(rows["target"].iloc[0], s, rows["width_cm"].iloc[0])
        shift = STAGGER ** (slopes.index(s) - 0.5 * (len(slopes) - 1))
        ax.errorbar(
            rows["K_i_J"] * shift,
            unit * rows[column],
            yerr=unit * inputs.scatter[label][column] * rows[column],
            fmt="o",
            color=slope_color(s, norm),
            markersize=2.5,
            capsize=1.0,
            lw=0.5,
        )
    ax.set_xscale("log")
    ax.set(xlabel="$K_i$ (J)", ylabel=ylabel)
    # Whole cm and ms: the default steps of 2.5 ms print a decimal the data do not carry.
    ax.yaxis.set_major_locator(MaxNLocator(steps=[1, 2, 5, 10], integer=True))


def draw_fits(ax_zs: Axes, ax_ts: Axes, inputs: Inputs) -> None:
    """Eq. 3 for the flattest and the sharpest cone, eq. 4 for the flattest."""
    family = inputs.family
    slopes = sorted(family["slope"].unique())
    m = float(family["mass_kg"].iloc[0])
    target, width = family["target"].iloc[0], float(family["width_cm"].iloc[0])
    k = np.geomspace(family["K_i_J"].min(), family["K_i_J"].max(), 200)
    norm = slope_norm(slopes)
    for s, linestyle in ((slopes[0], "-"), (slopes[-1], "--")):
        z_fit, loose = fit_curve(inputs.fits, group_label(target, s, width), "eq3", k, m, inputs.g)
        color = slope_color(s, norm)
        draw_fit(ax_zs, k, 100.0 * z_fit, loose, f"eq. (3), $s$={s:g}", color, linestyle)
    t_fit, loose = fit_curve(
        inputs.fits, group_label(target, slopes[0], width), "eq4", k, m, inputs.g
    )
    unit = STOP_UNITS["t_stop_s"][0]
    color = slope_color(slopes[0], norm)
    draw_fit(ax_ts, k, unit * t_fit, loose, f"eq. (4), $s$={slopes[0]:g}", color)
    for ax in (ax_zs, ax_ts):
        ax.legend(frameon=False, loc="best")  # where it covers the fewest points


def label_panels(axes: np.ndarray) -> None:
    corners = {"a": "lower left", "b": "upper right", "c": "upper left", "d": "upper right"}
    for ax, letter in zip(axes.ravel(), "abcd", strict=True):
        panel_label(ax, letter, corners[letter])


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    fig, axes = layout(inputs)
    (ax_z, ax_v), (ax_zs, ax_ts) = axes
    draw_trajectories(ax_z, ax_v, inputs)
    draw_stops(ax_zs, inputs, "z_stop_cm")
    draw_stops(ax_ts, inputs, "t_stop_s")
    draw_fits(ax_zs, ax_ts, inputs)
    label_panels(axes)
    return fig


def make(
    params_path: str, raw_dir: str, kin_dir: str, collapse_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 4 for the shape family named in ``collapse``."""
    inputs = load(params_path, raw_dir, kin_dir, collapse_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
