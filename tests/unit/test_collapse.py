"""Stopping-law fits against their own closed forms, and the collapse measure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.collapse import (
    fit_law,
    plateau_trend,
    scaled_spread,
    shape_collapse,
    spread,
    t_stop_law,
    z_stop_law,
)

M, G = 0.101, 9.81


@pytest.mark.parametrize("law", [z_stop_law, t_stop_law])
def test_fit_recovers_b_and_f(law) -> None:
    k_i = np.geomspace(0.05, 2.0, 9)
    fit = fit_law(law, k_i, law(k_i, 2.4, 6.0, M, G), M, G)
    assert fit["b_kg_m"] == pytest.approx(2.4, rel=1e-6)
    assert fit["f_N"] == pytest.approx(6.0, rel=1e-6)
    assert fit["rms_rel"] < 1e-8 and not fit["at_bound"]


def test_fit_flags_a_law_that_cannot_follow_the_data() -> None:
    k_i = np.geomspace(0.05, 2.0, 9)
    falling = 0.045 - 0.004 * np.log(k_i / 0.05)  # t_stop that decreases with K_i
    assert fit_law(t_stop_law, k_i, falling, M, G)["at_bound"]


def test_spread_is_zero_for_identical_curves_and_scale_free() -> None:
    x = np.linspace(0, 5, 50)
    assert spread([(x, x + 1), (x, x + 1)], 0, 5) == pytest.approx(0.0, abs=1e-15)
    a = spread([(x, x + 1), (x, 2 * x + 1)], 0, 5)
    assert a > 0 and spread([(x, 7 * (x + 1)), (x, 7 * (2 * x + 1))], 0, 5) == pytest.approx(a)


def test_exact_scalings_collapse_exactly() -> None:
    z = np.linspace(0, 8, 401)
    curves = {
        w: pd.DataFrame({"z_cm": z, "int_h_kg": 0.8 * 2100 * (w / 100) ** 2 * z / 100})
        for w in (2.2, 3.0, 3.8)
    }
    result = scaled_spread(curves, {w: w * w for w in curves}, 0.0)
    assert result["spread_scaled"] < 1e-12 < result["spread_unscaled"]


def test_shape_collapse_finds_the_tip_term() -> None:
    z = np.linspace(0, 10, 1001) / 100
    w, side = 0.038, 1.9

    def integral(s: float, tip: float) -> np.ndarray:
        width = np.minimum(2 * z / s, w) if s else np.full_like(z, w)
        h = (side / (1 + s * s) + tip) * (width / w) ** 2
        return np.concatenate([[0], np.cumsum(0.5 * (h[1:] + h[:-1]) * np.diff(z))])

    tips = {0.0: 0.0, 0.5: 0.0, 1.0: 0.0, 2.1: 0.2}
    curves = {
        s: pd.DataFrame({"z_cm": z * 100, "int_h_kg": integral(s, t)}) for s, t in tips.items()
    }
    metrics, table = shape_collapse(curves, 3.8, 1.0)
    assert table.set_index("slope").loc[2.1, "h_tip_kg_m"] == pytest.approx(0.2, rel=1e-3)
    assert metrics["h_spread_with_tip"] < 1e-3 < metrics["h_spread_1_plus_s2"]
    assert metrics["h_spread_1_plus_s2"] < metrics["h_spread_unscaled"]


def test_tip_error_follows_the_band() -> None:
    """h's error is the band at the ends of the fitted range over their distance (here a band
    of 1 g at both ends of a 6 cm range beyond a tip at 4 cm), and the tip term's adds the face
    term's error scaled by 1 / (1 + s^2)."""
    z = np.linspace(0, 10, 501)
    curves = {
        s: pd.DataFrame(
            {"z_cm": z, "int_h_kg": 0.5 * z / 100, "int_h_std_kg": np.full_like(z, 1e-3)}
        )
        for s in (0.0, 2.0)
    }
    _, table = shape_collapse(curves, 4.0, 1.0)
    rows = table.set_index("slope")
    h_err = np.hypot(1e-3, 1e-3) / 0.06
    assert rows.loc[2.0, "h_plateau_err_kg_m"] == pytest.approx(h_err, rel=1e-12)
    assert rows.loc[2.0, "h_tip_err_kg_m"] == pytest.approx(
        np.hypot(h_err, np.hypot(1e-3, 1e-3) / 0.1 / 5.0), rel=1e-12
    )
    assert rows.loc[0.0, "h_tip_err_kg_m"] == 0.0


def test_plateau_trend_of_a_straight_line() -> None:
    k_i = np.geomspace(0.06, 2.0, 9)
    t = 0.040 + 0.003 * np.log10(k_i)
    trend = plateau_trend(k_i, t, 0.5)
    assert trend["t_stop_trend_s_per_decade"] == pytest.approx(0.003, rel=1e-12)
    assert trend["t_stop_trend_err"] < 1e-12
    assert trend["t_stop_plateau_s"] == pytest.approx(np.mean(t[k_i > 0.5]), rel=1e-15)
    assert np.isnan(plateau_trend(k_i[:7], t[:7], 0.5)["t_stop_trend_s_per_decade"])
