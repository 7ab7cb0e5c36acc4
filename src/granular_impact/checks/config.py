"""The section of params.yaml that only the checks against the truth read: the numerics report."""

from __future__ import annotations

from dataclasses import dataclass

from granular_impact.schema import bounded, choice


@dataclass(frozen=True)
class NumericsConfig:
    """The ``numerics`` section: the grids of the numerics report (never the analysis knobs)."""

    methods: list[str] = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    rtols: list[float] = bounded(gt=0.0, lt=1.0)
    reference_method: str = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    reference_rtol: float = bounded(gt=0.0, lt=1.0)
    max_evaluations: int = bounded(ge=100)
    # Per campaign (keys of ``campaigns``): the one ``synthesize.campaign`` names is used.
    runs: dict[str, list[str]]  # full-model drops of the work-precision
    groups: dict[str, list[str]]  # groups (``<target>_s<s>_w<w>``) whose runs are re-analysed
    width_fractions: list[float] = bounded(gt=0.0, lt=1.0)
    decimations: list[int] = bounded(ge=1, le=64)
    subsets: int = bounded(ge=1, le=1000)
    seed: int = bounded(ge=0)
