"""Figure 4: trajectories and stopping of the cone family: z(t), v(t) at one release height,
z_stop(K_i) with eq. 3 fits and t_stop(K_i) with the eq. 4 fit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.analysis.collapse import t_stop_law, z_stop_law
from granular_impact.io.runs import group_label
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import events, group_runs
from granular_impact.manuscript.figures.style import (
    PAGE_IN,
    figure,
    panel_label,
    slope_color,
    slope_colorbar,
    slope_norm,
)


def _fit_curve(fits: pd.DataFrame, group: str, law: str, k: np.ndarray, m: float, g: float):
    """The fitted law of ``group`` on energies ``k`` (NaN if the group was not fitted)."""
    known = "group" in fits.columns and group in set(fits["group"])
    row = fits.set_index("group").loc[group] if known else None
    if row is None or not np.isfinite(row.get(f"{law}_b_kg_m", np.nan)):
        return np.full_like(k, np.nan), False
    func = z_stop_law if law == "eq3" else t_stop_law
    return func(k, row[f"{law}_b_kg_m"], row[f"{law}_f_N"], m, g), bool(row[f"{law}_at_bound"])


def draw(
    family: pd.DataFrame,
    kin_dir: str | Path,
    fits: pd.DataFrame,
    height_cm: float,
    g: float,
) -> Figure:
    """``family``: events of every slope of one width in one target."""
    slopes = sorted(family["slope"].unique())
    norm = slope_norm(slopes)
    fig, axes = figure(PAGE_IN, 4.4, nrows=2, ncols=2)
    (ax_z, ax_v), (ax_zs, ax_ts) = axes
    m = float(family["mass_kg"].iloc[0])
    target, width = family["target"].iloc[0], float(family["width_cm"].iloc[0])
    for s in slopes:
        rows = family[family["slope"] == s]
        color = slope_color(s, norm)
        drop = rows.iloc[int(np.argmin(np.abs(rows["release_height_cm"] - height_cm)))]
        kin = pd.read_csv(Path(kin_dir) / f"{drop['run']}.csv")
        shown = kin["t_s"] <= 0.08
        ax_z.plot(kin.loc[shown, "t_s"], kin.loc[shown, "z_cm"], color=color)
        ax_v.plot(kin.loc[shown, "t_s"], kin.loc[shown, "v_m_s"], color=color)
        stopped = rows[rows["stopped"]]
        ax_zs.plot(stopped["K_i_J"], stopped["z_stop_cm"], "o", color=color)
        ax_ts.plot(stopped["K_i_J"], stopped["t_stop_s"], "o", color=color)
    k = np.geomspace(family["K_i_J"].min(), family["K_i_J"].max(), 200)
    for s, style in ((slopes[0], "-"), (slopes[-1], "--")):
        z_fit, _ = _fit_curve(fits, group_label(target, s, width), "eq3", k, m, g)
        ax_zs.plot(k, 100.0 * z_fit, style, color="black", label=f"eq. (3), $s$={s:g}")
    t_fit, pinned = _fit_curve(fits, group_label(target, slopes[0], width), "eq4", k, m, g)
    label = f"eq. (4), $s$={slopes[0]:g}" + (" (at bound)" if pinned else "")
    ax_ts.plot(k, t_fit, "-", color="black", label=label)
    ax_z.set(xlabel="$t$ (s)", ylabel="$z$ (cm)")
    ax_z.invert_yaxis()
    ax_v.set(xlabel="$t$ (s)", ylabel=r"$\dot z$ (m/s)")
    ax_zs.set(xlabel="$K_i$ (J)", ylabel="$z_{stop}$ (cm)", xscale="log")
    ax_ts.set(xlabel="$K_i$ (J)", ylabel="$t_{stop}$ (s)", xscale="log")
    for ax in (ax_zs, ax_ts):
        ax.legend(frameon=False, loc="lower right" if ax is ax_zs else "lower left")
    ax_z.set_title(f"{target}, $w$={width:g} cm, drops from {height_cm:g} cm", fontsize=7)
    for ax, letter in zip(axes.ravel(), "abcd", strict=True):
        panel_label(
            ax,
            letter,
            {"a": "lower left", "b": "upper right", "c": "upper left", "d": "upper right"}[letter],
        )
    slope_colorbar(fig, axes, norm)
    return fig


def make(
    params_path: str, raw_dir: str, kin_dir: str, collapse_dir: str, output: str, notebook: str
) -> Figure:
    """Figure 4 for the shape family named in ``collapse``."""
    config = params.load(params_path)
    family = group_runs(
        events(raw_dir, kin_dir), config.collapse.shape_target, None, config.collapse.shape_width_cm
    )
    fits = pd.read_csv(Path(collapse_dir) / "fits.csv")
    fig = draw(family, kin_dir, fits, config.figures.trajectory_height_cm, config.constants.g_m_s2)
    inputs = [Path(raw_dir) / "runs.csv", Path(kin_dir), Path(collapse_dir) / "fits.csv"]
    save(fig, output, notebook, inputs)
    return fig
