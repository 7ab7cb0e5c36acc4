"""Tests for granular_impact.experiment.forces: closed forms of the force law, behaviour, refusals.

The closed-form checks run with the integrator and tolerances of ``params.yaml`` (section
``physics``), so they state that the project default is accurate enough, not that some
integrator could be.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq

from granular_impact.experiment.forces import (
    Bed,
    DepthProfile,
    Floor,
    ForceLaw,
    PhysicsError,
    Trajectory,
    integrate,
    lognormal_field,
)
from granular_impact.geometry import Intruder
from tests.helpers import load_params

PARAMS = load_params()
PHYS = PARAMS.physics
METHOD, RTOL, ATOL_M = PHYS.integrator, PHYS.rtol, PHYS.atol_m
G = PARAMS.constants.g_m_s2
MASS = 0.101
#: A container bottom nothing in these tests reaches.
NO_FLOOR = Floor(1.0e3, PHYS.floor_stiffness_n_m, PHYS.floor_damping_n_s_m)
#: The container bottom of the experiment.
FLOOR = Floor(0.20, 1.0e7, 200.0)
#: Relative tolerances of the closed forms, about 5x the worst error the project's integrator
#: reaches over the tests' ranges and their corners (in brackets; RK45 at rtol 1e-6 gives
#: 9e-8 to 1e-6, so it fails every one).
STOP_DEPTH_RTOL = 2e-8  # constant f and h: 3.8e-9; spring and drag: 3.3e-9
STOP_TIME_RTOL = 8e-8  # constant f and h: 1.7e-8
SPRING_V2_RTOL = 8e-8  # v^2(z) against v_i^2 with a spring and drag: 1.8e-8
PURE_SPRING_T_RTOL = 4e-9  # pure spring t_stop: 7.4e-10
PURE_SPRING_Z_RTOL = 1.5e-8  # pure spring z(t) and z_stop against z_max: 2.8e-9

CLOSED_FORM = settings(max_examples=25, deadline=None)
CHEAP = settings(max_examples=15, deadline=None)


def constant_profile(drag: float, static: float, n: int = 4, dz_m: float = 0.01) -> DepthProfile:
    """h = drag and f = static at every depth (flat beyond the grid, so everywhere)."""
    return DepthProfile(dz_m, np.full(n, drag), np.full(n, static))


def spring_profile(drag: float, k: float, depth_m: float = 2.0, dz_m: float = 0.01) -> DepthProfile:
    """h = drag, f = k z, exact under linear interpolation down to ``depth_m``."""
    z = np.arange(int(round(depth_m / dz_m)) + 1) * dz_m
    return DepthProfile(dz_m, np.full(z.size, drag), k * z)


def run(
    profile: DepthProfile, v_impact: float, t_end: float = 10.0, floor: Floor = NO_FLOOR
) -> Trajectory:
    """Integrate with the project defaults."""
    return integrate(profile, MASS, G, v_impact, t_end, floor, RTOL, ATOL_M, method=METHOD)


def test_params_default_integrator_is_usable() -> None:
    assert METHOD in {"RK45", "DOP853", "Radau", "BDF", "LSODA"}
    assert 0.0 < RTOL <= 1e-6
    assert 0.0 < ATOL_M <= 1e-9


# --- closed forms ----------------------------------------------------------------------------


@CLOSED_FORM
@given(b=st.floats(0.2, 5.0), force=st.floats(1.5, 20.0), v_i=st.floats(0.5, 7.0))
def test_constant_force_and_drag_closed_form(b: float, force: float, v_i: float) -> None:
    """Constant f = F > m g and h = b.

    With u = v^2, (m/2) du/dz = m g - F - b u, so u + c = (v_i^2 + c) exp(-2 b z / m) with
    c = (F - m g) / b; u = 0 gives

        z_stop = (m / 2b) ln(1 + 2 b K_i / (m (F - m g))),      K_i = m v_i^2 / 2.

    In time, dv/dt = -(b/m)(c + v^2), so

        t_stop = atan(sqrt(2 b K_i / (m (F - m g)))) / sqrt(b (F/m^2 - g/m)).
    """
    m = MASS
    k_i = 0.5 * m * v_i**2
    ratio = 2.0 * b * k_i / (m * (force - m * G))
    z_stop = m / (2.0 * b) * np.log1p(ratio)
    t_stop = np.arctan(np.sqrt(ratio)) / np.sqrt(b * (force / m**2 - G / m))

    traj = run(constant_profile(b, force), v_i)

    assert traj.outcome == "stopped"
    assert traj.z_stop == pytest.approx(z_stop, rel=STOP_DEPTH_RTOL)
    assert traj.t_stop == pytest.approx(t_stop, rel=STOP_TIME_RTOL)


def spring_drag_v2(z: np.ndarray | float, h: float, k: float, v_i: float) -> np.ndarray:
    """v^2(z) for f = k z and constant h (see the test below)."""
    beta = -k / h
    alpha = MASS / (2.0 * h) * (2.0 * G + k / h)
    return alpha + beta * z + (v_i**2 - alpha) * np.exp(-2.0 * h * z / MASS)


@CLOSED_FORM
@given(h=st.floats(0.2, 5.0), k=st.floats(20.0, 500.0), v_i=st.floats(0.5, 7.0))
def test_linear_static_constant_drag_closed_form(h: float, k: float, v_i: float) -> None:
    """f = k z and constant h.

    With u = v^2, du/dz = 2 g - 2 k z / m - (2 h / m) u: linear with the particular solution
    alpha + beta z, so

        v^2(z) = alpha + beta z + (v_i^2 - alpha) exp(-2 h z / m),
        beta = -k / h,   alpha = (m / 2h) (2 g + k / h).

    v(t)^2 must match it at the trajectory's own (z, v), and z_stop is its first root (u(0) > 0,
    u convex or concave: one sign change on [0, z_hi]).
    """
    traj = run(spring_profile(h, k), v_i)
    assert traj.outcome == "stopped"

    t = np.linspace(0.0, traj.t_stop, 400)
    z, v, _ = traj.state(t)
    residual = v**2 - spring_drag_v2(z, h, k, v_i)
    np.testing.assert_allclose(residual, 0.0, atol=SPRING_V2_RTOL * v_i**2)

    alpha = MASS / (2.0 * h) * (2.0 * G + k / h)
    z_hi = (abs(alpha) + abs(v_i**2 - alpha) + v_i**2) * h / k + 1e-3
    z_stop = brentq(spring_drag_v2, 0.0, z_hi, args=(h, k, v_i), xtol=1e-15, rtol=1e-14)
    assert traj.z_stop == pytest.approx(z_stop, rel=STOP_DEPTH_RTOL)


@CHEAP
@given(k=st.floats(20.0, 500.0), v_i=st.floats(0.5, 7.0))
def test_pure_spring_closed_form(k: float, v_i: float) -> None:
    """h = 0 and f = k z, a pure spring after impact.

    m z'' = m g - k z with z(0) = 0, z'(0) = v_i and w = sqrt(k / m):

        z(t) = (m g / k)(1 - cos w t) + (v_i / w) sin w t,
        v(t) = (g / w) sin w t + v_i cos w t = 0  at  t_stop = (pi - atan(v_i w / g)) / w.
    """
    w = np.sqrt(k / MASS)
    t_stop = (np.pi - np.arctan(v_i * w / G)) / w
    traj = run(spring_profile(0.0, k), v_i)

    assert traj.outcome == "stopped"
    assert traj.t_stop == pytest.approx(t_stop, rel=PURE_SPRING_T_RTOL)
    t = np.linspace(0.0, t_stop, 200)
    z_exact = MASS * G / k * (1.0 - np.cos(w * t)) + v_i / w * np.sin(w * t)
    z_max = MASS * G / k + np.hypot(MASS * G / k, v_i / w)
    np.testing.assert_allclose(traj.position(t), z_exact, rtol=0, atol=PURE_SPRING_Z_RTOL * z_max)
    assert traj.z_stop == pytest.approx(z_max, rel=PURE_SPRING_Z_RTOL)


# --- behaviour -------------------------------------------------------------------------------


def test_rest_after_stop() -> None:
    traj = run(constant_profile(1.0, 5.0), 3.0)
    assert traj.outcome == "stopped"
    assert np.isfinite(traj.t_stop)
    later = traj.t_stop + np.array([0.0, 1e-9, 1e-3, 0.1, 1.0, 1e3])
    z, v, a = traj.state(later)
    np.testing.assert_array_equal(z, traj.z_stop)
    np.testing.assert_array_equal(v, 0.0)
    np.testing.assert_array_equal(a, 0.0)
    # continuous into rest: just before the stop it is already (almost) there
    z_before, v_before, _ = traj.state(np.array([traj.t_stop * (1.0 - 1e-9)]))
    assert z_before[0] == pytest.approx(traj.z_stop, rel=1e-12)  # achieved: equal
    assert abs(v_before[0]) < 1e-8  # achieved 2.0e-9 m/s: the deceleration for 1e-9 t_stop


def test_too_weak_bed_ends_on_the_floor() -> None:
    """f = 0.1 m g, h = 0: the bed cannot hold it; the stiff damped floor does, near 0.20 m."""
    traj = run(constant_profile(0.0, 0.1 * MASS * G), 1.0, t_end=1.0, floor=FLOOR)
    assert traj.outcome == "floor"
    assert np.isfinite(traj.t_stop)
    assert traj.z_stop > FLOOR.depth_m
    assert traj.z_stop == pytest.approx(FLOOR.depth_m, abs=5e-4)  # achieved 1.85e-4 m
    t = np.linspace(-0.01, traj.t_stop + 0.1, 2000)
    for values in traj.state(t):
        assert np.all(np.isfinite(values))


def test_too_weak_bed_deep_container_keeps_moving() -> None:
    """Container out of reach in t_end: 'moving', t_stop = inf, z = v_i t + (g - F/m) t^2 / 2."""
    force, v_i, t_end = 0.1 * MASS * G, 1.0, 0.1
    traj = run(constant_profile(0.0, force), v_i, t_end=t_end)
    assert traj.outcome == "moving"
    assert traj.t_stop == np.inf
    accel = G - force / MASS
    # A Runge-Kutta step is exact on a parabola: achieved 6e-16 (rounding).
    assert traj.z_stop == pytest.approx(v_i * t_end + 0.5 * accel * t_end**2, rel=1e-13)
    t = np.linspace(-0.01, t_end, 500)
    z, v, a = traj.state(t)
    for values in (z, v, a):
        assert np.all(np.isfinite(values))
    after = t >= 0.0
    np.testing.assert_allclose(
        z[after], v_i * t[after] + 0.5 * accel * t[after] ** 2, rtol=1e-13, atol=1e-15
    )  # achieved 1.8e-15 relative, 2.5e-16 m
    np.testing.assert_allclose(a[after], accel, rtol=1e-12)


def test_free_fall_before_impact() -> None:
    v_i = 2.5
    traj = run(constant_profile(1.0, 5.0), v_i)
    t = np.linspace(-0.2, -1e-6, 50)
    z, v, a = traj.state(t)
    np.testing.assert_allclose(z, v_i * t + 0.5 * G * t**2, rtol=1e-14, atol=0)
    np.testing.assert_allclose(v, v_i + G * t, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(a, G)
    np.testing.assert_array_equal(traj.position(t), z)


# --- refusals --------------------------------------------------------------------------------


@pytest.mark.parametrize("v_impact", [-1e-3, -2.0, np.nan, np.inf])
def test_refuses_bad_impact_velocity(v_impact: float) -> None:
    with pytest.raises(PhysicsError):
        run(constant_profile(1.0, 5.0), v_impact)


@pytest.mark.parametrize("t_end", [0.0, -0.1, np.nan, np.inf])
def test_refuses_bad_record_length(t_end: float) -> None:
    with pytest.raises(PhysicsError):
        run(constant_profile(1.0, 5.0), 2.0, t_end=t_end)


@pytest.mark.parametrize("field", ["drag", "static"])
def test_refuses_nan_in_profile(field: str) -> None:
    drag, static = np.full(5, 1.0), np.full(5, 5.0)
    {"drag": drag, "static": static}[field][2] = np.nan
    with pytest.raises(PhysicsError):
        run(DepthProfile(0.01, drag, static), 2.0)


def test_refuses_negative_drag() -> None:
    drag = np.full(5, 1.0)
    drag[3] = -0.1
    with pytest.raises(PhysicsError):
        run(DepthProfile(0.01, drag, np.full(5, 5.0)), 2.0)


def test_refuses_negative_static() -> None:
    static = np.full(5, 5.0)
    static[1] = -1.0
    with pytest.raises(PhysicsError):
        run(DepthProfile(0.01, np.full(5, 1.0), static), 2.0)


# --- fluctuation field -----------------------------------------------------------------------

FIELD_DZ = 1e-4
FIELD_CORR = 3e-3  # 30 cells


def autocorrelation(x: np.ndarray, lag: int) -> float:
    d = x - x.mean()
    return float(np.mean(d[:-lag] * d[lag:]) / np.var(x))


def test_lognormal_field_statistics() -> None:
    """Moments and correlation against the field's definition: exp of a unit Gaussian field of
    correlation exp(-lag^2 / 2 L^2), scaled to mean one and relative std ``amplitude``.

    ~ n / (sqrt(pi) L) ~ 7500 independent cells: the statistics scatter by ~0.3 % from seed to
    seed (1 % for the correlation length); the tolerances allow 2-5x what seed 7 achieves.
    """
    amplitude = 0.25
    x = lognormal_field(400_000, FIELD_DZ, FIELD_CORR, amplitude, np.random.default_rng(7))
    assert x.shape == (400_000,)
    assert np.all(x > 0.0)
    assert x.mean() == pytest.approx(1.0, abs=0.01)  # achieved 1.7e-3
    assert x.std() / x.mean() == pytest.approx(amplitude, rel=0.03)  # achieved 5.7e-3
    log_var = np.log1p(amplitude**2)
    assert np.log(x).std() == pytest.approx(np.sqrt(log_var), rel=0.05)  # achieved 9.3e-3
    lag_l = int(round(FIELD_CORR / FIELD_DZ))
    # The correlation length of the Gaussian field, from its correlation at lag L.
    length = lag_l / np.sqrt(-2.0 * np.log(autocorrelation(np.log(x), lag_l)))
    assert length == pytest.approx(lag_l, rel=0.02)  # achieved 2.9e-3
    for lag in (1, lag_l // 2, lag_l, 2 * lag_l, 5 * lag_l):
        gaussian = np.exp(-0.5 * (lag / lag_l) ** 2)
        expected = np.expm1(log_var * gaussian) / np.expm1(log_var)
        assert autocorrelation(x, lag) == pytest.approx(expected, abs=0.03)  # worst 0.012 (5 L)


def test_lognormal_field_zero_amplitude_is_ones() -> None:
    x = lognormal_field(1000, FIELD_DZ, FIELD_CORR, 0.0, np.random.default_rng(1))
    np.testing.assert_array_equal(x, np.ones(1000))


def test_lognormal_field_deterministic() -> None:
    def make(seed: int) -> np.ndarray:
        return lognormal_field(5000, FIELD_DZ, FIELD_CORR, 0.25, np.random.default_rng(seed))

    np.testing.assert_array_equal(make(3), make(3))
    assert not np.array_equal(make(3), make(4))


# --- mean force law --------------------------------------------------------------------------

RHO_SAND = PARAMS.targets["sand"].grain_density_g_cm3 * 1000.0
DEFAULT_BED = Bed()


def force_law(
    slope: float, width_cm: float = 3.8, bed: Bed = DEFAULT_BED, rho: float = RHO_SAND
) -> ForceLaw:
    return ForceLaw(
        Intruder(slope, width_cm, MASS),
        rho,
        PHYS.drag_coefficient,
        PHYS.tip_coefficient,
        PHYS.tip_min_slope,
        PARAMS.targets["sand"].bearing_factor,
        PHYS.static_saturation_cm / 100.0,
        PHYS.cone_friction,
        G,
        bed,
    )


DEEP = np.linspace(0.1, 0.2, 11)  # beyond every tip here


@settings(max_examples=30, deadline=None)
@given(b=st.floats(0.5, 3.0), width_cm=st.floats(1.0, 6.0))
def test_drag_grows_as_w_to_the_bed_exponent(b: float, width_cm: float) -> None:
    bed = Bed(width_exponent=b)
    ratio = force_law(0.5, width_cm, bed).drag(DEEP) / force_law(0.5, 3.8, bed).drag(DEEP)
    np.testing.assert_allclose(ratio, (width_cm / 3.8) ** b, rtol=1e-12)


@settings(max_examples=30, deadline=None)
@given(q=st.floats(0.5, 3.0), slope=st.floats(0.05, 1.0))
def test_blunt_cone_drag_falls_as_one_over_one_plus_s_to_the_q(q: float, slope: float) -> None:
    bed = Bed(shape_exponent=q)
    ratio = force_law(slope, bed=bed).drag(DEEP) / force_law(0.0, bed=bed).drag(DEEP)
    np.testing.assert_allclose(ratio, 1.0 / (1.0 + slope**q), rtol=1e-12)


@settings(max_examples=30, deadline=None)
@given(a=st.floats(0.0, 3.0), rho=st.floats(500.0, 5000.0))
def test_drag_and_static_force_grow_as_rho_to_the_bed_exponent(a: float, rho: float) -> None:
    bed = Bed(density_exponent=a)
    law, reference = force_law(1.4, bed=bed, rho=rho), force_law(1.4, bed=bed)
    expected = (rho / RHO_SAND) ** a
    np.testing.assert_allclose(law.drag(DEEP) / reference.drag(DEEP), expected, rtol=1e-12)
    np.testing.assert_allclose(law.static(DEEP) / reference.static(DEEP), expected, rtol=1e-12)


def test_every_bed_is_the_default_one_at_the_reference() -> None:
    z = np.linspace(0.0, 0.1, 51)
    default = force_law(0.0)
    for bed in (Bed(1.5, 2.0, 1.0), Bed(2.0, 1.0, 1.0), Bed(2.0, 2.0, 1.5)):
        np.testing.assert_allclose(force_law(0.0, bed=bed).drag(z), default.drag(z), rtol=1e-14)
        np.testing.assert_allclose(force_law(0.0, bed=bed).static(z), default.static(z), rtol=1e-14)
    # s = 1 has 1 + s^q = 2 for every q: the shape exponent is invisible there
    np.testing.assert_allclose(
        force_law(1.0, bed=Bed(shape_exponent=1.0)).drag(DEEP), force_law(1.0).drag(DEEP)
    )


def test_default_bed_drag_is_exactly_rho_w_squared() -> None:
    """The exponents go through numpy's exact square: the default bed's data do not change."""
    widths = np.random.default_rng(3).uniform(1.0, 6.0, 200)
    for width_cm in widths:
        w = width_cm / 100.0
        drag = force_law(0.0, width_cm).drag(0.05)
        assert drag == RHO_SAND * w * w * PHYS.drag_coefficient


def test_flat_intruder_has_no_tip_term() -> None:
    law = force_law(0.0)
    w = 0.038
    z = np.linspace(1e-4, 0.2, 101)
    np.testing.assert_array_equal(law.drag(z), RHO_SAND * w * w * PHYS.drag_coefficient)


@settings(max_examples=30, deadline=None)
@given(slope=st.floats(0.05, 3.0), width_cm=st.floats(1.0, 5.0))
def test_cone_drag_below_tip(slope: float, width_cm: float) -> None:
    law = force_law(slope, width_cm)
    w = width_cm / 100.0
    l_tip = law.intruder.tip_length_cm / 100.0
    z = l_tip + np.linspace(0.0, 0.1, 21)
    c, c_tip = PHYS.drag_coefficient, PHYS.tip_coefficient
    tip = c_tip * (1.0 - np.exp(-2.0 * slope)) if slope > PHYS.tip_min_slope else 0.0
    expected = RHO_SAND * w**2 * (c / (1.0 + slope**2) + tip)
    np.testing.assert_allclose(law.drag(z), expected, rtol=1e-12)
    # while the tip is entering, only part of the width is penetrated
    assert np.all(law.drag(np.linspace(0.01, 0.99, 9) * l_tip) < expected)


@pytest.mark.parametrize("slope", [0.0, 0.2, 1.0, 2.1])
def test_drag_at_the_surface_and_while_the_tip_enters(slope: float) -> None:
    """h(z) from z = 0 to the tip's length against its closed form rho w_eff^2 (C / (1 + s^2) +
    tip term), w_eff = 2 z / s: zero at z = 0 for a cone, C rho w^2 for the flat cylinder."""
    law = force_law(slope)
    tip = PHYS.tip_coefficient * (1.0 - np.exp(-2.0 * slope)) if slope > PHYS.tip_min_slope else 0
    shape = PHYS.drag_coefficient / (1.0 + slope**2) + tip
    z = np.linspace(0.0, 1.0, 11) * law.intruder.tip_length_cm / 100.0
    w_eff = 2.0 * z / slope if slope else np.full(z.size, 0.038)
    np.testing.assert_allclose(law.drag(z), RHO_SAND * w_eff**2 * shape, rtol=1e-12, atol=0)
    assert law.drag(0.0) == (0.0 if slope else RHO_SAND * 0.038**2 * PHYS.drag_coefficient)


@pytest.mark.parametrize("slope", [0.0, 1.0, 1.4, 2.1])
def test_tip_term_only_beyond_the_tip_slope(slope: float) -> None:
    """Below the tip, h / (rho w^2) is the face term, plus the tip term for s > tip_min_slope."""
    law = force_law(slope)
    z = law.intruder.tip_length_cm / 100.0 + 0.01
    face = PHYS.drag_coefficient / (1.0 + slope**2)
    tip = PHYS.tip_coefficient * (1.0 - np.exp(-2.0 * slope))
    has_tip = slope > PHYS.tip_min_slope
    assert law.drag(z) / (RHO_SAND * 0.038**2) == pytest.approx(face + has_tip * tip, rel=1e-14)


@pytest.mark.parametrize("slope", [0.0, 0.5, 2.1])
def test_static_force_saturates(slope: float) -> None:
    """f follows its closed form: N rho g z (1 + mu s) w_eff^2 near the surface, then a plateau."""
    law = force_law(slope)
    lam = PHYS.static_saturation_cm / 100.0
    friction = 1.0 + PHYS.cone_friction * slope
    plateau = PARAMS.targets["sand"].bearing_factor * RHO_SAND * G * lam * friction * 0.038**2
    z = np.linspace(1e-4, 0.3, 400)
    w = law.intruder.effective_width_m(z)
    expected = (
        PARAMS.targets["sand"].bearing_factor
        * RHO_SAND
        * G
        * lam
        * friction
        * w**2
        * (1 - np.exp(-z / lam))
    )
    np.testing.assert_allclose(law.static(z), expected, rtol=1e-13)
    assert np.all(np.diff(law.static(z)) > 0.0)
    # Ten saturation lengths below the tip the force is within e^-10 of its plateau.
    deep = law.intruder.tip_length_cm / 100.0 + 10 * lam
    assert law.static(deep) == pytest.approx(plateau, rel=5e-5)
    np.testing.assert_array_equal(law.static(np.array([-0.01, 0.0])), 0.0)


def test_silhouette_matches_the_geometry() -> None:
    """Figure 1 draws intruders from the same shape the force law uses."""
    from granular_impact.geometry import Intruder

    cone = Intruder(1.4, 3.8, 0.101)
    x, y = cone.silhouette_cm(body_height_cm=2.0)
    assert np.isclose(x.max() - x.min(), cone.width_cm)
    assert np.isclose(y[np.argmax(x)], cone.tip_length_cm)
    assert cone.effective_width_m(cone.tip_length_cm / 100) == pytest.approx(0.038)
