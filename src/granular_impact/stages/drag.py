"""The ``drag`` stage's body: int h dz and h(z) of every intruder and target of a campaign. The
science of one group is ``granular_impact.analysis.drag``."""

from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd

from granular_impact.analysis.config import DragConfig
from granular_impact.analysis.drag import (
    DragError,
    energies_on_grid,
    integral_of_drag,
    pair_table,
    read_events,
    read_kinematics,
)
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.io.runs import group_label, read_runs


def drag_campaign(
    raw_dir: str | Path, kin_dir: str | Path, out_dir: str | Path, config: DragConfig
) -> pd.DataFrame:
    """``group_drag`` of every intruder and target of a raw folder with at least two runs.

    Parameters
    ----------
    raw_dir
        Folder with ``runs.csv`` (``run, target, slope, width_cm, mass_kg``).
    kin_dir
        The kinematics stage's folder: ``<run>.csv`` and ``summary.csv``.
    out_dir
        Output folder: ``<group>.csv`` per group (``group_drag``), ``pairs/<group>.csv``
        (``pair_table``) and ``summary.csv`` (with where each curve ends: ``z_max_cm``, and
        ``kp_end``, its K_p there).
    config
        The ``drag`` section.

    Returns
    -------
    pandas.DataFrame
        One row per group: pairs used and dropped, or why the group gave no curve. A run alone
        in its group is in no pair: such runs are named in a warning.

    Raises
    ------
    DragError
        A run of ``runs.csv`` without events, events or kinematics that are not finite (K_i_J
        must be > 0), or a stop deeper than its run's kinematics reach.
    """
    runs = read_runs(Path(raw_dir) / "runs.csv", ("target", "slope", "width_cm", "mass_kg"))
    summary = read_events([Path(kin_dir) / "summary.csv"], list(runs["run"]))
    rows, alone = [], []
    with staged_directory(out_dir, inputs=(raw_dir, kin_dir)) as out:
        for (target, slope, width), group in runs.groupby(["target", "slope", "width_cm"]):
            label = group_label(target, slope, width)
            if len(group) < 2:
                alone.append(f"{group['run'].iloc[0]} ({label})")
                continue
            keys = {"group": label, "target": target, "slope": slope, "width_cm": width}
            kinematics = [read_kinematics(Path(kin_dir) / f"{run}.csv") for run in group["run"]]
            events, mass_kg = summary.loc[group["run"]], float(group["mass_kg"].iloc[0])
            # group_drag's two steps, so that the pair table shares the gridded energies
            z_grid, energies = energies_on_grid(kinematics, events, mass_kg, config.dz_cm)
            try:
                table, stats = integral_of_drag(
                    energies, events["K_i_J"].to_numpy(), mass_kg, config
                )
            except DragError as err:  # e.g. repeats at one height: reported, not fatal
                rows.append({**keys, "runs": len(group), "pairs_used": 0, "note": str(err)})
                continue
            write_csv(table, out / f"{label}.csv")
            write_csv(pair_table(z_grid, energies, events, config), out / "pairs" / f"{label}.csv")
            end = {"z_max_cm": float(table["z_cm"].iloc[-1]), "kp_end": float(table["kp"].iloc[-1])}
            rows.append({**keys, **stats, **end})
        result = pd.DataFrame(rows)
        write_csv(result, out / "summary.csv")
    if alone:
        warnings.warn(
            f"{len(alone)} run(s) alone in their group, so in no pair: {', '.join(alone)}",
            stacklevel=2,
        )
    return result
