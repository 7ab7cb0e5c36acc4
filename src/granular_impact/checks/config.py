"""The checks' params: the ``numerics`` and ``ensemble`` sections (in ``virtual/params.yaml``),
and ``load``, which reads them with the virtual experiment's sections and the lab's analysis
sections that the checks re-run the analysis with."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from granular_impact import params
from granular_impact.analysis.config import (
    HYPOTHESES,
    DragConfig,
    SmoothingConfig,
    TrackingConfig,
)
from granular_impact.experiment.config import LAB_PARAMS, VIRTUAL_PARAMS, Experiment, planned_names
from granular_impact.params import ParamsError
from granular_impact.schema import MAX_SEED, bounded, choice


@dataclass(frozen=True)
class NumericsConfig:
    """The ``numerics`` section: the grids of the numerics report (never the analysis knobs)."""

    methods: list[str] = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    rtols: list[float] = bounded(gt=0.0, lt=1.0)
    reference_method: str = choice("RK45", "DOP853", "Radau", "BDF", "LSODA")
    reference_rtol: float = bounded(gt=0.0, lt=1.0)
    max_evaluations: int = bounded(ge=100, le=10_000_000)
    # Per campaign (keys of ``campaigns``): the one ``synthesize.campaign`` names is used.
    runs: dict[str, list[str]]  # full-model drops of the work-precision
    groups: dict[str, list[str]]  # groups (``<target>_s<s>_w<w>``) whose runs are re-analysed
    width_fractions: list[float] = bounded(gt=0.0, lt=1.0)
    decimations: list[int] = bounded(ge=1, le=64)
    subsets: int = bounded(ge=1, le=1000)
    seed: int = bounded(ge=0, le=MAX_SEED)


@dataclass(frozen=True)
class EnsembleConfig:
    """The ``ensemble`` section: replayed campaigns of the selected campaign's design per bed."""

    campaigns: dict[str, dict[str, int]]  # per campaign: bed -> campaigns (the first: reference)
    first_seed: int = bounded(ge=0, le=MAX_SEED // 2)  # room for the ensemble's seeds after it
    tracker_noise_px: float = bounded(ge=0.0, le=10.0)
    tracker_offset_px: float = bounded(ge=0.0, le=10.0)
    workers: int = bounded(ge=1, le=64)


#: Campaigns of one ensemble at most (each costs seconds).
MAX_ENSEMBLE = 2000


@dataclass(frozen=True)
class CheckParams(Experiment):
    """What the checks read: the virtual experiment, the numerics grids, and the analysis
    sections they re-run the analysis with."""

    numerics: NumericsConfig
    ensemble: EnsembleConfig
    tracking: TrackingConfig
    smoothing: SmoothingConfig
    drag: DragConfig

    def check(self) -> None:
        """The virtual experiment's checks, and the numerics runs and groups of every campaign
        in it."""
        super().check()
        for name, campaign in self.campaigns.items():  # so that switching campaigns cannot fail
            _check_numerics(self.numerics, name, planned_names(campaign), list(self.campaigns))
        _check_ensemble(self.ensemble, self.synthesize.campaign, self.beds)

    def numerics_runs(self) -> list[str]:
        """``numerics.runs`` of the selected campaign."""
        return self.numerics.runs[self.synthesize.campaign]

    def numerics_groups(self) -> list[str]:
        """``numerics.groups`` of the selected campaign."""
        return self.numerics.groups[self.synthesize.campaign]

    def ensemble_beds(self) -> dict[str, int]:
        """``ensemble.campaigns`` of the selected campaign: bed -> number of campaigns."""
        return self.ensemble.campaigns[self.synthesize.campaign]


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


def _check_ensemble(ensemble: EnsembleConfig, campaign: str, beds: dict) -> None:
    """The selected campaign has an ensemble of known beds, of at least two campaigns each, the
    first bed with the hypotheses' exponents; the total is bounded."""
    if campaign not in ensemble.campaigns:
        raise ParamsError(f"ensemble.campaigns has no entry for campaign {campaign!r}")
    counts = ensemble.campaigns[campaign]
    where = f"ensemble.campaigns.{campaign}"
    if not counts:
        raise ParamsError(f"{where} names no bed")
    for bed, count in counts.items():
        if bed not in beds:
            raise ParamsError(f"{where}.{bed}: no such bed ({', '.join(sorted(beds))})")
        if count < 2:
            raise ParamsError(f"{where}.{bed} = {count}: at least 2 campaigns give a spread")
    if sum(counts.values()) > MAX_ENSEMBLE:
        raise ParamsError(f"{where}: {sum(counts.values())} campaigns, more than {MAX_ENSEMBLE}")
    first = next(iter(counts))
    exponents = beds[first]
    hypotheses = (exponents.width_exponent, exponents.shape_exponent, exponents.density_exponent)
    if hypotheses != (HYPOTHESES["width"], HYPOTHESES["shape"], HYPOTHESES["density"]):
        raise ParamsError(
            f"{where}: the first bed, {first!r}, is the reference and must have the hypotheses' "
            f"exponents (width 2, shape 2, density 1)"
        )
