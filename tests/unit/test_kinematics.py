"""Kinematics against exact tracks: smoothing exact on a parabola, impact and stop of a
closed-form drop, and refusals of gaps and of a filter wider than the record."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.kinematics import KinematicsError, kinematics, smooth_derivatives
from tests.helpers import MASS, G, constant_drag_track, write_track


def test_events_from_an_exact_track(tmp_path: Path) -> None:
    t, z, truth = constant_drag_track(3.0, 1.3e-5)
    path = write_track(tmp_path / "track.csv", t, z)
    frame, summary = kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
    assert summary["t_impact_s"] == pytest.approx(1.3e-5, abs=1e-7)
    assert summary["v_i_m_s"] == pytest.approx(3.0, rel=1e-6)
    assert summary["t_stop_s"] == pytest.approx(truth["t_stop"], abs=1 / 30000)
    assert summary["z_stop_cm"] == pytest.approx(truth["z_stop"] * 100, abs=1e-4)
    without_contact = kinematics(path, MASS, 0.0, SmoothingConfig(), G)[1]
    assert without_contact["t_impact_s"] == pytest.approx(1.3e-5, abs=1 / 30000)
    assert list(frame.columns) == ["t_s", "z_cm", "v_m_s", "a_m_s2", "quality"]


def test_smoothing_is_exact_on_a_parabola() -> None:
    t = np.arange(3000) / 30000
    z = 0.5 - 2.0 * t + 4.0 * t**2
    z_s, v, a = smooth_derivatives(z, 1 / 30000, 12.0)
    assert np.allclose(v, -2.0 + 8.0 * t, atol=1e-6) and np.allclose(a, 8.0, atol=1e-3)


def test_gaps_are_refused_unless_allowed(tmp_path: Path) -> None:
    t, z, _ = constant_drag_track(3.0, 0.0)
    quality = np.full(t.size, "ok", dtype=object)
    quality[500:505] = "lost"
    z[500:505] = np.nan
    path = write_track(tmp_path / "gappy.csv", t, z, quality)
    with pytest.raises(KinematicsError, match=r"gappy.csv: 5 frames without a position"):
        kinematics(path, MASS, 0.0, SmoothingConfig(max_gap_frames=4), G)
    frame, _ = kinematics(path, MASS, 0.0, SmoothingConfig(max_gap_frames=5), G)
    assert (frame["quality"].iloc[500:505] == "bridged").all()


def test_filter_wider_than_the_record_is_refused() -> None:
    with pytest.raises(KinematicsError, match="not shorter than the record"):
        smooth_derivatives(np.zeros(100), 1 / 30000, 100 / 5)
