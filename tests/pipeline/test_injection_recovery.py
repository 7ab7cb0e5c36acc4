"""Injection-recovery: the mean model, with fluctuations and scatter off, through the whole chain.

Synthesis, tracking, kinematics and pair analysis run on three slopes of the shape series;
what comes out is compared with the truth the synthesis kept. The measured accuracies are
printed; the assertions are near what is achieved (t_stop within 1.6 frames, z_stop within
0.01 cm) or the issue's target (int h dz within 2 %, achieved 0.7-1.4 %), the last from 1 cm
for the flat intruder and from the tip length on for cones, where the tracking noise, not the
method, sets the limit (see the drag test).
"""

from __future__ import annotations

import dataclasses
import shutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.checks.config import CheckParams
from granular_impact.checks.validation import drag_errors, stop_errors
from granular_impact.experiment.synthesis import synthesize_campaign
from granular_impact.stages.drag import drag_campaign
from granular_impact.stages.kinematics import kinematics_campaign
from granular_impact.stages.track import track_campaign

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full


@pytest.fixture(scope="module")
def quiet_chain(
    tmp_path_factory: pytest.TempPathFactory, repo_params: CheckParams
) -> Iterator[Path]:
    """A campaign without fluctuations or scatter, through every analysis stage (removed after
    the module: its videos are 27 recordings)."""
    base = tmp_path_factory.mktemp("quiet")
    series = dataclasses.replace(repo_params.campaigns["paper"]["shape"], slopes=[0.0, 1.0, 2.1])
    quiet = dataclasses.replace(
        repo_params,
        campaigns={"quiet": {"shape": series}},
        synthesize=dataclasses.replace(
            repo_params.synthesize, campaign="quiet", fluctuations=False, scatter=False
        ),
    )
    synthesize_campaign(quiet, base / "raw", base / "truth")
    track_campaign(base / "raw", base / "tracks", quiet.tracking.method, workers=2)
    kinematics_campaign(
        base / "raw", base / "tracks", base / "kinematics", quiet.smoothing, quiet.constants.g_m_s2
    )
    drag_campaign(base / "raw", base / "kinematics", base / "drag", quiet.drag)
    yield base
    shutil.rmtree(base)


def test_stops_recovered(quiet_chain: Path) -> None:
    errors = stop_errors(
        pd.read_csv(quiet_chain / "kinematics" / "summary.csv"),
        pd.read_csv(quiet_chain / "truth" / "runs.csv"),
        30000.0,
    )
    assert len(errors) == 27
    print(
        f"\nt_stop error: max {errors['t_stop_error_frames'].abs().max():.2f} frames, "
        f"{(errors['t_stop_error_frames'].abs() <= 1).mean():.0%} within 1 frame; z_stop "
        f"error max {errors['z_stop_error_cm'].abs().max():.5f} cm"
    )
    # Achieved 0.0073 cm (0.18 px): the contact row is read from each run's own bed, within
    # about 0.2 px; the still's, identical to the bed in this scene without scatter, gave 5.7e-4.
    assert errors["z_stop_error_cm"].abs().max() < 0.01
    # The stop fit is unbiased on exact tracks (within 0.015 frame), but the scene's
    # fixed-pattern noise and vignetting give position errors that depend on where the band is,
    # which bend the slow approach to rest: up to 1.42 frames off (rms 0.60, mean -0.06; the
    # earlier cubic fit: 1.02, rms 0.46, its +0.5 frame model bias partly cancelling them).
    assert errors["t_stop_error_frames"].abs().max() <= 1.6
    # 1.0e-3 without the fixed pattern and vignetting; 2.6e-3 with them, for the slowest drop.
    assert errors["v_i_error_rel"].abs().max() < 3e-3


@pytest.mark.parametrize(
    ("group", "from_cm"), [("sand_s0_w3.8", 1.0), ("sand_s1_w3.8", 2.0), ("sand_s2.1_w3.8", 4.0)]
)
def test_integral_of_drag_recovered(quiet_chain: Path, group: str, from_cm: float) -> None:
    """Within 2 % of the truth from ``from_cm`` to the cutoff.

    From 1 cm for the flat intruder; a cone's int h dz grows like z^3 inside its tip (l_tip = 1.9
    cm for s = 1, 4 cm for s = 2.1), so there a small absolute error is a large relative one and
    the 2 % holds from about its tip length on.
    """
    recovered = pd.read_csv(quiet_chain / "drag" / f"{group}.csv")
    model = pd.read_csv(quiet_chain / "truth" / "models" / f"{group}.csv")
    result = drag_errors(recovered, model, from_cm)
    near = drag_errors(recovered, model, 1.0)
    print(
        f"\n{group}: max relative error {result['max_rel_error']:.4f} from {from_cm} cm to "
        f"{result['to_cm']:.2f} cm ({near['max_rel_error']:.3f} from 1 cm)"
    )
    assert result["max_rel_error"] < 0.02
    assert result["to_cm"] > from_cm + 2.0
    assert np.isfinite(recovered["h_kg_m"]).all()


def test_kinematics_do_not_depend_on_the_worker_count(
    quiet_chain: Path, repo_params: CheckParams, tmp_path: Path
) -> None:
    assert repo_params.smoothing.workers > 1  # the chain above ran on several processes
    one = dataclasses.replace(repo_params.smoothing, workers=1)
    kinematics_campaign(
        quiet_chain / "raw", quiet_chain / "tracks", tmp_path, one, repo_params.constants.g_m_s2
    )
    parallel = sorted((quiet_chain / "kinematics").iterdir())
    assert [p.name for p in parallel] == sorted(p.name for p in tmp_path.iterdir())
    for path in parallel:
        assert (tmp_path / path.name).read_bytes() == path.read_bytes(), path.name
