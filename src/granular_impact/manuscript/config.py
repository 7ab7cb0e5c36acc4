"""The section of params.yaml that only the figures read: which drops the single-intruder
figures show. (Whether the text carries the virtual experiment's validation is not a key: the
manuscript quotes the checks' reports where they exist.)"""

from __future__ import annotations

from dataclasses import dataclass

from granular_impact.schema import bounded


@dataclass(frozen=True)
class FiguresConfig:
    """The ``figures`` section."""

    trajectory_height_cm: float = bounded(90.0, gt=0.0, le=5000.0)  # fig. 4 (a, b): release height
    pairs_target: str = "sand"  # figure 5: the intruder whose pair analysis is shown
    pairs_slope: float = bounded(0.0, ge=0.0, le=20.0)
    pairs_width_cm: float = bounded(3.8, gt=0.0, le=20.0)
