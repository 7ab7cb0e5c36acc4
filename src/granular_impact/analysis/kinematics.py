"""From a track z(t) to velocity, acceleration, impact and stop.

v(t) and a(t) are the derivatives of z(t) convolved with a Gaussian whose window (+-3 sigma)
spans a fraction of the record, as in the reference (2.5 %). Smoothing moves the velocity peak
ahead of the true impact and rounds the stop, so both events are then located by least-squares
fits of the raw track around the smoothed estimates:

- impact: z is one polynomial before (free fall) and another after (penetration), joined with
  continuous z and v at t_impact; the impact velocity is that common v;
- stop: before t_stop, z approaches z_stop as a decelerating quartic with v = 0 at t_stop;
  after it, z stays at z_stop.

The reported z, v and a are then smoothed on each side of the impact apart (``smooth_apart``),
so that the jump of the acceleration there is not blurred into the free fall; the penetration's
start is continued back from the impact's z and v.

Before any result, the frames before the impact are fitted with the free fall's acceleration
left free, which must be g (``check_free_fall``): a track in m or mm instead of cm, with t in
ms, or read at a frame rate k times the true one falls at 0.01, 10, 1e-6 or k^2 times g, and
would otherwise give a plausible v_i.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.ndimage import correlate1d
from scipy.optimize import minimize_scalar
from scipy.special import ndtr, stdtrit

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.continuity import resume_offset, runs
from granular_impact.io.tables import check_numbers, read_table
from granular_impact.schema import MAX_FRAME_RATE, MAX_FRAMES, MIN_FRAME_RATE

#: Largest |z_cm| of a track: 100 m, far beyond any drop (at most 2 m) and bed (20 cm).
MAX_TRACK_CM = 1.0e4
#: Each end of a record, and the penetration's start, is continued by the parabola fitted to
#: this many sigma of its frames (a longer stretch would bend a decelerating motion's
#: extension)...
EDGE_FIT_SIGMAS = 3.0
#: ... but the free fall before the impact is a parabola throughout, and fitted over 3 sigma the
#: curvature carried the frames' noise into its a (-28 to +41 m/s^2 on the paper campaign's
#: runs, instead of g): it is fitted over the window's full width.
FREE_FALL_FIT_SIGMAS = 6.0
#: A change-point grid's costs are computed together, in blocks of this many design rows ...
GRID_BLOCK_ELEMENTS = 1 << 16
#: ... whose rounding is within this fraction of the sum of squares they come from (measured on
#: the paper campaign's stops: within 2e-18 of lstsq's).
GRID_COST_ROUNDING = 1e-12
#: The fall before impact must accelerate at g within this fraction of it. The tracker's bias
#: wanders by ~0.005 px over a fall, which the fit's standard error (frames independent) does
#: not count: on the paper campaign's 136 runs the 48 slow ones (standard error below 0.03 g)
#: scatter by 2.6 % (6.6 % at most), up to 6.6 of their standard errors. Air drag takes up to
#: 2.5 % off a 3.8 cm intruder at 6 m/s, and g varies by 0.4 % over the Earth. 15 % is six of
#: that scatter; the errors to catch are far larger: a frame rate off by 2 gives 0.25 or 4 g,
#: a unit of z or t 0.01 g and beyond.
FALL_TOLERANCE = 0.15
#: ... or within this many of the fit's standard errors where that is wider: a short or noisy
#: segment is refused only when it can tell. Five sigma refuse a right track by chance once in
#: 1.7 million (Student's t on the fit's degrees of freedom keeps that for a few frames; the
#: 88 faster runs' deviations stay within 2.9 of them), and still tell 4 g from g on the
#: fastest runs' 2.6 ms falls (standard error 0.12 to 0.16 g).
FALL_SIGMAS = 5.0
#: Up to the velocity's peak (without a contact row) a may exceed g by this fraction of it. The
#: camera rings after the impact (the virtual one 0.1 px at 60 Hz: up to 0.6 g of apparent
#: acceleration), and a cone's peak comes milliseconds after its impact: its stretch took in
#: +0.13 g on the small campaign. Half of g still tells mm from cm (10 g), a frame rate off by 2
#: (4 g) and a cm_per_px off by 2 (2 g).
RING_TOLERANCE = 0.5
#: The change-point fit of an impact without a contact row reaches this many fit_frames past
#: the detected departure from free fall (``_impact_from_departure``). On the paper campaign's
#: flat runs (camera ringing from the impact, a fluctuating drag) 2-4 all leave some impacts
#: tens of frames off: there the contact row from the run's own frames is what times them.
AFTER_FRAMES = 3
#: What makes a track fall at another rate than g, with the factor each gives.
FALL_CAUSES = (
    "Likely: z_cm in m (0.01 g) or mm (10 g) instead of cm, t_s in ms (1e-6 g), a frame rate "
    "(the video header's) k times the true one (k^2 g), a cm_per_px k times the true one "
    "(k g), or a wrong g (--g, constants.g_m_s2)"
)


class KinematicsError(ValueError):
    """A track that cannot give kinematics; the message names the file or run."""


@dataclass(frozen=True)
class Events:
    """Impact and stop of one run (times on the camera clock, positions in metres)."""

    t_impact: float
    z_impact: float
    v_impact: float
    t_stop: float  # NaN when the intruder is still moving at the end of the record
    z_stop: float

    @property
    def stopped(self) -> bool:
        return bool(np.isfinite(self.t_stop))


def _check_moves(z: np.ndarray) -> None:
    """Refuse a track whose travel is within its noise (a static edge, a stuck tracker)."""
    noise = float(np.std(np.diff(z, 2))) / np.sqrt(6.0)  # a second difference triples the variance
    if np.ptp(z) <= 20.0 * noise:
        raise KinematicsError(
            f"the marker does not move (travel {np.ptp(z) * 100:.3g} cm, noise "
            f"{noise * 100:.3g} cm): no drop in the track"
        )


def sigma_frames(n_frames: int, width_fraction: float) -> float:
    """Gaussian sigma (frames) of a window spanning ``width_fraction`` of the record."""
    return max(width_fraction * n_frames / 6.0, 0.5)


def smooth_derivatives(z: np.ndarray, dt: float, sigma: float) -> tuple[np.ndarray, ...]:
    """z, v, a convolved with a Gaussian of ``sigma`` frames.

    The record is extended at each end by the parabola fitted to its last ``EDGE_FIT_SIGMAS``
    of samples, which continues the motion there (free fall at the start, rest at the end)
    instead of inventing a stop or a bounce.
    """
    if sigma * 6.0 >= z.size:
        raise KinematicsError(
            f"the smoothing window ({6 * sigma:.0f} frames) is not shorter than the record "
            f"({z.size} frames): lower smoothing.width_fraction"
        )
    pad = _pad_frames(sigma)
    return _smooth(z, dt, sigma, *_parabola_edges(z, sigma, EDGE_FIT_SIGMAS, pad))


def smooth_apart(
    t: np.ndarray, z: np.ndarray, sigma: float, t_impact: float, z_impact: float, v_impact: float
) -> tuple[np.ndarray, ...]:
    """``smooth_derivatives`` of the frames up to ``t_impact`` and of those after it, each part
    extended at the cut as the record is at its ends, except the penetration's first frames:
    they are continued back from the impact (``_head_from_impact``).

    The impact is a kink of v(t): a jumps from free fall to the bed's deceleration. A window
    across it mixes the free fall into the first millimetres of the penetration, where v then
    comes out low and K(z) falls too fast (h of the flat intruder at z = 0 twice its value in
    the virtual experiment). Either part may be shorter than the window: the free fall's ends
    are continued by its parabola (fitted over ``FREE_FALL_FIT_SIGMAS``), the record's end by
    the parabola of its last ``EDGE_FIT_SIGMAS``.
    """
    dt = float(np.median(np.diff(t)))
    split = int(np.searchsorted(t, t_impact, "right"))
    pad = _pad_frames(sigma)
    fall, bed = z[:split], z[split:]
    parts = []
    if fall.size:
        parts.append(
            _smooth(fall, dt, sigma, *_parabola_edges(fall, sigma, FREE_FALL_FIT_SIGMAS, pad))
        )
    if bed.size:
        lag = (t[split] - t_impact) / dt
        head = _head_from_impact(bed, sigma, pad, lag, z_impact, v_impact * dt)
        tail = _parabola_edges(bed, sigma, EDGE_FIT_SIGMAS, pad)[1]
        parts.append(_smooth(bed, dt, sigma, head, tail))
    return tuple(np.concatenate(columns) for columns in zip(*parts, strict=True))


def _head_from_impact(
    z: np.ndarray, sigma: float, pad: int, lag: float, z_impact: float, step: float
) -> np.ndarray:
    """``pad`` frames before the penetration ``z`` continuing it back from the impact, ``lag``
    frames before its first frame: z_impact + step u + c u^2 (u in frames since the impact),
    c fitted to its first ``EDGE_FIT_SIGMAS`` of frames.

    The intruder's z and v are continuous at the impact, and the impact fit gives both; only the
    deceleration is left to the frames. A free parabola there fitted three coefficients to a
    few sigma of frames: on exact tracks its a missed a cone's onset by 150 m/s^2 (the paper
    campaign's s = 0.2 cone from 2 m started at -500 m/s^2 instead of g) and with 0.01 px of
    noise its first frames scattered by 20 m/s^2 rms (this parabola: 9). The price: a camera
    shaken by the impact moves the image's v there (the virtual one's by up to 0.015 m/s), and
    the continuity turns that into up to ~30 m/s^2 over the first millisecond.
    """
    n = min(max(int(np.ceil(EDGE_FIT_SIGMAS * sigma)), 1), z.size)
    u = lag + np.arange(n)
    known = z_impact + step * u
    c = float(np.dot(u**2, z[:n] - known) / np.dot(u**2, u**2))
    ahead = lag + np.arange(-pad, 0)
    return z_impact + step * ahead + c * ahead**2


def _pad_frames(sigma: float) -> int:
    """Frames added at each end of a part: the kernels' reach (4 sigma) and one."""
    return int(np.ceil(4.0 * sigma)) + 1


def _parabola_edges(
    z: np.ndarray, sigma: float, fit_sigmas: float, pad: int
) -> tuple[np.ndarray, np.ndarray]:
    """``pad`` frames before and after ``z`` from the parabola of its first and last
    ``fit_sigmas`` sigma of frames (at least 3)."""
    n = min(max(int(np.ceil(fit_sigmas * sigma)), 3), z.size)
    head = np.polyval(np.polyfit(np.arange(n), z[:n], 2), np.arange(-pad, 0))
    tail = np.polyval(
        np.polyfit(np.arange(z.size - n, z.size), z[-n:], 2), np.arange(z.size, z.size + pad)
    )
    return head, tail


def _smooth(
    z: np.ndarray, dt: float, sigma: float, head: np.ndarray, tail: np.ndarray
) -> tuple[np.ndarray, ...]:
    """z, v, a of ``z`` by the Gaussian kernels, the record extended by ``head`` and ``tail``
    (``_pad_frames`` each)."""
    pad = head.size
    padded = np.concatenate([head, z, tail])
    out = [
        correlate1d(padded, kernel, mode="nearest")[pad:-pad]
        for kernel in _gaussian_kernels(sigma, pad - 1)
    ]
    return out[0], out[1] / dt, out[2] / dt**2


def _gaussian_kernels(sigma: float, radius: int) -> tuple[np.ndarray, ...]:
    """Truncated Gaussian smoothing, first- and second-derivative kernels with exact moments.

    Truncation leaves plain sampled derivative kernels with a small sum, which the 1/dt^2 of
    the acceleration turns into a large offset; fixing the moments makes all three exact on
    any parabola.
    """
    k = np.arange(-radius, radius + 1, dtype=float)
    w = np.exp(-0.5 * (k / sigma) ** 2)
    w /= w.sum()
    first = k * w / np.sum(k * k * w)
    second = (k * k - np.sum(k * k * w)) * w
    second *= 2.0 / np.sum(k * k * second)
    return w, first, second


def onset_order(slope: float) -> int:
    """Leading power of the departure from free fall after impact.

    A flat face meets its full drag at once (the acceleration jumps: tau^2 in z); a cone's
    penetrated width grows like z, its drag like z^2 (acceleration ~ tau^2, so tau^4 in z).
    """
    return 2 if slope == 0.0 else 4


def _impact_model(g: float, order: int):
    """Free fall (known g) throughout, plus a departure c1 tau^p + c2 tau^(p+1) + c3 tau^(p+2)
    after the join: the third term keeps the model exact enough over the AFTER_FRAMES window
    (over 4 fit_frames two left 0.14 frames of model error on an exact flat drop)."""

    def design(tau: np.ndarray, power=np.power) -> tuple[np.ndarray, np.ndarray]:
        after = np.maximum(tau, 0.0)
        columns = [np.ones_like(tau), tau, *(power(after, order + k) for k in range(3))]
        return np.stack(columns, axis=-1), 0.5 * g * tau**2

    return design


def _stop_design(tau: np.ndarray, power=np.power) -> tuple[np.ndarray, np.ndarray]:
    """A decelerating approach to rest, z_stop + c2 tau^2 + c4 tau^4 with v = 0 at the join,
    then rest.

    Over the ~10 ms approach the fit spans, the tau^4 term is resolved: a parabola leaves it to
    the join (a cubic came out 0.47-0.58 frames late on exact tracks). No tau^3 term: the jerk
    vanishes at rest, since the drag h v^2 and the change of f(z) both fade with v; left free,
    it traded against the join and put the paper campaign's stops 0.63 frames (rms) from the
    truth, without it 0.36.
    """
    before = tau < 0.0
    columns = [np.ones_like(tau)] + [np.where(before, power(tau, k), 0.0) for k in (2, 4)]
    return np.stack(columns, axis=-1), np.zeros_like(tau)


def _change_point(
    t: np.ndarray, z: np.ndarray, measured: np.ndarray, window: slice, design
) -> tuple[float, np.ndarray]:
    """Join time of a piecewise model fitted to the measured frames of the fixed ``window``.

    Every candidate is judged on the same samples, so a join placed early or late must explain
    the other regime with the wrong model and pays for it. Bridged frames are left out: a
    straight line across a gap in a decelerating track is off by a T^2 / 8 there.
    """
    keep = measured[window]
    tw, zw = t[window][keep], z[window][keep]
    if tw.size < 8:
        raise KinematicsError("the record is too short around the event for the fit")

    def fit(t_join: float) -> tuple[float, np.ndarray]:
        matrix, known = design(tw - t_join)
        coef, *_ = np.linalg.lstsq(matrix, zw - known, rcond=None)
        residual = zw - known - matrix @ coef
        return float(residual @ residual), coef

    inner = np.arange(2, tw.size - 2)
    best = inner[_grid_minimum(tw, zw, design, tw[inner], lambda join: fit(join)[0])]
    result = minimize_scalar(
        lambda x: fit(x)[0],
        bounds=(tw[best - 1], tw[best + 1]),
        method="bounded",
        options={"xatol": (tw[1] - tw[0]) * 1e-4},
    )
    return float(result.x), fit(float(result.x))[1]


def _grid_costs(
    tw: np.ndarray, zw: np.ndarray, design, joins: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Lower bounds of the residual sums of squares ``_change_point`` finds for the joins, to
    rounding, and the sums of squares they were taken from (what their rounding scales with).

    All joins of a block at once: the designs' columns are orthonormalised together
    (Gram-Schmidt, twice), where LAPACK's one small solve per join costs some 30 times more.
    Every column is kept, so each cost is at most the least-squares one, which is at most
    lstsq's (its rank cut can only drop columns). The powers come by products: glibc's pow of a
    negative number costs ~0.7 us.
    """
    block = max(1, GRID_BLOCK_ELEMENTS // tw.size)
    costs, scales = [], []
    for start in range(0, joins.size, block):
        matrices, known = design(tw[None, :] - joins[start : start + block, None], _product_power)
        residual = zw - known
        scales.append(np.einsum("kn,kn->k", residual, residual))
        basis: list[np.ndarray] = []
        for column in np.moveaxis(matrices, -1, 0):
            for _ in range(2):
                for q in basis:
                    column = column - np.einsum("kn,kn->k", q, column)[:, None] * q
            norm = np.linalg.norm(column, axis=1)
            q = column / np.where(norm > 0.0, norm, 1.0)[:, None]
            basis.append(q)
            residual = residual - np.einsum("kn,kn->k", q, residual)[:, None] * q
        costs.append(np.einsum("kn,kn->k", residual, residual))
    return np.concatenate(costs), np.concatenate(scales)


def _grid_minimum(tw: np.ndarray, zw: np.ndarray, design, joins: np.ndarray, cost) -> int:
    """Index of the join of least ``cost`` (the first of equal ones), ``cost`` evaluated only
    where ``_grid_costs``'s lower bound leaves it a chance: bit for bit the one-by-one scan's
    choice, at the price of a few fits."""
    bounds, scales = _grid_costs(tw, zw, design, joins)
    bounds = bounds - GRID_COST_ROUNDING * scales
    best, least = -1, np.inf
    for index in np.argsort(bounds, kind="stable"):
        if bounds[index] > least:
            break
        value = cost(joins[index])
        if value < least or (value == least and index < best):
            best, least = int(index), value
    return best


def _product_power(x: np.ndarray, k: int) -> np.ndarray:
    """``x**k`` for an integer ``k >= 1`` by repeated products (within an ulp or two of it)."""
    out = x
    for _ in range(k - 1):
        out = out * x
    return out


def free_fall(t: np.ndarray, z: np.ndarray, g: float) -> np.ndarray:
    """Velocity and position at t = 0 (``np.polyval`` coefficients) of the free fall at ``g``
    fitted to the frames (t, z)."""
    return np.polyfit(t, z - 0.5 * g * t**2, 1)


def opening_frames(fit_frames: int, n_frames: int) -> int:
    """How many of a record's first frames the impact fit without a contact row takes as free
    fall: ``fit_frames``, at most a quarter of the record."""
    return min(fit_frames, n_frames // 4)


def fall_acceleration(t: np.ndarray, z: np.ndarray, g: float) -> tuple[float, float]:
    """Acceleration (m/s^2) of the frames (t, z) and its standard error: ``free_fall`` with a
    term c t^2 added, so a = g + 2 c (t counted from the last frame: a lab's clock may read
    hours)."""
    tau = t - t[-1]
    coef, cov = np.polyfit(tau, z - 0.5 * g * tau**2, 2, cov=True)
    return g + 2.0 * float(coef[0]), 2.0 * float(np.sqrt(cov[0, 0]))


def check_free_fall(
    t: np.ndarray,
    z: np.ndarray,
    measured: np.ndarray,
    v_smooth: np.ndarray,
    t_impact: float,
    g: float,
    opening: int | None,
) -> None:
    """Refuse a track that does not fall at ``g`` (m/s^2) before its impact.

    The measured frames before ``t_impact`` are fitted by ``fall_acceleration``: a must be g
    within FALL_TOLERANCE of it, or FALL_SIGMAS standard errors of a (as Student's t on the
    fit's degrees of freedom) where that is wider; fewer than 4 frames cannot tell.

    Without a contact row (``opening``: the first frames the impact fit took as free fall) the
    impact is found with g, and a track falling at another rate pulls it towards its first
    frames, where the frames before it cannot tell. The impact must then leave the ``opening``
    frames, and the track must not fall faster than g (by RING_TOLERANCE, or the standard
    errors) up to the peak of the smoothed velocity ``v_smooth``: a cone's comes after its
    impact, but past an impact the bed only holds the intruder back, and a parabola's fitted
    acceleration is an average of the track's with positive weights.
    """
    if opening is not None and t_impact < t[opening]:
        raise KinematicsError(
            f"without a contact row, the impact is where the track leaves the free fall at g = "
            f"{g:g} m/s^2, and it leaves it within the first {opening} frames, which that fit "
            f"takes as free fall. {FALL_CAUSES}; or an impact this fit cannot place (a sharp "
            f"cone's): give the contact row"
        )
    _check_stretch(t, z, measured & (t < t_impact), g, "before impact", FALL_TOLERANCE, True)
    if opening is not None:
        peak = measured & (np.arange(t.size) < int(np.argmax(v_smooth)))
        _check_stretch(t, z, peak, g, "before its velocity peaks", RING_TOLERANCE, False)


def _check_stretch(
    t: np.ndarray,
    z: np.ndarray,
    stretch: np.ndarray,
    g: float,
    where: str,
    tolerance: float,
    two_sided: bool,
) -> None:
    """Refuse the frames ``stretch`` (described by ``where``) if their acceleration is off g,
    either way or only above it, by more than ``tolerance`` of g and FALL_SIGMAS standard
    errors."""
    n = int(stretch.sum())
    if n < 4:
        return
    a, sigma = fall_acceleration(t[stretch], z[stretch], g)
    allowed = max(tolerance * g, float(stdtrit(n - 3, ndtr(FALL_SIGMAS))) * sigma)
    excess = abs(a - g) if two_sided else a - g
    if excess > allowed:
        raise KinematicsError(
            f"the track accelerates at {a:.4g} +- {sigma:.2g} m/s^2 over its {n} frames {where}, "
            f"{a / g:.3g} times g = {g:g} m/s^2 (allowed: {allowed / g:.2g} of it). {FALL_CAUSES}"
        )


def _departure_from_free_fall(t: np.ndarray, z: np.ndarray, g: float, first: int) -> int:
    """First frame where the track falls behind the free fall fitted to the frames before it.

    The reference takes the impact at the peak of v(t); a sharp cone at low speed keeps
    accelerating after touching the bed (its drag grows from zero), so its velocity peaks long
    after impact. Leaving free fall marks the impact for every shape. The fit starts on the
    opening frames and grows to all but the last ``first`` frames before the departure it
    finds, until that departure holds: fitted to the opening frames alone, its velocity error
    carried over a long fall put an exact flat drop's departure up to 260 frames early in a
    quarter of the noise draws, and the change-point window then ended before the impact.
    """
    n = opening_frames(first, t.size)
    while True:
        coef = free_fall(t[:n], z[:n], g)
        residual = z - (np.polyval(coef, t) + 0.5 * g * t**2)
        noise = max(float(np.std(residual[:n])), 1e-12)
        behind = residual < -6.0 * noise
        lasting = behind[:-2] & behind[1:-1] & behind[2:]
        if not lasting.any():
            raise KinematicsError("the track never leaves free fall: no impact in the record")
        departure = int(np.argmax(lasting))
        if departure - first <= n:
            return departure
        n = departure - first


def _impact_from_departure(
    t: np.ndarray, z: np.ndarray, measured: np.ndarray, g: float, order: int, fit_frames: int
) -> tuple[float, float, float]:
    """Time, position and speed of the impact where the track leaves free fall: the
    change-point fit of ``_impact_model`` from the record's start (a cone's departure grows
    like tau^4 and is detected late) to AFTER_FRAMES fit_frames past the detected departure.

    The departure shows frames after the impact (as many as the noise takes to exceed), so a
    window ending one fit_frames after it held too little penetration: 2 of 16 noisy exact
    flat drops (1 m/s, 0.007 px) put the impact 30 frames early; within 3 fit_frames all 16
    land within 2.2 frames.
    """
    guess = _departure_from_free_fall(t, z, g, fit_frames)
    window = slice(0, min(guess + AFTER_FRAMES * fit_frames, t.size))
    t_impact, coef = _change_point(t, z, measured, window, _impact_model(g, order))
    return t_impact, float(coef[0]), float(coef[1])


def impact_at_contact(
    t: np.ndarray, z: np.ndarray, measured: np.ndarray, z_contact: float, g: float, fit_frames: int
) -> tuple[float, float]:
    """Time and speed at which the free fall before contact reaches the calibrated surface."""
    crossing = int(np.argmax(z >= z_contact))
    if z[crossing] < z_contact or crossing < 3:
        raise KinematicsError(
            f"the marker does not cross its contact row ({z_contact * 100:.4f} cm) after the "
            f"record starts: no free fall before impact to fit"
        )
    window = slice(max(crossing - 2 * fit_frames, 0), crossing)
    keep = measured[window]
    tw, zw = t[window][keep], z[window][keep]
    if tw.size < 3:
        raise KinematicsError("fewer than 3 measured frames of free fall before contact")
    coef = free_fall(tw, zw, g)
    roots = np.roots([0.5 * g, coef[0], coef[1] - z_contact])  # leading zero dropped if g = 0
    real = [r.real for r in roots if abs(r.imag) < 1e-12]
    t_impact = float(min(real, key=lambda r: abs(r - t[crossing])))
    return t_impact, float(coef[0] + g * t_impact)


def find_events(
    t: np.ndarray,
    z: np.ndarray,
    v_smooth: np.ndarray,
    sigma: float,
    fit_frames: int,
    g: float,
    order: int,
    z_contact: float | None,
    stop_fit_s: float,
    measured: np.ndarray,
) -> Events:
    """Impact and stop of a track (camera clock, metres).

    Impact: where the free fall reaches the calibrated contact position, when the run has one;
    otherwise where the track leaves free fall (change-point fit). Stop: near where the smoothed
    velocity first reaches zero, located by a change-point fit of the raw track. Only the
    ``measured`` frames (not bridged across a gap) enter the fits.
    """
    reach = int(np.ceil(4.0 * sigma))
    if z_contact is not None:
        t_impact, v_impact = impact_at_contact(t, z, measured, z_contact, g, fit_frames)
        z_impact = z_contact
    else:
        t_impact, z_impact, v_impact = _impact_from_departure(t, z, measured, g, order, fit_frames)
    # The smoothed ramp to rest stays above zero by about a sigma / sqrt(2 pi); a tenth of a
    # per cent of the impact speed is crossed within a sigma or two of the stop.
    slow = np.flatnonzero((t > t_impact) & (v_smooth <= 1e-3 * v_impact))
    if slow.size == 0:
        return Events(t_impact, z_impact, v_impact, float("nan"), float(z[-1]))
    if slow[0] + reach >= t.size:
        # Reported as "still moving", a wide filter would hide a stop it merely smeared out.
        raise KinematicsError(
            f"the smoothed velocity reaches zero {t.size - slow[0]} frames before the end of "
            f"the record, within the smoothing reach ({reach} frames): the stop cannot be "
            f"located; lower smoothing.width_fraction"
        )
    guess = int(slow[0])
    # The last ~10 ms before rest carry the curvature that times the stop; a shorter window
    # leaves the fit at the mercy of the tracker's sub-0.01 px residuals (measured: 1-frame
    # accuracy for 71 of 95 runs with 4 sigma + fit frames, 94 of 95 with 300 frames).
    dt = float(t[1] - t[0])
    first = max(guess - int(round(stop_fit_s / dt)), int(np.searchsorted(t, t_impact)) + 1)
    window = slice(first, min(guess + fit_frames, t.size))
    t_stop, coef = _change_point(t, z, measured, window, _stop_design)
    return Events(t_impact, z_impact, v_impact, t_stop, float(coef[0]))


def read_track(
    path: str | Path,
    max_gap_frames: int,
    resume_tolerance_cm: float = SmoothingConfig.resume_tolerance_cm,
) -> tuple[np.ndarray, ...]:
    """t (s), z (m) and the bridged-frame mask of a checked track CSV.

    Frames without a position, and frames missing from the table (a step of t_s of several
    frame intervals), are bridged by linear interpolation only when ``max_gap_frames`` allows,
    and marked; at the record's ends they are cut off. Steps that are not whole frames are
    refused, and so is a gap after which the track resumes more than ``resume_tolerance_cm``
    from where its motion leads (``check_continuity``).
    """
    path = Path(path)
    track = read_table(path, ("t_s", "z_cm", "quality"), KinematicsError, "track")
    t_read = check_numbers(path, track, "t_s", "finite", KinematicsError)
    if len(track) < 10 or not np.all(np.diff(t_read) > 0):
        raise KinematicsError(f"{path}: t_s must increase over at least 10 frames")
    t, rows = _frame_grid(path, t_read)
    z_read = pd.to_numeric(track["z_cm"], errors="coerce").to_numpy() / 100.0
    if np.any(np.abs(z_read[np.isfinite(z_read)]) > MAX_TRACK_CM / 100.0):
        raise KinematicsError(f"{path}: z_cm beyond +-{MAX_TRACK_CM:g} cm: not a drop's track")
    z, bad = np.full(t.size, np.nan), np.ones(t.size, dtype=bool)
    z[rows] = z_read
    bad[rows] = ~np.isfinite(z_read) | (track["quality"].to_numpy() != "ok")
    # The record is what was measured: flagged frames at its ends are cut, not bridged.
    measured = np.flatnonzero(~bad)
    if measured.size < 10:
        raise KinematicsError(f"{path}: fewer than 10 frames with a position")
    keep = slice(int(measured[0]), int(measured[-1]) + 1)
    t, z, bad = t[keep], z[keep], bad[keep]
    if bad.any():
        start, stop = max(runs(bad), key=lambda gap: gap[1] - gap[0])
        longest = stop - start
        if longest > max_gap_frames:
            raise KinematicsError(
                f"{path}: {int(bad.sum())} frames without a position (longest gap {longest} "
                f"frames, from frame {start + keep.start}); "
                f"smoothing.max_gap_frames = {max_gap_frames} allows bridging gaps up to that "
                f"length inside the record"
            )
        check_continuity(path, z, bad, keep.start, resume_tolerance_cm)
    z[bad] = np.interp(t[bad], t[~bad], z[~bad])
    return t, z, bad


def check_continuity(
    path: Path, z: np.ndarray, bad: np.ndarray, first: int, tolerance_cm: float
) -> None:
    """Refuse a gap (``bad`` frames, the record starting at frame ``first``) after which the
    track (z in m) resumes more than ``tolerance_cm`` from where its motion on both sides
    leads (``continuity.resume_offset``): a tracker that crossed it onto another feature, whose
    bridge would join two curves into a plausible drop with the wrong v_i and z_stop."""
    frames = np.arange(z.size, dtype=float)
    measured = np.flatnonzero(~bad)
    for start, stop in runs(bad):
        before, after = measured[measured < start], measured[measured >= stop]
        offset_cm = 100.0 * resume_offset(frames, z, before, after)
        if abs(offset_cm) > tolerance_cm:
            raise KinematicsError(
                f"{path}: after the lost frames {start + first}-{stop - 1 + first} the track "
                f"resumes {offset_cm:+.3g} cm from where its motion leads (allowed: "
                f"smoothing.resume_tolerance_cm = {tolerance_cm:g}): a splice onto another "
                f"feature; track the video again (granular-impact track --roi) or cut the track "
                f"there"
            )


def _frame_grid(path: Path, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The times of every frame of the record and the frame of each row of ``t``.

    A camera's frames are evenly spaced: a step of several intervals means rows are missing
    (their times are filled in), a step that is not a whole number of them is refused, and so
    is an interval no camera records at (``schema.MIN_FRAME_RATE`` to ``MAX_FRAME_RATE``).
    """
    dt = float(np.median(np.diff(t)))
    if not 1.0 / MAX_FRAME_RATE <= dt <= 1.0 / MIN_FRAME_RATE:
        raise KinematicsError(
            f"{path}: t_s steps by {dt:.3g} s, a frame rate of {1.0 / dt:.3g} frames/s, outside "
            f"the {MIN_FRAME_RATE:g} to {MAX_FRAME_RATE:g} frames/s cameras record at"
        )
    steps = np.diff(t) / dt
    whole = np.rint(steps)
    uneven = np.abs(steps - whole) > 0.01
    if uneven.any():
        row = int(np.argmax(uneven))
        raise KinematicsError(
            f"{path}: t_s is not evenly spaced: rows {row + 1} and {row + 2} are "
            f"{steps[row]:.3g} frame intervals ({dt:.3g} s) apart, not a whole number"
        )
    rows = np.concatenate([[0], np.cumsum(whole.astype(np.int64))])
    if rows[-1] >= MAX_FRAMES or abs(t[0]) > MAX_FRAMES * dt:
        raise KinematicsError(f"{path}: t_s spans more than the {MAX_FRAMES} frames of a record")
    if rows[-1] == t.size - 1:
        return t, rows
    full = t[0] + np.arange(rows[-1] + 1) * dt
    full[rows] = t
    return full, rows


def kinematics(
    track_path: str | Path,
    mass_kg: float,
    slope: float,
    config: SmoothingConfig,
    g: float,
    z_contact_cm: float | None = None,
) -> tuple[pd.DataFrame, dict]:
    """Velocity, acceleration, impact and stop of one run from its track.

    Parameters
    ----------
    track_path
        Track CSV with ``t_s, z_cm, quality`` (as ``track_video`` writes it).
    mass_kg
        The intruder's mass.
    slope
        Cone slope s (0: flat), which sets how the track departs from free fall at impact.
    config
        The ``smoothing`` section: Gaussian window, fit lengths, gaps allowed.
    g
        Gravity (m/s^2).
    z_contact_cm
        The track's z with the tip resting on the bed surface (calibration); without it the
        impact is where the track leaves free fall.

    Returns
    -------
    frame : pandas.DataFrame
        ``t_s, z_cm, v_m_s, a_m_s2, quality`` per frame, t and z from impact, z downward.
    events : dict
        ``t_impact_s, v_i_m_s, K_i_J, t_stop_s, z_stop_cm, stopped, sigma_frames``.

    Raises
    ------
    KinematicsError
        The track is unreadable, unevenly spaced, has unbridged gaps or a gap after which it
        resumes away from its motion (a splice), does not move, moves upward at impact, does
        not fall at g before it (``check_free_fall``), or gives no impact, no stop or
        non-finite values; the message names the file.
    """
    t, z, bridged = read_track(track_path, config.max_gap_frames, config.resume_tolerance_cm)
    return track_kinematics(t, z, bridged, mass_kg, slope, config, g, z_contact_cm, track_path)


def track_kinematics(
    t: np.ndarray,
    z: np.ndarray,
    bridged: np.ndarray,
    mass_kg: float,
    slope: float,
    config: SmoothingConfig,
    g: float,
    z_contact_cm: float | None,
    where: str | Path,
) -> tuple[pd.DataFrame, dict]:
    """``kinematics`` of a track already read (t in s, z in m); errors name ``where``.

    A track that does not move, that enters the bed upward, that does not fall at g before it,
    or whose kinematics are not finite is refused: none is a drop as the track claims it, and
    each would otherwise give a plausible-looking number.
    """
    dt = float(np.median(np.diff(t)))
    sigma = sigma_frames(t.size, config.width_fraction)
    try:
        _check_moves(z)
        z_s, v, a = smooth_derivatives(z, dt, sigma)
        contact = None if z_contact_cm is None else z_contact_cm / 100.0
        events = find_events(
            t,
            z,
            v,
            sigma,
            config.fit_frames,
            g,
            onset_order(slope),
            contact,
            config.stop_fit_s,
            ~bridged,
        )
        if not events.v_impact > 0.0:
            raise KinematicsError(
                f"the marker moves upward at impact (v_i = {events.v_impact:.3g} m/s): z_cm must "
                "grow downward"
            )
        opening = None if contact is not None else opening_frames(config.fit_frames, t.size)
        check_free_fall(t, z, ~bridged, v, events.t_impact, g, opening)
        # The events are found on the whole record's smoothing; what is reported is smoothed
        # on each side of the impact apart.
        z_s, v, a = smooth_apart(t, z, sigma, events.t_impact, events.z_impact, events.v_impact)
        finite = [
            events.t_impact,
            events.z_impact,
            events.z_stop,
            0.5 * mass_kg * events.v_impact**2,
        ]
        if not (np.all(np.isfinite(finite)) and np.isfinite(v).all() and np.isfinite(a).all()):
            raise KinematicsError("the kinematics are not finite numbers: not a drop's track")
    except KinematicsError as err:
        raise KinematicsError(f"{where}: {err}") from None
    frame = pd.DataFrame(
        {
            "t_s": t - events.t_impact,
            "z_cm": (z_s - events.z_impact) * 100.0,
            "v_m_s": v,
            "a_m_s2": a,
            "quality": np.where(bridged, "bridged", "ok"),
        }
    )
    summary = {
        "t_impact_s": events.t_impact,
        "v_i_m_s": events.v_impact,
        "K_i_J": 0.5 * mass_kg * events.v_impact**2,
        "t_stop_s": events.t_stop - events.t_impact,
        "z_stop_cm": (events.z_stop - events.z_impact) * 100.0,
        "stopped": events.stopped,
        "sigma_frames": sigma,
    }
    return frame, summary
