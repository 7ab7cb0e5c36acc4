"""The ``collapse`` stage's body: the stopping-law fits of every group and the shape, width and
density collapses of a campaign. The fits and collapses themselves are
``granular_impact.analysis.collapse``."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.collapse import (
    FIT_COLUMNS,
    CollapseError,
    fit_law,
    plateau_trend,
    repeat_stops,
    scaled_spread,
    shape_collapse,
    stop_scaling,
    t_stop_law,
    z_stop_law,
)
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.outputs import staged_directory, write_csv, write_metrics
from granular_impact.io.runs import group_label, read_runs


def _fit_columns(fits: list[dict]) -> list[str]:
    """The fits table's columns, the same with no group fitted (a campaign too small to fit)."""
    extra = sorted({key for row in fits for key in row} - set(FIT_COLUMNS))
    return FIT_COLUMNS + extra


def collapse_campaign(
    raw_dir: str | Path,
    kin_dir: str | Path,
    drag_dir: str | Path,
    out_dir: str | Path,
    metrics_path: str | Path,
    config: CollapseConfig,
    g: float,
) -> dict:
    """Stopping-law fits of every group and the shape, width and density collapses.

    Parameters
    ----------
    raw_dir
        Folder with ``runs.csv``.
    kin_dir
        The kinematics stage's folder (its ``summary.csv`` gives K_i, t_stop, z_stop).
    drag_dir
        The drag stage's folder (``<group>.csv``).
    out_dir
        Output folder: ``fits.csv`` (eq. 3 and 4 per group) and ``tip.csv`` (h per slope).
    metrics_path
        JSON file of the collapse numbers.
    config
        The ``collapse`` section: which runs form each family.
    g
        Gravity (m/s^2).

    Returns
    -------
    dict
        The metrics written to ``metrics_path``.
    """
    columns = ("target", "slope", "width_cm", "mass_kg", "grain_density_g_cm3", "series")
    runs = read_runs(Path(raw_dir) / "runs.csv", columns)
    events = runs.merge(pd.read_csv(Path(kin_dir) / "summary.csv"), on="run")
    events = events[events["stopped"]]
    drag_dir = Path(drag_dir)

    def curve(target: str, slope: float, width: float) -> pd.DataFrame | None:
        path = drag_dir / f"{group_label(target, slope, width)}.csv"
        return pd.read_csv(path) if path.exists() else None

    fits = []
    for (target, slope, width), rows in events.groupby(["target", "slope", "width_cm"]):
        m = float(rows["mass_kg"].iloc[0])
        k_i = rows["K_i_J"].to_numpy()
        if np.unique(np.round(k_i, 3)).size < 3 or k_i.max() < config.min_energy_ratio * k_i.min():
            continue
        row = {"group": group_label(target, slope, width), "runs": len(rows)}
        row |= plateau_trend(k_i, rows["t_stop_s"].to_numpy(), config.plateau_energy_j)
        for name, law, column in (
            ("eq3", z_stop_law, "z_stop_cm"),
            ("eq4", t_stop_law, "t_stop_s"),
        ):
            y = rows[column].to_numpy() / (100.0 if column == "z_stop_cm" else 1.0)
            try:
                row.update({f"{name}_{k}": v for k, v in fit_law(law, k_i, y, m, g).items()})
            except CollapseError as err:
                row[f"{name}_note"] = str(err)
        fits.append(row)

    shape = {
        s: c
        for s in sorted(runs.loc[runs["target"] == config.shape_target, "slope"].unique())
        if (c := curve(config.shape_target, s, config.shape_width_cm)) is not None
    }
    widths = {
        w: c
        for w in sorted(runs.loc[runs["target"] == config.width_target, "width_cm"].unique())
        if (c := curve(config.width_target, config.width_slope, w)) is not None
    }
    density = dict(zip(runs["target"], runs["grain_density_g_cm3"], strict=False))
    targets = {
        t: c
        for t in sorted(density)
        if (c := curve(t, config.density_slope, config.density_width_cm)) is not None
    }
    shape_metrics, tip_table = shape_collapse(shape, config.shape_width_cm, config.tip_slope)
    metrics = {
        "shape_1_plus_s2": shape_metrics,
        "width_w2": scaled_spread(
            widths, {w: w * w for w in widths}, config.width_slope * max(widths, default=0) / 2
        ),
        "density_rho": scaled_spread(targets, {t: density[t] for t in targets}, 0.0),
        "density_stops": stop_scaling(
            events[
                (events["slope"] == config.density_slope)
                & (events["width_cm"] == config.density_width_cm)
            ],
            density,
            config.plateau_energy_j,
        ),
        "repeat_series": repeat_stops(events),
        "fits": {row["group"]: {k: v for k, v in row.items() if k != "group"} for row in fits},
    }
    with staged_directory(out_dir, inputs=(raw_dir, kin_dir, drag_dir)) as out:
        write_csv(pd.DataFrame(fits, columns=_fit_columns(fits)), out / "fits.csv")
        write_csv(tip_table, out / "tip.csv")
    write_metrics(metrics, metrics_path)
    return metrics
