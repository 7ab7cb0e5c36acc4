"""Granular impact: from raw high-speed videos of conical intruders to the manuscript.

What a lab calls, one run or one folder at a time (the DVC stages call the same functions)::

    from granular_impact import SmoothingConfig, Video, kinematics, track_video

    video = Video("run07.cihx")                        # a Photron recording, memory-mapped
    track_video("run07.cihx", cm_per_px=0.04).to_csv("run07_track.csv", index=False)
    frame, events = kinematics("run07_track.csv", mass_kg=0.101, slope=0.0,
                               config=SmoothingConfig(), g=9.81)
    # events: t_impact_s, v_i_m_s, K_i_J, t_stop_s, z_stop_cm, stopped, sigma_frames

The names below are imported on first use, so that ``import granular_impact.params`` (which
every stage does first) stays free of numerical libraries.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

#: Public name -> the module that defines it.
_API = {
    # io: recordings and the runs table
    "Video": "granular_impact.io.photron",
    "read_header": "granular_impact.io.photron",
    "read_runs": "granular_impact.io.runs",
    # analysis: one run or one group
    "Roi": "granular_impact.analysis.tracking",
    "track_video": "granular_impact.analysis.tracking",
    "kinematics": "granular_impact.analysis.kinematics",
    "group_drag": "granular_impact.analysis.drag",
    "fit_law": "granular_impact.analysis.collapse",
    "z_stop_law": "granular_impact.analysis.collapse",
    "t_stop_law": "granular_impact.analysis.collapse",
    "shape_collapse": "granular_impact.analysis.collapse",
    "scaled_spread": "granular_impact.analysis.collapse",
    # stages: a whole raw folder, as the DVC stages run it
    "track_campaign": "granular_impact.stages.track",
    "kinematics_campaign": "granular_impact.stages.kinematics",
    "drag_campaign": "granular_impact.stages.drag",
    "collapse_campaign": "granular_impact.stages.collapse",
    # their settings (sections of params.yaml)
    "TrackerConfig": "granular_impact.analysis.config",
    "SmoothingConfig": "granular_impact.analysis.config",
    "DragConfig": "granular_impact.analysis.config",
    "CollapseConfig": "granular_impact.analysis.config",
}
__all__ = sorted(_API)


def __getattr__(name: str) -> Any:
    if name not in _API:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(_API[name]), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return __all__
