"""The runs of a campaign, expanded from the series in ``virtual/params.yaml``.

A run is one drop: an intruder, a target, a release height and a repetition index. Series
overlap (the flat intruder in sand belongs to the shape and the target series); such a run is
performed once and lists every series that asked for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import pandas as pd

from granular_impact.experiment.config import Experiment
from granular_impact.geometry import Intruder
from granular_impact.schema import run_label

#: Columns of ``data/raw/runs.csv``: what a lab records for each of its drops.
RUNS_COLUMNS = [
    "run",
    "series",
    "slope",
    "width_cm",
    "mass_kg",
    "tip_length_cm",
    "target",
    "grain_density_g_cm3",
    "grain_diameter_mm",
    "release_height_cm",
    "frame_rate_hz",
    "cm_per_px",
    "contact_video",
    "shutter_s",
    "instruments",
    "video",
    "accelerometer",
]


@dataclass(frozen=True)
class Run:
    """One planned drop."""

    run_id: str
    series: tuple[str, ...]
    intruder: Intruder
    target: str
    release_height_cm: float
    repeat: int
    accelerometer: bool

    @property
    def video_path(self) -> str:
        return f"videos/{self.run_id}.cih"

    @property
    def framing(self) -> str:
        """The camera setup the run shares with every drop of its intruder into its target."""
        return f"{self.target}_{self.intruder.label}"

    @property
    def contact_path(self) -> str:
        """The still of the intruder resting on the bed, recorded once per framing."""
        return f"calibration/{self.framing}.cih"

    @property
    def accel_path(self) -> str:
        return f"accel/{self.run_id}.csv" if self.accelerometer else ""


def run_id(target: str, intruder: Intruder, height_cm: float, repeat: int) -> str:
    """Readable, stable identifier, e.g. ``sand_s1.4_w3.8_h90_1``."""
    return run_label(target, intruder.slope, intruder.width_cm, height_cm, repeat)


def plan(params: Experiment) -> list[Run]:
    """All runs of the selected campaign, sorted by id so every listing is deterministic."""
    merged: dict[str, dict] = {}
    for series_name, series in params.campaign().items():
        for target in series.targets:
            for width in series.widths_cm:
                for slope in series.slopes:
                    intruder = Intruder(slope, width, params.intruder.mass_kg)
                    for height in series.heights_cm:
                        for repeat in range(1, series.repeats + 1):
                            rid = run_id(target, intruder, height, repeat)
                            entry = merged.setdefault(
                                rid,
                                {
                                    "intruder": intruder,
                                    "target": target,
                                    "height": height,
                                    "repeat": repeat,
                                    "series": [],
                                    "accelerometer": False,
                                },
                            )
                            entry["series"].append(series_name)
                            entry["accelerometer"] |= series.accelerometer
    return [
        Run(
            rid,
            tuple(e["series"]),
            e["intruder"],
            e["target"],
            e["height"],
            e["repeat"],
            e["accelerometer"],
        )
        for rid, e in sorted(merged.items())
    ]


def runs_table(runs: list[Run], params: Experiment) -> pd.DataFrame:
    """The ``runs.csv`` table: one row per run, units in the column names.

    ``contact_video`` names the still of the intruder resting with its tip on the bed surface,
    filmed in the run's framing: the track stage measures z = 0 from it.
    """
    cam = params.camera
    rows = []
    for run in runs:
        target = params.targets[run.target]
        rows.append(
            {
                "run": run.run_id,
                "series": "+".join(run.series),
                "slope": run.intruder.slope,
                "width_cm": run.intruder.width_cm,
                "mass_kg": run.intruder.mass_kg,
                "tip_length_cm": run.intruder.tip_length_cm,
                "target": run.target,
                "grain_density_g_cm3": target.grain_density_g_cm3,
                "grain_diameter_mm": target.grain_diameter_mm,
                "release_height_cm": run.release_height_cm,
                "frame_rate_hz": cam.frame_rate_hz,
                "cm_per_px": cam.cm_per_px,
                "contact_video": run.contact_path,
                "shutter_s": cam.shutter_s,
                "instruments": "camera+accelerometer" if run.accelerometer else "camera",
                "video": run.video_path,
                "accelerometer": run.accel_path,
            }
        )
    return pd.DataFrame(rows, columns=RUNS_COLUMNS)
