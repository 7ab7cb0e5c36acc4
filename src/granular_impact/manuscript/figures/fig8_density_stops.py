"""Figure 8: z_stop and t_stop of the flat intruder in both targets, raw and scaled by rho_g and
rho_g^(1/2).

Error bars: one standard deviation of z_stop and t_stop of each target's own repeated drops (the
relative scatter at the heights dropped from more than once), as a fraction of each value,
scaled as the value.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.runs import group_label
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events, group_runs, group_scatter
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    TARGET_COLORS,
    TARGET_MARKERS,
    figure,
    panel_label,
)

#: The panels: (column of ``scaled_stops`` drawn, its error bar's column, y label).
PANELS = {
    "a": ("z_stop_cm", "z_stop_err_cm", "$z_{stop}$ (cm)"),
    "b": ("rho_z_stop", "rho_z_stop_err", r"$\rho_g\,z_{stop}$ (g cm$^{-2}$)"),
    "c": ("t_stop_s", "t_stop_err_s", "$t_{stop}$ (s)"),
    "d": (
        "sqrt_rho_t_stop",
        "sqrt_rho_t_stop_err",
        r"$\rho_g^{1/2}\,t_{stop}$ (s g$^{1/2}$ cm$^{-3/2}$)",
    ),
}


@dataclass(frozen=True)
class Inputs:
    """Events of one intruder in every target, each target's relative scatter of its repeats, the
    energy above which t_stop plateaus, and the files read."""

    family: pd.DataFrame
    scatter: dict[str, dict[str, float]]
    plateau_energy_j: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, kin_dir: str) -> Inputs:
    """The density family named in ``collapse`` and each group's scatter."""
    config = params.section(params_path, "collapse", CollapseConfig)
    table = events(raw_dir, kin_dir)
    return Inputs(
        group_runs(table, None, config.density_slope, config.density_width_cm),
        group_scatter(table, ["z_stop_cm", "t_stop_s"]),
        config.plateau_energy_j,
        [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv"],
    )


def scaled_stops(inputs: Inputs) -> pd.DataFrame:
    """Per stopped run, by target: K_i, z_stop and t_stop with their error bars (the target's
    relative scatter of its repeats times the value), raw and scaled by rho_g and rho_g^(1/2)."""
    parts = []
    for target, rows in sorted(inputs.family[inputs.family["stopped"]].groupby("target")):
        rho = float(rows["grain_density_g_cm3"].iloc[0])
        z, t = rows["z_stop_cm"], rows["t_stop_s"]
        scatter = inputs.scatter[
            group_label(target, rows["slope"].iloc[0], rows["width_cm"].iloc[0])
        ]
        dz, dt = scatter["z_stop_cm"] * z, scatter["t_stop_s"] * t
        parts.append(
            pd.DataFrame(
                {
                    "target": target,
                    "rho_g_g_cm3": rho,
                    "K_i_J": rows["K_i_J"],
                    "z_stop_cm": z,
                    "z_stop_err_cm": dz,
                    "rho_z_stop": z * rho,
                    "rho_z_stop_err": dz * rho,
                    "t_stop_s": t,
                    "t_stop_err_s": dt,
                    "sqrt_rho_t_stop": t * np.sqrt(rho),
                    "sqrt_rho_t_stop_err": dt * np.sqrt(rho),
                }
            )
        )
    if not parts:
        drawn = [c for column, error, _ in PANELS.values() for c in (column, error)]
        return pd.DataFrame(columns=["target", "rho_g_g_cm3", "K_i_J", *drawn])
    return pd.concat(parts)


def layout() -> tuple[Figure, np.ndarray]:
    """Raw (left) and scaled (right), z_stop above t_stop, over a shared K_i axis."""
    return figure(PAGE_IN, 4.4, nrows=2, ncols=2, sharex=True)


def draw_stops(ax: Axes, stops: pd.DataFrame, letter: str) -> None:
    """One panel of ``PANELS``: every target's stopped runs against K_i with error bars."""
    column, error, ylabel = PANELS[letter]
    for target, rows in stops.groupby("target", sort=True):
        rho = float(rows["rho_g_g_cm3"].iloc[0])
        ax.errorbar(
            rows["K_i_J"],
            rows[column],
            yerr=rows[error],
            marker=TARGET_MARKERS.get(target, "s"),
            color=TARGET_COLORS.get(target, "tab:gray"),
            linestyle="none",
            capsize=1.5,
            lw=0.6,
            label=rf"{target} ($\rho_g$={rho:g} g/cm$^3$)",
        )
    ax.set_ylabel(ylabel)


def draw_plateau(axes: np.ndarray, energy_j: float) -> None:
    """The energy above which t_stop plateaus (dotted), on the t_stop panels."""
    for ax in axes:
        ax.axvline(energy_j, color="0.5", lw=0.5, ls=":")


def label_panels(axes: np.ndarray) -> None:
    (_, ax_zr), (ax_t, ax_tr) = axes
    for ax in (ax_t, ax_tr):
        ax.set_xlabel("$K_i$ (J)")
    for ax in axes.ravel():
        ax.set_xscale("log")
    ax_zr.legend(frameon=False, loc="lower right")
    for ax, letter in zip(axes.ravel(), "abcd", strict=True):
        panel_label(ax, letter, "upper left" if letter in "ab" else "upper right")


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    stops = scaled_stops(inputs)
    fig, axes = layout()
    for ax, letter in zip(axes.ravel(), "abcd", strict=True):
        draw_stops(ax, stops, letter)
    draw_plateau(axes[1], inputs.plateau_energy_j)
    label_panels(axes)
    return fig


def make(params_path: str, raw_dir: str, kin_dir: str, output: str, notebook: str) -> Figure:
    """Figure 8 for the density family named in ``collapse``."""
    inputs = load(params_path, raw_dir, kin_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
