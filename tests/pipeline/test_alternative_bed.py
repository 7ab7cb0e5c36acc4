"""An alternative bed through the whole chain, video included: the small campaign filmed on a
bed whose drag grows as w^1.5 instead of w^2, tracked and analysed by the unchanged pipeline.

The analysis does not know the bed; it must find the width exponent lower than on the default
bed by the difference put in (the same drops, so the drag fluctuations cancel in the
difference), and its replay without video must find the same."""

from __future__ import annotations

import json
import shutil
from collections.abc import Iterator
from pathlib import Path

import pytest

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.checks import config as checks
from granular_impact.checks.replay import Analysis, TrackerError, replay_campaign
from tests.helpers import copy_repository, dvc, edit_yaml

pytestmark = pytest.mark.full


def _width_exponent(repo: Path) -> float:
    collapse = json.loads((repo / "reports" / "stages" / "collapse.json").read_text())
    return collapse["exponents"]["width"]["value"]


@pytest.fixture(scope="module")
def other_bed(built_repo: Path, tmp_path_factory: pytest.TempPathFactory) -> Iterator[Path]:
    base = tmp_path_factory.mktemp("bed")
    repo = copy_repository(base / "repo", cache=built_repo / ".dvc" / "cache")
    edit_yaml(repo / "virtual" / "params.yaml", synthesize={"bed": "width_w1.5"})
    dvc(repo, "repro", "collapse")
    yield repo
    shutil.rmtree(base)


def test_the_chain_finds_a_bed_whose_drag_grows_as_w_to_the_1_5(
    built_repo: Path, other_bed: Path
) -> None:
    true_change = 2.0 - 1.5
    # Achieved: 0.53 (replay: 0.49-0.54 over six seeds of the small campaign).
    assert _width_exponent(built_repo) - _width_exponent(other_bed) == pytest.approx(
        true_change, abs=0.1
    )


def test_the_replay_of_that_bed_finds_what_the_video_chain_found(other_bed: Path) -> None:
    cfg = checks.load(other_bed / "virtual" / "params.yaml", other_bed / "params.yaml")
    collapse = params.section(other_bed / "params.yaml", "collapse", CollapseConfig)
    analysis = Analysis(cfg.smoothing, cfg.drag, collapse, cfg.constants.g_m_s2)
    error = TrackerError(cfg.ensemble.tracker_noise_px, cfg.ensemble.tracker_offset_px)
    replay = replay_campaign(cfg, error, analysis)
    assert replay.metrics["exponents"]["width"]["value"] == pytest.approx(
        _width_exponent(other_bed), abs=0.05
    )
