"""Stopping-law fits against their own closed forms, and the collapse measure."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.collapse import (
    autocorrelation_time,
    exponent_test,
    fit_law,
    plateau_slope,
    plateau_trend,
    power_exponent,
    scaled_spread,
    shape_collapse,
    shape_exponent,
    spread,
    stop_scaling,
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
    assert fit["rms_rel"] < 1e-8 and not fit["at_bound"] and not fit["unconstrained"]


def test_fit_flags_a_law_that_cannot_follow_the_data() -> None:
    k_i = np.geomspace(0.05, 2.0, 9)
    falling = 0.045 - 0.004 * np.log(k_i / 0.05)  # t_stop that decreases with K_i
    fit = fit_law(t_stop_law, k_i, falling, M, G)
    assert fit["at_bound"] and fit["unconstrained"]


def test_eq4_on_a_flat_t_stop_is_unconstrained_and_on_its_rising_branch_determined() -> None:
    """A t_stop already levelled off over the whole energy range fixes only b (f - m g): every
    noise draw gives a b whose 2-sigma interval reaches zero (or a b at its bound), however
    small the residual. Energies reaching down to the rising branch determine both."""
    k_i = np.geomspace(0.06, 2.0, 9)
    for seed in range(6):
        noise = 1 + 0.03 * np.random.default_rng(seed).standard_normal(9)
        fit = fit_law(t_stop_law, k_i, 0.039 * noise, M, G)
        assert fit["unconstrained"] and fit["rms_rel"] < 0.05, (seed, fit)
        wide = np.geomspace(0.01, 2.0, 9)
        fit = fit_law(t_stop_law, wide, t_stop_law(wide, 2.4, 6.0, M, G) * noise, M, G)
        assert not fit["unconstrained"] and fit["b_err"] < 0.2 * fit["b_kg_m"], (seed, fit)


def test_spread_is_zero_for_identical_curves_and_scale_free() -> None:
    x = np.linspace(0, 5, 50)
    assert spread([(x, x + 1), (x, x + 1)], 0, 5) == pytest.approx(0.0, abs=1e-15)
    a = spread([(x, x + 1), (x, 2 * x + 1)], 0, 5)
    assert a > 0 and spread([(x, 7 * (x + 1)), (x, 7 * (2 * x + 1))], 0, 5) == pytest.approx(a)


def test_spread_is_the_population_std_over_the_mean() -> None:
    """Two curves at 1 and 3: std 1 (over the curves present, not a sample's 1.41), mean 2."""
    x = np.linspace(0, 5, 50)
    assert spread([(x, np.ones_like(x)), (x, 3 * np.ones_like(x))], 0, 5) == pytest.approx(0.5)


def test_spread_leaves_out_depths_where_the_mean_is_noise_about_zero() -> None:
    """Two targets whose int h dz scale exactly with rho_g but start at z = 0 with noise of
    opposite signs: there the scaled mean nearly cancels and std / |mean| is ~200, one depth
    that alone made the spread ~1. Their bands show the mean unresolved there; the spread is
    then the curves' (0), and without bands it is as before."""
    z = np.linspace(0, 5, 251)
    band = 3e-5 + 1e-4 * z / 5
    density = {"sand": 2.1, "couscous": 1.2}
    start = {"sand": 1e-5, "couscous": -0.99e-5}
    curves = {
        t: pd.DataFrame(
            {
                "z_cm": z,
                "int_h_kg": rho * (0.03 * z / 100 + np.where(z == 0, start[t], 0.0)),
                "int_h_std_kg": rho * band,
            }
        )
        for t, rho in density.items()
    }
    assert scaled_spread(curves, density, 0.0)["spread_scaled"] < 1e-12
    unbanded = {t: c.drop(columns="int_h_std_kg") for t, c in curves.items()}
    assert scaled_spread(unbanded, density, 0.0)["spread_scaled"] > 0.5


def test_spread_keeps_depths_whose_mean_is_resolved() -> None:
    x = np.linspace(0, 5, 50)
    curves = [(x, x + 1), (x, 2 * x + 1)]
    small = [np.full_like(x, 1e-3)] * 2
    assert spread(curves, 0, 5, errors=small) == pytest.approx(spread(curves, 0, 5))
    assert np.isnan(spread(curves, 0, 5, errors=[np.full_like(x, 1e3)] * 2))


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


def test_curves_that_scale_as_1_over_1_plus_s2_collapse_beyond_the_tips() -> None:
    """Without a tip region (the full width from the surface) and without a tip term, int h dz
    of h = C / (1 + s^2) collapses exactly once multiplied by (1 + s^2)."""
    z = np.linspace(0, 10, 1001)
    curves = {
        s: pd.DataFrame({"z_cm": z, "int_h_kg": 1.9 / (1 + s * s) * z / 100})
        for s in (0.0, 0.5, 1.0, 1.7)
    }
    metrics, _ = shape_collapse(curves, 3.8, 2.0)
    assert metrics["spread_1_plus_s2"] < 1e-12 < 0.3 < metrics["spread_unscaled"]


def test_stop_scalings_of_exact_stops() -> None:
    """z_stop proportional to 1 / rho_g collapses under rho_g z_stop; a t_stop plateau
    proportional to rho_g^(-1/2) under rho_g^(1/2) t_stop and not under rho_g t_stop."""
    density = {"sand": 2.1, "couscous": 1.2}
    k_i = np.geomspace(0.06, 2.0, 9)
    events = pd.DataFrame(
        [
            {
                "target": target,
                "K_i_J": k,
                "z_stop_cm": (3.0 + np.log(k)) / rho,
                "t_stop_s": 0.057 / np.sqrt(rho),
            }
            for target, rho in density.items()
            for k in k_i
        ]
    )
    result = stop_scaling(events, density, 0.5)
    assert result["z_stop"]["spread_rho"] < 1e-12 < 0.2 < result["z_stop"]["spread_unscaled"]
    stops = result["t_stop_plateau"]
    assert stops["spread_rho_half"] < 1e-12 < 0.1 < stops["spread_rho"]


def _drag_table(z: np.ndarray, h: np.ndarray, h_std: np.ndarray) -> pd.DataFrame:
    """A drag-stage table of h(z) with its pointwise error: int h dz and its accumulated std."""
    dz = np.diff(z, prepend=z[0]) / 100.0
    return pd.DataFrame(
        {
            "z_cm": z,
            "int_h_kg": np.cumsum(h * dz),
            "int_h_std_kg": np.sqrt(np.cumsum((h_std * dz) ** 2)) + 1e-12,
            "h_kg_m": h,
            "h_std_kg_m": h_std,
        }
    )


def test_plateau_slope_is_not_pulled_by_a_wild_end_with_a_wide_band() -> None:
    z = np.linspace(0, 10, 501)
    table = _drag_table(z, np.full(z.size, 0.5), np.full(z.size, 0.01))
    wild = np.where(z < 8, 0.0, 0.05)  # the end of the curve, far off, with a wide band
    table = table.assign(
        int_h_kg=table["int_h_kg"] + wild,
        int_h_std_kg=np.where(z < 8, table["int_h_std_kg"], 1e-1),
    )
    slope, err = plateau_slope(table, 0.0)
    assert slope == pytest.approx(0.5, rel=1e-3)
    assert np.isfinite(err)
    assert np.isnan(plateau_slope(table.drop(columns="int_h_std_kg"), 0.0)[1])
    assert np.isnan(plateau_slope(table.drop(columns="h_std_kg_m"), 1.0)[1])


def test_plateau_slope_error_holds_the_scatter_of_independent_curves() -> None:
    """h fluctuates about 0.5 kg/m with a correlation of 15 depths and the error its band says;
    int h dz accumulates those errors, so it wanders about its line with small residuals. Over
    independent curves the slope's error must match its scatter (the residuals of the fit
    alone gave an error 5-7 times too small: pulls of std 5-7 on the virtual campaigns)."""
    rng = np.random.default_rng(7)
    z = np.linspace(0, 4, 201)
    kernel = np.exp(-0.5 * (np.arange(-45, 46) / 15.0) ** 2)
    kernel /= np.sqrt(np.sum(kernel**2))
    h_std = np.linspace(0.05, 0.15, z.size)  # fewer runs, wider band, at depth
    pulls = []
    for _ in range(300):
        noise = np.convolve(rng.standard_normal(z.size + 90), kernel, mode="valid")
        slope, err = plateau_slope(_drag_table(z, 0.5 + h_std * noise, h_std), 1.0)
        pulls.append((slope - 0.5) / err)
    # Achieved 1.26 (1.18-1.23 on the virtual campaigns): tau from ~10 independent stretches is
    # a little short. Before, the error came from the fit's residuals: about 6.
    assert 0.8 < np.std(pulls) < 1.4
    assert abs(np.mean(pulls)) < 0.3  # achieved -0.17


def test_autocorrelation_time() -> None:
    rng = np.random.default_rng(1)
    assert autocorrelation_time(rng.normal(size=20000)) == pytest.approx(1.0, abs=0.05)
    # An AR(1) series with coefficient a has tau = (1 + a) / (1 - a) = 3 for a = 0.5.
    x = np.zeros(200000)
    noise = rng.normal(size=x.size)
    for i in range(1, x.size):
        x[i] = 0.5 * x[i - 1] + noise[i]
    assert autocorrelation_time(x) == pytest.approx(3.0, rel=0.05)


def test_plateau_trend_of_a_straight_line() -> None:
    k_i = np.geomspace(0.06, 2.0, 9)
    t = 0.040 + 0.003 * np.log10(k_i)
    trend = plateau_trend(k_i, t, 0.5)
    assert trend["t_stop_trend_s_per_decade"] == pytest.approx(0.003, rel=1e-12)
    assert trend["t_stop_trend_err"] < 1e-12
    assert trend["t_stop_plateau_s"] == pytest.approx(np.mean(t[k_i > 0.5]), rel=1e-15)
    assert np.isnan(plateau_trend(k_i[:7], t[:7], 0.5)["t_stop_trend_s_per_decade"])


# --- exponent tests --------------------------------------------------------------------------


@pytest.mark.parametrize("p", [1.0, 1.5, 2.0, 2.5])
def test_power_exponent_of_an_exact_power_law(p: float) -> None:
    x = np.array([2.2, 3.0, 3.8])
    h = 0.7 * x**p
    value, err = power_exponent(x, h, 0.02 * h)
    assert value == pytest.approx(p, abs=1e-12)
    # closed form: 1 / sqrt(sum w (ln x - mean)^2) with w = 1 / 0.02^2
    log_x = np.log(x)
    assert err == pytest.approx(0.02 / np.sqrt(np.sum((log_x - log_x.mean()) ** 2)), rel=1e-12)


def test_power_exponent_error_holds_the_scatter_of_noisy_power_laws() -> None:
    rng = np.random.default_rng(5)
    x = np.array([2.2, 3.0, 3.8])
    rel = np.array([0.03, 0.05, 0.04])
    found = [
        power_exponent(x, 2.0 * x**1.5 * (1 + rel * rng.standard_normal(3)), 2.0 * x**1.5 * rel)
        for _ in range(4000)
    ]
    values, errs = np.array(found).T
    assert np.mean(values) == pytest.approx(1.5, abs=0.01)
    assert np.std(values) == pytest.approx(np.median(errs), rel=0.1)


def test_power_exponent_without_errors_or_with_one_x() -> None:
    value, err = power_exponent([2.0, 4.0], [1.0, 4.0], [np.nan, 0.1])
    assert value == pytest.approx(2.0) and np.isnan(err)
    assert all(np.isnan(power_exponent([3.0, 3.0], [1.0, 1.1], [0.1, 0.1])))


@pytest.mark.parametrize("q", [1.0, 2.0, 3.0])
def test_shape_exponent_of_exact_cones(q: float) -> None:
    s = np.array([0.0, 0.2, 0.5, 1.0])
    h = 2.4 / (1 + s**q)
    value, err = shape_exponent(s, h, 0.01 * h)
    assert value == pytest.approx(q, abs=1e-6)
    assert 0.0 < err < 1.0


def test_shape_exponent_is_undetermined_by_slopes_0_and_1_alone() -> None:
    s = np.array([0.0, 1.0, 0.0])
    assert all(np.isnan(shape_exponent(s, 2.4 / (1 + s**2), np.full(3, 0.01))))


@pytest.mark.parametrize(
    ("value", "err", "verdict"),
    [
        (2.1, 0.1, "consistent"),
        (2.25, 0.1, "tension"),
        (1.5, 0.1, "rejected"),
        (1.5, np.nan, "undetermined"),
    ],
)
def test_exponent_test_verdicts(value: float, err: float, verdict: str) -> None:
    test = exponent_test(value, err, 2.0)
    assert test["verdict"] == verdict
    if np.isfinite(err):
        assert test["pull"] == pytest.approx((value - 2.0) / err)


def test_exact_cones_collapse_at_equal_displaced_volume() -> None:
    """int h dz of h = C w_eff^2 / (1 + s^2) (no tip term) is (1 + s^2) times a function of
    z - 2 l_tip / 3 beyond the tip: that spread vanishes, the one at equal depth does not."""
    width_cm, curves = 3.8, {}
    z = np.arange(0.0, 12.0, 0.01)
    for s in (0.0, 0.5, 1.0, 2.1):
        tip = s * width_cm / 2.0
        w_eff = np.where(z < tip, z / max(tip, 1e-12), 1.0) if s > 0 else np.ones_like(z)
        h = 2.4 * w_eff**2 / (1 + s * s)
        int_h = np.concatenate([[0.0], np.cumsum(0.5 * (h[1:] + h[:-1]) * np.diff(z) / 100.0)])
        curves[s] = pd.DataFrame({"z_cm": z, "int_h_kg": int_h})
    metrics, _ = shape_collapse(curves, width_cm, tip_slope=5.0)
    assert metrics["spread_1_plus_s2_volume"] < 1e-3
    assert metrics["spread_1_plus_s2"] > 0.05
