"""The force law of granular impact and its integration.

m z'' = m g - f(z) - h(z) z'^2, z positive downward, z = 0 at the bed surface, t = 0 at impact.
The mean h(z) is the collisional model (momentum lost to force-chain clusters hit by the cone
face, plus a tip term for sharp cones); f(z) is the bed's quasi-static bearing resistance, linear
in depth near the surface and saturating below it. A run realises both on a depth grid, with
sporadic-collision fluctuations and its own packing density.

The scalings the paper tests are exponents of the law (a bed): h grows as w^b and falls as
1 / (1 + s^q); h and f grow as rho_g^a. The default bed (b = 2, q = 2, a = 1) is the hypothesis;
other beds break one scaling each, so that the analysis can be seen to reject it. All beds agree
at the reference width and density.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from granular_impact.geometry import Intruder


class PhysicsError(ValueError):
    """A case the integrator refuses rather than returning a wrong number."""


def _power(x: np.ndarray | float, exponent: float) -> np.ndarray:
    """x ** exponent through a numpy array: its square is exactly x * x, where the C library's
    pow of a Python float can differ in the last bit (and so change the default bed's data)."""
    return np.asarray(x, dtype=float) ** exponent


@dataclass(frozen=True)
class Bed:
    """The exponents of a bed's force law, and the reference where all beds agree (SI units)."""

    width_exponent: float = 2.0  # b: h grows as w^b
    shape_exponent: float = 2.0  # q: h falls as 1 / (1 + s^q)
    density_exponent: float = 1.0  # a: h and f grow as rho_g^a
    reference_width_m: float = 0.038
    reference_density_kg_m3: float = 2100.0


@dataclass(frozen=True)
class ForceLaw:
    """Mean force law of one intruder in one granular target (SI units)."""

    intruder: Intruder
    grain_density_kg_m3: float
    drag_coefficient: float
    tip_coefficient: float
    tip_min_slope: float
    bearing_factor: float
    static_saturation_m: float
    cone_friction: float
    g: float
    bed: Bed

    def _density(self) -> float:
        """rho_g^a in kg/m^3, made dimensional by the reference density (rho_g itself at a = 1)."""
        bed = self.bed
        return float(
            _power(self.grain_density_kg_m3, bed.density_exponent)
            * _power(bed.reference_density_kg_m3, 1.0 - bed.density_exponent)
        )

    def drag(self, depth_m: np.ndarray | float) -> np.ndarray:
        """Inertial drag coefficient h(z) in kg/m.

        Normal collisions with a cone face of slope s transfer a fraction 1 / (1 + s^2) of the
        momentum a flat face would (1 / (1 + s^q) on another bed). Cones sharper than
        ``tip_min_slope`` also carry a tip term C_tip (1 - exp(-2 s)) (the 2-D photoelastic
        fit's shape); blunter ones carry none, as the reference's analysis assumes.
        """
        s = self.intruder.slope
        w = self.intruder.effective_width_m(depth_m)
        bed = self.bed
        # w^b = root^2, made dimensional by the reference width; at b = 2 root is w itself and
        # the product's order that of rho w w, so the default bed's numbers stay bit for bit.
        half = 0.5 * bed.width_exponent
        root = _power(w, half) * _power(bed.reference_width_m, 1.0 - half)
        shape = self.drag_coefficient / (1.0 + _power(s, bed.shape_exponent)) + self.tip_term(s)
        return self._density() * root * root * shape

    def tip_term(self, slope: float) -> float:
        """Dimensionless tip contribution of a cone of this slope (the factor of rho_g w_eff^2
        in h on the default bed)."""
        if slope <= self.tip_min_slope:
            return 0.0
        return self.tip_coefficient * (1.0 - np.exp(-2.0 * slope))

    def static(self, depth_m: np.ndarray | float) -> np.ndarray:
        """Static resistance f(z) in N.

        f = N rho_g g lambda (1 - exp(-z / lambda)) (1 + mu s) w_eff^2: near the surface the
        bearing pressure N rho_g g z of a punch (N, the bearing factor, of order 10 for sand);
        below a few lambda the grains' arching carries the overburden to the sides and the
        pressure saturates at N rho_g g lambda. Coulomb friction mu on a cone face adds a
        vertical share s mu of the normal stress.
        """
        z = np.maximum(np.asarray(depth_m, dtype=float), 0.0)
        w = self.intruder.effective_width_m(z)
        lam = self.static_saturation_m
        pressure = self.bearing_factor * self._density() * self.g * lam
        friction = 1.0 + self.cone_friction * self.intruder.slope
        return pressure * friction * w * w * -np.expm1(-z / lam)


@dataclass(frozen=True)
class DepthProfile:
    """h(z) and f(z) tabulated on a uniform grid from z = 0; linear in between, flat beyond."""

    dz_m: float
    drag: np.ndarray
    static: np.ndarray

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dz_m) and self.dz_m > 0.0):
            raise PhysicsError(f"depth step must be finite and > 0, got {self.dz_m!r} m")
        if self.drag.ndim != 1 or self.drag.size < 2 or self.drag.shape != self.static.shape:
            raise PhysicsError(
                f"drag and static force must be 1-D tables of one length (>= 2), got "
                f"{self.drag.shape} and {self.static.shape}"
            )

    @classmethod
    def tabulate(cls, law: ForceLaw, depth_m: float, dz_m: float) -> DepthProfile:
        """The mean law on a grid reaching ``depth_m``."""
        z = np.arange(int(np.ceil(depth_m / dz_m)) + 2) * dz_m
        return cls(dz_m, law.drag(z), law.static(z))

    def scaled(self, drag_factor: np.ndarray | float, static_factor: float) -> DepthProfile:
        """A realisation: drag multiplied pointwise, static force by a constant."""
        return DepthProfile(self.dz_m, self.drag * drag_factor, self.static * static_factor)


@dataclass(frozen=True)
class Floor:
    """The container bottom: a stiff, damped contact once the tip passes ``depth_m``."""

    depth_m: float
    stiffness_n_m: float
    damping_n_s_m: float

    def force(self, z: float, v: float) -> float:
        overlap = z - self.depth_m
        if overlap <= 0.0:
            return 0.0
        return max(self.stiffness_n_m * overlap + self.damping_n_s_m * v, 0.0)


def lognormal_field(
    n: int, dz_m: float, correlation_m: float, amplitude: float, rng: np.random.Generator
) -> np.ndarray:
    """Mean-one positive random multiplier along depth with relative std ``amplitude``.

    A Gaussian field of unit variance and Gaussian correlation of length ``correlation_m``
    (white noise smoothed by a normalised kernel) is exponentiated; log-normal keeps the drag
    positive however strong the fluctuations.
    """
    if amplitude == 0.0:
        return np.ones(n)
    sigma_cells = max(correlation_m / dz_m, 1e-9) / np.sqrt(2.0)
    half = int(np.ceil(4.0 * sigma_cells))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma_cells) ** 2)
    kernel /= np.sqrt(np.sum(kernel**2))
    white = rng.standard_normal(n + 2 * half)
    gauss = np.convolve(white, kernel, mode="valid")
    log_sigma = np.sqrt(np.log1p(amplitude**2))
    return np.exp(log_sigma * gauss - 0.5 * log_sigma**2)


@dataclass(frozen=True)
class Trajectory:
    """Solution of one impact: free fall before t = 0, the integrated penetration, rest after."""

    v_impact: float
    g: float
    t_stop: float  # time of the first v = 0; inf if still moving at the end
    z_stop: float  # depth at t_stop (or at the end of the integration)
    outcome: str  # 'stopped' | 'floor' | 'moving'
    t_end: float
    rhs_evaluations: int  # force-law evaluations, Jacobians included: a deterministic cost
    _solution: object
    _profile: DepthProfile
    _mass: float
    _floor: Floor

    def position(self, t: np.ndarray) -> np.ndarray:
        """z (m) at times ``t`` (s)."""
        return self._evaluate(np.asarray(t, dtype=float), with_acceleration=False)[0]

    def state(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """z (m), v (m/s) and a (m/s^2) at times ``t`` (s)."""
        return self._evaluate(np.asarray(t, dtype=float), with_acceleration=True)

    def _evaluate(self, t: np.ndarray, with_acceleration: bool) -> tuple[np.ndarray, ...]:
        if not np.all(np.isfinite(t)):
            raise PhysicsError("state asked at a non-finite time")
        z, v, a = np.empty_like(t), np.empty_like(t), np.empty_like(t)
        before = t < 0.0
        z[before] = self.v_impact * t[before] + 0.5 * self.g * t[before] ** 2
        v[before] = self.v_impact + self.g * t[before]
        a[before] = self.g
        moving = ~before & (t < self.t_stop)
        if np.any(moving):
            if np.any(t[moving] > self.t_end * (1.0 + 1e-12)):
                raise PhysicsError(f"state asked at t = {t.max():g} s beyond the integration")
            z[moving], v[moving] = self._solution(t[moving])
            if with_acceleration:
                a[moving] = [
                    _acceleration(zi, vi, self._profile, self._mass, self.g, self._floor)
                    for zi, vi in zip(z[moving], v[moving], strict=True)
                ]
        rest = ~before & ~moving
        z[rest], v[rest], a[rest] = self.z_stop, 0.0, 0.0
        return z, v, a


def _acceleration(
    z: float, v: float, profile: DepthProfile, mass: float, g: float, floor: Floor
) -> float:
    x = z / profile.dz_m
    if x <= 0.0:
        drag, static = profile.drag[0], profile.static[0]
    else:
        i = int(x)
        last = profile.drag.size - 1
        if i >= last:
            drag, static = profile.drag[last], profile.static[last]
        else:
            frac = x - i
            drag = profile.drag[i] + frac * (profile.drag[i + 1] - profile.drag[i])
            static = profile.static[i] + frac * (profile.static[i + 1] - profile.static[i])
    return g - (static + drag * v * v + floor.force(z, v)) / mass


def integrate(
    profile: DepthProfile,
    mass_kg: float,
    g: float,
    v_impact: float,
    t_end: float,
    floor: Floor,
    rtol: float,
    atol_m: float,
    method: str = "RK45",
) -> Trajectory:
    """Integrate the penetration from impact until the intruder stops or ``t_end``.

    Once v reaches 0 the static friction holds the intruder (at that instant the resisting force
    exceeds m g, otherwise v would not have turned), so the motion ends there.
    """
    if not (np.isfinite(mass_kg) and mass_kg > 0.0):
        raise PhysicsError(f"mass must be finite and > 0, got {mass_kg!r} kg")
    if not (np.isfinite(g) and g >= 0.0):
        raise PhysicsError(f"gravity must be finite and >= 0, got {g!r} m/s^2")
    if not (np.isfinite(v_impact) and v_impact >= 0.0):
        raise PhysicsError(f"impact velocity must be finite and >= 0, got {v_impact!r} m/s")
    if not (np.isfinite(t_end) and t_end > 0.0):
        raise PhysicsError(f"record length must be finite and > 0, got {t_end!r} s")
    if not (np.all(np.isfinite(profile.drag)) and np.all(np.isfinite(profile.static))):
        raise PhysicsError("force profile contains NaN or infinite values")
    if np.min(profile.drag) < 0.0 or np.min(profile.static) < 0.0:
        raise PhysicsError("drag and static force must be non-negative")

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [y[1], _acceleration(y[0], y[1], profile, mass_kg, g, floor)]

    def halted(_t: float, y: np.ndarray) -> float:
        return y[1]

    halted.terminal = True
    halted.direction = -1.0
    sol = solve_ivp(
        rhs,
        (0.0, t_end),
        [0.0, v_impact],
        method=method,
        rtol=rtol,
        atol=[atol_m, atol_m * 1e3],
        events=halted,
        dense_output=True,
    )
    if sol.status == -1:
        raise PhysicsError(f"integration failed: {sol.message}")
    if not np.all(np.isfinite(sol.y)):
        raise PhysicsError("integration produced non-finite values")
    if sol.t_events[0].size:
        t_stop = float(sol.t_events[0][0])
        z_stop = float(sol.y_events[0][0][0])
        outcome = "floor" if z_stop > floor.depth_m else "stopped"
    else:
        t_stop, z_stop, outcome = np.inf, float(sol.y[0, -1]), "moving"
    return Trajectory(
        v_impact,
        g,
        t_stop,
        z_stop,
        outcome,
        float(sol.t[-1]),
        # Implicit methods build the Jacobian by finite differences, one call per state variable.
        int(sol.nfev + 2 * sol.njev),
        sol.sol,
        profile,
        mass_kg,
        floor,
    )
