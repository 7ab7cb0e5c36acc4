"""The replay (no video) against the full chain, on the session's small campaign: the same drops,
so the same events and headline numbers, within the errors the ensemble gives them."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact import params
from granular_impact.analysis.config import CollapseConfig
from granular_impact.checks import config as checks
from granular_impact.checks.ensemble import headline
from granular_impact.checks.replay import Analysis, TrackerError, replay_campaign


@pytest.fixture(scope="module")
def replayed(built_repo: Path) -> tuple:
    cfg = checks.load(built_repo / "virtual" / "params.yaml", built_repo / "params.yaml")
    collapse = params.section(built_repo / "params.yaml", "collapse", CollapseConfig)
    analysis = Analysis(cfg.smoothing, cfg.drag, collapse, cfg.constants.g_m_s2)
    error = TrackerError(cfg.ensemble.tracker_noise_px, cfg.ensemble.tracker_offset_px)
    return cfg, replay_campaign(cfg, error, analysis)


def test_the_replay_gives_each_runs_events(built_repo: Path, replayed: tuple) -> None:
    cfg, replay = replayed
    full = pd.read_csv(built_repo / "data" / "kinematics" / "summary.csv").set_index("run")
    mine = replay.events.set_index("run").loc[full.index]
    # Achieved on the small campaign: K_i 0.2 %, z_stop 0.01 cm, t_stop 2 frames.
    assert np.max(np.abs(mine["K_i_J"] / full["K_i_J"] - 1)) < 0.01
    assert np.max(np.abs(mine["z_stop_cm"] - full["z_stop_cm"])) < 0.05
    frames = np.abs(mine["t_stop_s"] - full["t_stop_s"]) * cfg.camera.frame_rate_hz
    assert np.max(frames) < 10


def test_the_replay_gives_the_headline_numbers_within_their_errors(
    built_repo: Path, replayed: tuple
) -> None:
    _, replay = replayed
    collapse = json.loads((built_repo / "reports" / "stages" / "collapse.json").read_text())
    tips = pd.read_csv(built_repo / "data" / "collapse" / "tip.csv")
    full = headline(collapse, tips)
    mine = headline(replay.metrics, replay.tips)
    errors = json.loads((built_repo / "reports" / "stages" / "ensemble.json").read_text())
    compared = []
    for key, stats in errors["headline"].items():
        if key in full and isinstance(full[key], float) and np.isfinite(full[key]) and stats["std"]:
            assert abs(mine[key] - full[key]) <= 2.0 * stats["std"], key
            compared.append(key)
    assert len(compared) >= 10, compared
