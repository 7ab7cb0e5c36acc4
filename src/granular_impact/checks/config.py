"""The checks' params: the ``numerics`` section (in ``virtual/params.yaml``), and ``load``, which
reads it with the virtual experiment's sections and the lab's analysis sections that the checks
re-run the analysis with."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granular_impact import params
from granular_impact.analysis.config import DragConfig, SmoothingConfig, TrackingConfig
from granular_impact.experiment.config import LAB_PARAMS, VIRTUAL_PARAMS, Experiment, planned_names
from granular_impact.params import ParamsError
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


@dataclass(frozen=True)
class CheckParams(Experiment):
    """What the checks read: the virtual experiment, the numerics grids, and the analysis
    sections they re-run the analysis with."""

    numerics: NumericsConfig
    tracking: TrackingConfig
    smoothing: SmoothingConfig
    drag: DragConfig

    def check(self) -> None:
        """The virtual experiment's checks, and the numerics runs and groups of every campaign
        in it."""
        super().check()
        for name, campaign in self.campaigns.items():  # so that switching campaigns cannot fail
            _check_numerics(self.numerics, name, planned_names(campaign), list(self.campaigns))

    def numerics_runs(self) -> list[str]:
        """``numerics.runs`` of the selected campaign."""
        return self.numerics.runs[self.synthesize.campaign]

    def numerics_groups(self) -> list[str]:
        """``numerics.groups`` of the selected campaign."""
        return self.numerics.groups[self.synthesize.campaign]


def load(
    virtual_path: str | Path = VIRTUAL_PARAMS, lab_path: str | Path = LAB_PARAMS
) -> CheckParams:
    """The checks' sections from ``virtual_path``, the analysis' and ``constants`` from
    ``lab_path``."""
    return params.load(CheckParams, virtual_path, lab_path)


def _check_numerics(
    numerics: NumericsConfig, campaign: str, planned: dict[str, set[str]], campaigns: list[str]
) -> None:
    """``numerics.runs`` and ``numerics.groups`` of ``campaign`` name its drops and groups."""
    for key, names in planned.items():
        per_campaign: dict[str, list[str]] = getattr(numerics, key)
        for name in per_campaign:
            if name not in campaigns:
                raise ParamsError(
                    f"numerics.{key}.{name}: no such campaign ({', '.join(campaigns)})"
                )
        if campaign not in per_campaign:
            raise ParamsError(f"numerics.{key} has no entry for campaign {campaign!r}")
        missing = [name for name in per_campaign[campaign] if name not in names]
        if missing:
            raise ParamsError(
                f"numerics.{key}.{campaign}: {', '.join(missing)} not in campaign {campaign!r} "
                f"(its {len(names)} {key} include {', '.join(sorted(names)[:3])}, ...)"
            )
