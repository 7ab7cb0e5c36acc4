"""The ``kinematics`` stage's body: every track of a campaign turned into v(t), a(t) and its
events. The science of one track is ``granular_impact.analysis.kinematics``."""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.config import SmoothingConfig, check_gravity
from granular_impact.analysis.kinematics import KinematicsError, kinematics
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.io.runs import read_runs
from granular_impact.io.tables import read_table
from granular_impact.workers import map_runs


def _kinematics_run(job: tuple, config: SmoothingConfig, g: float, tracks: Path, out: Path) -> dict:
    """Kinematics of one run (``run, mass_kg, slope, z_contact_cm``) into ``out/<run>.csv``."""
    run_id, mass_kg, slope, contact = job
    frame, summary = kinematics(tracks / f"{run_id}.csv", mass_kg, slope, config, g, contact)
    write_csv(frame, out / f"{run_id}.csv")
    return {"run": run_id, **summary}


def read_contacts(path: Path, runs: pd.Series) -> dict[str, float]:
    """Each run's contact row (px) from the track stage's summary; NaN where none was measured."""
    table = read_table(path, ("run", "contact_row_px"), KinematicsError, "track summary")
    measured = pd.to_numeric(table["contact_row_px"], errors="coerce")
    rows = dict(zip(table["run"], measured, strict=True))
    missing = [r for r in runs if r not in rows]
    if missing:
        raise KinematicsError(f"{path}: run {missing[0]!r} of runs.csv was not tracked")
    return {r: float(rows[r]) for r in runs}


def kinematics_campaign(
    raw_dir: str | Path,
    tracks_dir: str | Path,
    out_dir: str | Path,
    config: SmoothingConfig,
    g: float,
) -> pd.DataFrame:
    """``kinematics`` of every run of a raw folder, spread over ``config.workers`` processes.

    Parameters
    ----------
    raw_dir
        Folder with ``runs.csv`` (``run, mass_kg, slope, cm_per_px``).
    tracks_dir
        The tracks, ``<run>.csv``, and their ``summary.csv`` with each run's measured
        ``contact_row_px`` (empty: the impact is found in the track itself).
    out_dir
        Output folder: ``<run>.csv`` per run and ``summary.csv``.
    config
        The ``smoothing`` section.
    g
        Gravity (m/s^2), ``constants.g_m_s2`` (``check_gravity``).

    Returns
    -------
    pandas.DataFrame
        The events of every run, one row each (the content of ``summary.csv``).

    Raises
    ------
    KinematicsError
        A g off the Earth's, before any work, or a track that ``kinematics`` refuses.
    """
    check_gravity(g, "constants.g_m_s2", KinematicsError)
    raw_dir, tracks_dir = Path(raw_dir), Path(tracks_dir)
    runs = read_runs(raw_dir / "runs.csv", ("mass_kg", "slope", "cm_per_px"))
    contact = read_contacts(tracks_dir / "summary.csv", runs["run"])
    jobs = [
        (
            run.run,
            float(run.mass_kg),
            float(run.slope),
            contact[run.run] * run.cm_per_px if np.isfinite(contact[run.run]) else None,
        )
        for run in runs.itertuples()
    ]
    with staged_directory(out_dir, inputs=(raw_dir, tracks_dir)) as out:
        work = partial(_kinematics_run, config=config, g=g, tracks=tracks_dir, out=out)
        table = pd.DataFrame(map_runs(work, jobs, workers=config.workers, desc="kinematics"))
        write_csv(table, out / "summary.csv")
    return table
