"""The ``collapse`` stage's body: the stopping-law fits of every group and the shape, width and
density collapses of a campaign. The fits and collapses themselves are
``granular_impact.analysis.collapse``; the groups are the drag stage's (``intruder_groups``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.collapse import (
    FIT_COLUMNS,
    CollapseError,
    exponent_test,
    fit_law,
    plateau_slope,
    plateau_trend,
    power_exponent,
    repeat_stops,
    scaled_spread,
    shape_collapse,
    shape_exponent,
    stop_scaling,
    t_stop_law,
    z_stop_law,
)
from granular_impact.analysis.config import HYPOTHESES, CollapseConfig, check_gravity
from granular_impact.io.outputs import staged_directory, write_csv, write_metrics
from granular_impact.io.runs import group_label, read_runs
from granular_impact.io.tables import read_table
from granular_impact.stages.drag import intruder_groups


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
        Gravity (m/s^2), ``constants.g_m_s2`` (``check_gravity``).

    Returns
    -------
    dict
        The metrics written to ``metrics_path``.

    Raises
    ------
    CollapseError
        A g off the Earth's, or groups that ``intruder_groups`` refuses.
    """
    check_gravity(g, "constants.g_m_s2", CollapseError)
    runs_path = Path(raw_dir) / "runs.csv"
    runs = read_runs(runs_path, RUN_COLUMNS)
    groups = intruder_groups(runs, runs_path, CollapseError)
    events = read_table(
        Path(kin_dir) / "summary.csv", ("run", "stopped"), CollapseError, "kinematics summary"
    )
    drag_dir = Path(drag_dir)
    curves = {}
    for key, label, _ in groups:
        path = drag_dir / f"{label}.csv"
        if path.exists():
            curves[key] = read_table(path, ("z_cm", "int_h_kg"), CollapseError, "drag table")
    metrics, fits, tip_table = campaign_collapse(runs, events, curves, config, g)
    with staged_directory(out_dir, inputs=(raw_dir, kin_dir, drag_dir)) as out:
        write_csv(fits, out / "fits.csv")
        write_csv(tip_table, out / "tip.csv")
    write_metrics(metrics, metrics_path)
    return metrics


#: What ``campaign_collapse`` reads of runs.csv.
RUN_COLUMNS = ("target", "slope", "width_cm", "mass_kg", "grain_density_g_cm3", "series")


def campaign_collapse(
    runs: pd.DataFrame,
    summary: pd.DataFrame,
    curves: dict[tuple[str, float, float], pd.DataFrame],
    config: CollapseConfig,
    g: float,
) -> tuple[dict, pd.DataFrame, pd.DataFrame]:
    """The collapse stage's numbers from tables in memory (the stage and the ensemble's replay).

    ``runs`` has ``run`` and ``RUN_COLUMNS``, ``summary`` the kinematics events of each run,
    ``curves`` the drag table of each (target, slope, width) that has one. Returns the metrics,
    the fits table and the tip table.
    """
    events = runs.merge(summary, on="run")
    events = events[events["stopped"]]

    def curve(target: str, slope: float, width: float) -> pd.DataFrame | None:
        return curves.get((target, slope, width))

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
        "exponents": exponent_tests(widths, targets, density, tip_table, config),
        "repeat_series": repeat_stops(events),
        "fits": {row["group"]: {k: v for k, v in row.items() if k != "group"} for row in fits},
    }
    return metrics, pd.DataFrame(fits, columns=_fit_columns(fits)), tip_table


def exponent_tests(
    widths: dict[float, pd.DataFrame],
    targets: dict[str, pd.DataFrame],
    density: dict[str, float],
    tip_table: pd.DataFrame,
    config: CollapseConfig,
) -> dict:
    """Each family's exponent recovered from h beyond the tips, tested against eq. 8's.

    Width: h of each width at ``width_slope`` against w; density: h of each target at
    ``density_slope`` against rho_g; shape: h of the cones without a tip term (s up to
    ``tip_slope``) against 1 / (1 + s^q).
    """
    width_h = {w: plateau_slope(c, config.width_slope * w / 2.0) for w, c in widths.items()}
    tip = config.density_slope * config.density_width_cm / 2.0
    target_h = {t: plateau_slope(c, tip) for t, c in targets.items()}
    blunt = tip_table[tip_table["slope"] <= config.tip_slope] if len(tip_table) else tip_table
    found = {
        "width": power_exponent(
            list(width_h), [v[0] for v in width_h.values()], [v[1] for v in width_h.values()]
        ),
        "density": power_exponent(
            [density[t] for t in target_h],
            [v[0] for v in target_h.values()],
            [v[1] for v in target_h.values()],
        ),
        "shape": shape_exponent(
            blunt.get("slope", []),
            blunt.get("h_plateau_kg_m", []),
            blunt.get("h_plateau_err_kg_m", []),
        ),
    }
    return {family: exponent_test(*found[family], HYPOTHESES[family]) for family in HYPOTHESES}
