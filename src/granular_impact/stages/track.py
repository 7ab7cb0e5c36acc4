"""The ``track`` stage's body: every video of a raw folder tracked into a tracks folder.

The science of one video is ``granular_impact.analysis.tracking``; this module reads the runs
table, spreads the videos over workers and writes the folder whole or not at all.
"""

from __future__ import annotations

from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis import surface
from granular_impact.analysis.config import TrackerConfig
from granular_impact.analysis.tracking import (
    Lock,
    TrackingError,
    lock_and_track,
)
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.io.runs import read_runs
from granular_impact.workers import SchedulerError, map_runs


def _track_run(
    job: tuple[str, Path, float, Path | None, bool], settings: TrackerConfig, out_dir: Path
) -> dict:
    """Track one run's video into ``out_dir/<run>.csv``; return its quality counts and its
    contact row (``surface.measure_contact``)."""
    run_id, video, cm_per_px, still, flat = job
    tracked = lock_and_track(video, cm_per_px, settings=settings)
    track = tracked.track
    write_csv(track, out_dir / f"{run_id}.csv")
    counts = track["quality"].value_counts()
    return {
        "run": run_id,
        "frames": len(track),
        **{q: int(counts.get(q, 0)) for q in ("ok", "lost", "edge")},
        "spliced": tracked.spliced,
        "window_top_px": tracked.window[0],
        "window_bottom_px": tracked.window[1],
        "col_start_px": tracked.columns[0],
        "col_stop_px": tracked.columns[1],
        "travel_px": tracked.travel_px,
        "drift_px": tracked.drift_px,
        "shake_px": tracked.shake_px,
        **_lock_columns(tracked.lock),
        **surface.measure_contact(video, tracked, still, flat, settings),
    }


def _lock_columns(lock: Lock) -> dict:
    """The lock's score, and where the runner-up's moving edges were and their score (empty
    without one): what the tracker chose over what."""
    runner = lock.runner_up
    rows, cols = (runner.rows, runner.cols) if runner else ((np.nan,) * 2, (np.nan,) * 2)
    return {
        "lock_score": lock.chosen.score,
        "runner_up_top_px": rows[0],
        "runner_up_bottom_px": rows[1],
        "runner_up_col_start_px": cols[0],
        "runner_up_col_stop_px": cols[1],
        "runner_up_score": runner.score if runner else np.nan,
    }


def track_campaign(
    raw_dir: str | Path,
    tracks_dir: str | Path,
    settings: TrackerConfig,
    workers: int,
    scheduler_address: str | None = None,
) -> pd.DataFrame:
    """``track_video`` for every run of a raw folder, spread over workers.

    Parameters
    ----------
    raw_dir
        Folder with ``runs.csv`` (columns ``run, video, cm_per_px``; ``contact_video`` and
        ``slope`` where known) and the videos it lists.
    tracks_dir
        Output folder: ``<run>.csv`` per run and ``summary.csv`` (with each run's contact row,
        measured from its own opening frames and its ``contact_video``); it appears complete or
        not at all.
    settings
        The tracker's knobs.
    workers
        Local worker processes (1: in this process).
    scheduler_address
        A running Dask scheduler to use instead of local workers; one that does not answer is
        refused (``TrackingError`` naming ``tracking.scheduler_address``).

    Returns
    -------
    pandas.DataFrame
        One row per run: frames, the counts of ``ok``, ``lost`` and ``edge`` frames, the ok
        frames flagged lost for resuming away from the motion (``spliced``), the marker's
        window and columns, its ``travel_px``, how far its columns followed it sideways
        (``drift_px``, largest in magnitude, signed), the camera's largest shake taken out
        of z (``shake_px``), the score of its moving edges (``lock_score``) and where the
        runner-up's were and their score (``runner_up_*``), and the contact:
        ``contact_row_px`` (the run's own, ``surface.contact_row``), ``contact_source``,
        ``surface_row_px`` (its bed surface), ``still_contact_row_px`` (the marker's row in the
        still) and ``contact_shift_px`` (the run's contact row minus the still's).
    """
    raw_dir = Path(raw_dir)
    runs = read_runs(raw_dir / "runs.csv", ("video", "cm_per_px"))
    stills = runs["contact_video"] if "contact_video" in runs.columns else [None] * len(runs)
    slopes = pd.to_numeric(runs["slope"]) if "slope" in runs.columns else [np.nan] * len(runs)
    jobs = [
        (
            r.run,
            raw_dir / r.video,
            float(r.cm_per_px),
            raw_dir / s if isinstance(s, str) else None,
            bool(slope == 0.0),
        )
        for r, s, slope in zip(runs.itertuples(), stills, slopes, strict=True)
    ]
    for run_id, video, _, still, _ in jobs:
        for path in (video, still):
            if path is not None and not path.exists():
                raise TrackingError(
                    f"{raw_dir / 'runs.csv'}: run {run_id!r} lists {path}, which does not exist"
                )
    with staged_directory(tracks_dir, inputs=(raw_dir,)) as out:
        work = partial(_track_run, settings=settings, out_dir=out)
        try:
            rows = map_runs(
                work, jobs, workers=workers, desc="track", scheduler_address=scheduler_address
            )
        except SchedulerError as err:
            raise TrackingError(
                f"tracking.scheduler_address: {err}; start the scheduler, or set the address "
                f'to "" for local worker processes'
            ) from None
        summary = pd.DataFrame(rows)
        write_csv(summary, out / "summary.csv")
    return summary
