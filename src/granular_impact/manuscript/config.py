"""The sections of params.yaml that only the figures and the manuscript read: which drops the
single-intruder figures show, and whether the text carries the virtual experiment's validation."""

from __future__ import annotations

from dataclasses import dataclass

from granular_impact.schema import bounded


@dataclass(frozen=True)
class FiguresConfig:
    """The ``figures`` section."""

    trajectory_height_cm: float = bounded(90.0, gt=0.0)  # figure 4 (a, b): release height
    pairs_target: str = "sand"  # figure 5: the intruder whose pair analysis is shown
    pairs_slope: float = bounded(0.0, ge=0.0)
    pairs_width_cm: float = bounded(3.8, gt=0.0)


@dataclass(frozen=True)
class ManuscriptConfig:
    """The ``manuscript`` section."""

    # True: the virtual experiment's settings and checks (its metrics in metrics/, the numerics
    # report in paper/figures/numerics/) are in the text and must exist; false (lab mode): they
    # are left out and must not exist, so that a stale copy cannot slip into a lab's paper.
    validation: bool = True
