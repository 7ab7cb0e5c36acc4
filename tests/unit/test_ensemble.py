"""The ensemble's bookkeeping: campaigns and seeds, the beds' verdicts, the power, the table."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.checks import ensemble
from granular_impact.params import ParamsError
from tests.helpers import load_params, write_params

BEDS = {"default": 4, "width_w1.5": 3, "shape_1_plus_s": 2}


def test_every_campaign_has_its_own_seed() -> None:
    jobs = ensemble.jobs(BEDS, 7)
    assert [bed for bed, _ in jobs] == ["default"] * 4 + ["width_w1.5"] * 3 + ["shape_1_plus_s"] * 2
    seeds = [seed for _, seed in jobs]
    assert len(set(seeds)) == len(seeds) and min(seeds) == 7


def _table(rng: np.random.Generator) -> pd.DataFrame:
    """Campaigns whose exponents scatter about each bed's true ones with known sigmas."""
    rows = []
    truth = {"default": (2.0, 2.0, 1.0), "width_w1.5": (1.5, 2.0, 1.0)}
    for bed, count in (("default", 400), ("width_w1.5", 400)):
        for seed in range(count):
            row = {"bed": bed, "seed": seed}
            for family, true, sigma in zip(
                ("width", "shape", "density"), truth[bed], (0.1, 0.5, 0.2), strict=True
            ):
                value = true + sigma * rng.standard_normal()
                hypothesis = {"width": 2.0, "shape": 2.0, "density": 1.0}[family]
                row |= {
                    f"{family}_exponent": value,
                    f"{family}_exponent_err": sigma,
                    f"{family}_pull": (value - hypothesis) / sigma,
                }
            rows.append(row)
    return pd.DataFrame(rows)


def test_verdicts_and_power_of_known_ensembles() -> None:
    table = _table(np.random.default_rng(2))
    verdicts = ensemble.bed_verdicts(table, load_params())
    width = verdicts.set_index(["bed", "family"]).loc[("width_w1.5", "width")]
    assert width["exponent_mean"] == pytest.approx(1.5, abs=0.02)
    assert width["exponent_std"] == pytest.approx(0.1, rel=0.1)
    assert width["rejected_fraction"] == pytest.approx(0.98, abs=0.02)  # a 5-sigma shift
    default = verdicts.set_index(["bed", "family"]).loc[("default", "width")]
    assert default["rejected_fraction"] < 0.02
    assert default["consistent_fraction"] == pytest.approx(0.954, abs=0.03)
    power = ensemble.power(verdicts, "default", drops_per_intruder=13)
    assert power["width"]["difference_3_sigma"] == pytest.approx(0.3, rel=0.1)
    needed = power["width"]["alternatives"]["width_w1.5"]["drops_per_intruder_3_sigma"]
    assert needed == pytest.approx(13 * (0.3 / 0.5) ** 2, rel=0.2)
    tex = ensemble.beds_table_tex(verdicts, "default")
    assert tex.count(r"\\") >= 5 and "& $w^{1.5}$ &" in tex and "1.50" in tex
    undetermined = verdicts.assign(exponent_mean=np.nan)
    assert "nan" not in ensemble.beds_table_tex(undetermined, "default").lower()


def test_ensemble_stats_count_the_campaigns_that_make_the_std() -> None:
    """49 campaigns between 2 and 14 % and one at 138 %: the standard deviation is the outlier's,
    the bulk's is the 49's; a NaN campaign is left out."""
    bulk = np.linspace(0.02, 0.14, 49)
    stats = ensemble.ensemble_stats(np.concatenate([bulk, [1.38, np.nan]]))
    assert stats["outliers"] == 1 and stats["median"] == pytest.approx(np.median(bulk), rel=0.03)
    assert stats["std_bulk"] == pytest.approx(np.std(bulk, ddof=1))
    assert stats["std"] > 5 * stats["std_bulk"]
    assert ensemble.ensemble_stats(bulk)["outliers"] == 0


@pytest.mark.parametrize(
    ("beds", "message"),
    [
        ({"default": 5, "no_such_bed": 3}, "ensemble.campaigns.paper.no_such_bed: no such bed"),
        ({"width_w1.5": 5, "default": 3}, "the first bed, 'width_w1.5', is the reference"),
        ({"default": 1}, "ensemble.campaigns.paper.default = 1: at least 2"),
        ({"default": 5000}, "more than 2000"),
    ],
)
def test_ensemble_params_are_checked(tmp_path: Path, beds: dict, message: str) -> None:
    campaigns = load_params().ensemble.campaigns | {"paper": beds}
    path = write_params(tmp_path / "params.yaml", ensemble={"campaigns": campaigns})
    with pytest.raises(ParamsError, match=message.replace("(", r"\(").replace("[", r"\[")):
        load_params(path)


def test_a_breaking_bed_is_named_by_its_law() -> None:
    assert ensemble.bed_law_tex("width", 1.5) == "$w^{1.5}$"
    assert ensemble.bed_law_tex("shape", 1.0) == "$1/(1+s)$"
    assert ensemble.bed_law_tex("density", 1.5) == "$\\rho_g^{1.5}$"
