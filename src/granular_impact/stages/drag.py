"""The ``drag`` stage's body: int h dz and h(z) of every intruder and target of a campaign. The
science of one group is ``granular_impact.analysis.drag``; the groups themselves, which the
collapse stage shares, are ``intruder_groups``."""

from __future__ import annotations

import warnings
from pathlib import Path

import pandas as pd

from granular_impact.analysis.config import DragConfig
from granular_impact.analysis.drag import (
    SAME_RTOL,
    DragError,
    check_impact_energies,
    energies_on_grid,
    integral_of_drag,
    pair_table,
    read_events,
    read_kinematics,
)
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.io.runs import group_label, read_runs

#: The columns of runs.csv whose values make a group: one intruder in one target.
GROUP_KEYS = ["target", "slope", "width_cm"]


def intruder_groups(
    runs: pd.DataFrame, path: Path, error: type[Exception]
) -> list[tuple[tuple, str, pd.DataFrame]]:
    """The runs of each intruder in each target: (target, slope, width), the group's label and
    its rows, in the order of the keys.

    Refused with ``error``, naming ``path`` and the runs: a run without a target (grouping
    would drop it); two groups with one label (``group_label`` keeps 6 significant digits, and
    a label names files, which some file systems compare without case: one group's tables
    would overwrite the other's); a group whose masses differ by more than SAME_RTOL (its drag
    and stopping laws take one mass).
    """
    empty = runs["target"].isna() | (runs["target"].astype(str).str.strip() == "")
    if empty.any():
        raise error(
            f"{path}: run {runs.loc[empty, 'run'].iloc[0]!r} has an empty target; every run "
            "needs the bed it was dropped into"
        )
    groups, seen = [], {}
    for key, group in runs.groupby(GROUP_KEYS):
        label = group_label(*key)
        first_key, first_run = seen.setdefault(label.casefold(), (key, group["run"].iloc[0]))
        if first_key != key:
            raise error(
                f"{path}: runs {first_run!r} ({_keys(first_key)}) and {group['run'].iloc[0]!r} "
                f"({_keys(key)}) are different groups with one name, {label!r}: give them one "
                "value, or values that differ within 6 significant digits and not only in case"
            )
        masses = group["mass_kg"].to_numpy(dtype=float)
        if masses.max() - masses.min() > SAME_RTOL * masses.max():
            light, heavy = group["run"].iloc[masses.argmin()], group["run"].iloc[masses.argmax()]
            raise error(
                f"{path}: group {label!r} has more than one mass_kg: run {light!r} "
                f"{masses.min():.10g}, run {heavy!r} {masses.max():.10g}; one intruder has one "
                "mass (a typo?)"
            )
        groups.append((key, label, group))
    return groups


def _keys(key: tuple) -> str:
    """A group's key values as runs.csv names them, every digit shown."""
    shown = [value if isinstance(value, str) else float(value) for value in key]
    return ", ".join(f"{name} {value!r}" for name, value in zip(GROUP_KEYS, shown, strict=True))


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
        must be > 0), a K_i_J that is not m v_i^2 / 2, a stop deeper than its run's kinematics
        reach, or groups that ``intruder_groups`` refuses.
    """
    runs_path = Path(raw_dir) / "runs.csv"
    runs = read_runs(runs_path, (*GROUP_KEYS, "mass_kg"))
    groups = intruder_groups(runs, runs_path, DragError)
    summary_path = Path(kin_dir) / "summary.csv"
    summary = read_events([summary_path], list(runs["run"]))
    masses = runs["mass_kg"].to_numpy(dtype=float)
    check_impact_energies(summary, masses, summary_path, f"mass_kg of {runs_path}")
    rows, alone = [], []
    with staged_directory(out_dir, inputs=(raw_dir, kin_dir)) as out:
        for (target, slope, width), label, group in groups:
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
