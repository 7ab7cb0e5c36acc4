"""Figure 8: z_stop and t_stop of the flat intruder in both targets, raw and scaled by rho_g and
by rho_g^(1/2): each quantity under both scalings, the one it obeys beside the one it does not.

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

#: The panels, z_stop above t_stop, raw | times rho_g | times rho_g^(1/2): (quantity, scaling
#: exponent of rho_g, y label). t_stop is drawn in ms.
PANELS = {
    "a": ("z_stop", 0.0, "$z_{stop}$ (cm)"),
    "b": ("z_stop", 1.0, r"$\rho_g\,z_{stop}$ (g cm$^{-2}$)"),
    "c": ("z_stop", 0.5, r"$\rho_g^{1/2}\,z_{stop}$ (g$^{1/2}$ cm$^{-1/2}$)"),
    "d": ("t_stop", 0.0, "$t_{stop}$ (ms)"),
    "e": ("t_stop", 1.0, r"$\rho_g\,t_{stop}$ (ms g cm$^{-3}$)"),
    "f": ("t_stop", 0.5, r"$\rho_g^{1/2}\,t_{stop}$ (ms g$^{1/2}$ cm$^{-3/2}$)"),
}
#: Each quantity's column in the events and the unit it is drawn in (per unit of the column).
QUANTITIES = {"z_stop": ("z_stop_cm", 1.0), "t_stop": ("t_stop_s", 1e3)}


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
    table = events(raw_dir, kin_dir, ("grain_density_g_cm3",))
    return Inputs(
        group_runs(table, None, config.density_slope, config.density_width_cm),
        group_scatter(table, ["z_stop_cm", "t_stop_s"]),
        config.plateau_energy_j,
        [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv"],
    )


def panel_column(letter: str) -> str:
    """The column of ``scaled_stops`` that panel ``letter`` draws (its error: ``_err`` added)."""
    quantity, exponent, _ = PANELS[letter]
    return f"{quantity}_rho{exponent:g}"


def scaled_stops(inputs: Inputs) -> pd.DataFrame:
    """Per stopped run, by target: K_i and each panel's value with its error bar (the target's
    relative scatter of its repeats times the value), in the panels' units."""
    parts = []
    for target, rows in sorted(inputs.family[inputs.family["stopped"]].groupby("target")):
        rho = float(rows["grain_density_g_cm3"].iloc[0])
        scatter = inputs.scatter[
            group_label(target, rows["slope"].iloc[0], rows["width_cm"].iloc[0])
        ]
        part = pd.DataFrame({"target": target, "rho_g_g_cm3": rho, "K_i_J": rows["K_i_J"]})
        for letter, (quantity, exponent, _) in PANELS.items():
            column, unit = QUANTITIES[quantity]
            value = unit * rows[column] * rho**exponent
            part[panel_column(letter)] = value
            part[f"{panel_column(letter)}_err"] = scatter[column] * value
        parts.append(part)
    if not parts:
        drawn = [
            c for letter in PANELS for c in (panel_column(letter), f"{panel_column(letter)}_err")
        ]
        return pd.DataFrame(columns=["target", "rho_g_g_cm3", "K_i_J", *drawn])
    return pd.concat(parts)


def layout() -> tuple[Figure, np.ndarray]:
    """Raw, times rho_g and times rho_g^(1/2) (columns), z_stop above t_stop, over a shared K_i
    axis."""
    return figure(PAGE_IN, 4.4, nrows=2, ncols=3, sharex=True)


def draw_stops(ax: Axes, stops: pd.DataFrame, letter: str) -> None:
    """One panel of ``PANELS``: every target's stopped runs against K_i with error bars."""
    column, ylabel = panel_column(letter), PANELS[letter][2]
    for target, rows in stops.groupby("target", sort=True):
        rho = float(rows["rho_g_g_cm3"].iloc[0])
        ax.errorbar(
            rows["K_i_J"],
            rows[column],
            yerr=rows[f"{column}_err"],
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
    for ax in axes[1]:
        ax.set_xlabel("$K_i$ (J)")
    for ax in axes.ravel():
        ax.set_xscale("log")
    # Above the low-energy stops, which sit low in (c): no marker under the legend.
    axes[0, 2].legend(frameon=False, loc="upper left", bbox_to_anchor=(0.08, 1.0))
    for ax, letter in zip(axes.ravel(), PANELS, strict=True):
        panel_label(ax, letter, "upper left" if letter in "abc" else "upper right")


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    stops = scaled_stops(inputs)
    fig, axes = layout()
    for ax, letter in zip(axes.ravel(), PANELS, strict=True):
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
