"""Figure 8: z_stop and t_stop of the flat intruder in both targets, raw and scaled by rho_g and
by rho_g^(1/2): each quantity under both scalings, the one it obeys beside the one it does not,
with each target's fit of the law it obeys (eq. 3 for z_stop, eq. 4 for t_stop) scaled as its
data.

Error bars: one standard deviation of z_stop and t_stop of each target's own repeated drops (the
relative scatter at the heights dropped from more than once), as a fraction of each value,
scaled as the value. A fit that does not determine b and f is drawn dashed in its target's colour
paled and labelled "unconstrained" (``stop_fits``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.runs import group_label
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
#: Each quantity's law (fits.csv prefix, legend name) and the unit it is drawn in per unit of
#: the law's value (z_stop in m, t_stop in s).
LAWS = {"z_stop": ("eq3", "eq. (3)", 100.0), "t_stop": ("eq4", "eq. (4)", 1e3)}
#: Points along K_i of each fit line.
FIT_POINTS = 200


@dataclass(frozen=True)
class Inputs:
    """Events of one intruder in every target, each target's relative scatter of its repeats, the
    stopping-law fits, the energy above which t_stop plateaus, g, and the files read."""

    family: pd.DataFrame
    scatter: dict[str, dict[str, float]]
    fits: pd.DataFrame
    plateau_energy_j: float
    g: float
    paths: list[Path] = field(default_factory=list)


def load(params_path: str, raw_dir: str, kin_dir: str, collapse_dir: str) -> Inputs:
    """The density family named in ``collapse``, each group's scatter and the fits."""
    config = params.section(params_path, "collapse", CollapseConfig)
    g = params.section(params_path, "constants", params.ConstantsConfig).g_m_s2
    table = events(raw_dir, kin_dir, ("grain_density_g_cm3", "mass_kg"))
    fits_path = Path(collapse_dir) / "fits.csv"
    return Inputs(
        group_runs(table, None, config.density_slope, config.density_width_cm),
        group_scatter(table, ["z_stop_cm", "t_stop_s"]),
        stage_table(fits_path, ("group",), "fits table"),
        config.plateau_energy_j,
        g,
        [Path(raw_dir) / "runs.csv", Path(kin_dir) / "summary.csv", fits_path],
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


def fit_lines(inputs: Inputs) -> pd.DataFrame:
    """Per target, on its stopped runs' K_i range: each panel's fitted law (eq. 3 on the z_stop
    panels, eq. 4 on the t_stop panels) scaled as the panel's data, in its units, and whether
    each law's fit is unconstrained (``<quantity>_unconstrained``)."""
    parts = []
    for target, rows in sorted(inputs.family[inputs.family["stopped"]].groupby("target")):
        rho, m = float(rows["grain_density_g_cm3"].iloc[0]), float(rows["mass_kg"].iloc[0])
        group = group_label(target, rows["slope"].iloc[0], rows["width_cm"].iloc[0])
        k = np.geomspace(rows["K_i_J"].min(), rows["K_i_J"].max(), FIT_POINTS)
        part = pd.DataFrame({"target": target, "K_i_J": k})
        for quantity, (law, _, unit) in LAWS.items():
            value, loose = fit_curve(inputs.fits, group, law, k, m, inputs.g)
            part[f"{quantity}_unconstrained"] = loose
            for letter, (drawn, exponent, _) in PANELS.items():
                if drawn == quantity:
                    part[panel_column(letter)] = unit * value * rho**exponent
        parts.append(part)
    return pd.concat(parts) if parts else pd.DataFrame(columns=["target", "K_i_J"])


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


def draw_fits(ax: Axes, lines: pd.DataFrame, letter: str) -> None:
    """One panel's fitted law of every target (``fit_lines``), in the target's colour, dashed
    and paled where the fit is unconstrained."""
    quantity = PANELS[letter][0]
    for target, rows in lines.groupby("target", sort=True):
        draw_fit(
            ax,
            rows["K_i_J"].to_numpy(),
            rows[panel_column(letter)].to_numpy(),
            bool(rows[f"{quantity}_unconstrained"].iloc[0]),
            f"{LAWS[quantity][1]}, {target}",
            TARGET_COLORS.get(target, "tab:gray"),
        )


def draw_plateau(axes: np.ndarray, energy_j: float) -> None:
    """The energy above which t_stop plateaus (dotted), on the t_stop panels."""
    for ax in axes:
        ax.axvline(energy_j, color="0.5", lw=0.5, ls=":")


def legend(fig: Figure, axes: np.ndarray) -> None:
    """One legend above the panels, covering none: a row per target, its markers then its fit
    of each law (matplotlib fills a legend column by column)."""
    entries: dict[str, object] = {}
    for ax in axes.ravel():
        for handle, label in zip(*ax.get_legend_handles_labels(), strict=True):
            entries.setdefault(label, handle)
    # The markers' entries first: one column of targets, then a column per law.
    order = sorted(entries, key=lambda label: isinstance(entries[label], Line2D))
    fig.legend(
        [entries[label] for label in order],
        order,
        loc="outside upper center",
        ncols=1 + len(LAWS),
        frameon=False,
    )


def label_panels(fig: Figure, axes: np.ndarray) -> None:
    for ax in axes[1]:
        ax.set_xlabel("$K_i$ (J)")
    for ax in axes.ravel():
        ax.set_xscale("log")
    legend(fig, axes)
    for ax, letter in zip(axes.ravel(), PANELS, strict=True):
        panel_label(ax, letter, "upper left" if letter in "abc" else "upper right")


def draw(inputs: Inputs) -> Figure:
    """The figure, panel by panel (the notebook makes the same calls)."""
    stops, lines = scaled_stops(inputs), fit_lines(inputs)
    fig, axes = layout()
    for ax, letter in zip(axes.ravel(), PANELS, strict=True):
        draw_stops(ax, stops, letter)
        draw_fits(ax, lines, letter)
    draw_plateau(axes[1], inputs.plateau_energy_j)
    label_panels(fig, axes)
    return fig


def make(
    params_path: str, raw_dir: str, kin_dir: str, collapse_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 8 for the density family named in ``collapse``."""
    inputs = load(params_path, raw_dir, kin_dir, collapse_dir)
    fig = draw(inputs)
    save(fig, output, notebook, inputs.paths)
    return fig
