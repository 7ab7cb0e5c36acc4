"""Fits of the stopping laws and the scaling collapses that test the collisional model.

- eq. 3 and eq. 4 of the reference: z_stop(K_i) and t_stop(K_i) for constant f and h = b,
  fitted per intruder and target, with standard errors from the fit's covariance;
- the integral of h dz scaled by (1 + s^2) across cone slopes, with the tip contribution of
  s > 1 cones estimated from slopes of the curves beyond z > l_tip; by w^2 across widths; by
  rho_g across targets; and rho_g z_stop, rho_g^(1/2) t_stop across targets.

How well a family collapses is one number: the mean over the common depth (or energy) range of
the spread of the scaled curves divided by their mean; the same number of the unscaled curves
is given beside it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


class CollapseError(ValueError):
    """Data that cannot be fitted or collapsed; the message names the group."""


#: Columns of fits.csv (a ``<law>_note`` column is added when a fit fails), present even when
#: no group could be fitted.
FIT_COLUMNS = (
    ["group", "runs"]
    + [
        f"{law}_{key}"
        for law in ("eq3", "eq4")
        for key in ("b_kg_m", "b_err", "f_N", "f_err", "rms_rel", "at_bound", "unconstrained")
    ]
    + ["t_stop_plateau_s", "t_stop_trend_s_per_decade", "t_stop_trend_err"]
)


#: A fitted parameter whose standard error is above this fraction of its value is not
#: determined by the data: its 2-sigma interval reaches zero.
MAX_RELATIVE_ERROR = 0.5


def z_stop_law(k_i: np.ndarray, b: float, f: float, m: float, g: float) -> np.ndarray:
    """Eq. 3: z_stop = (m / 2b) ln(1 + 2 b K_i / (m (f - m g)))."""
    return m / (2 * b) * np.log1p(2 * b * k_i / (m * (f - m * g)))


def t_stop_law(k_i: np.ndarray, b: float, f: float, m: float, g: float) -> np.ndarray:
    """Eq. 4: t_stop = atan(sqrt(2 b K_i / (m (f - m g)))) / sqrt(b (f / m^2 - g / m))."""
    return np.arctan(np.sqrt(2 * b * k_i / (m * (f - m * g)))) / np.sqrt(b * (f / m**2 - g / m))


def fit_law(law, k_i: np.ndarray, y: np.ndarray, m: float, g: float) -> dict:
    """Least-squares b (kg/m) and f (N) of a stopping law, with standard errors.

    Parameters
    ----------
    law
        ``z_stop_law`` (eq. 3) or ``t_stop_law`` (eq. 4).
    k_i
        Impact energies (J) of the runs of one intruder in one target.
    y
        Their stopping depths (m) or times (s).
    m, g
        Mass (kg) and gravity (m/s^2).

    Returns
    -------
    dict
        ``b_kg_m, b_err, f_N, f_err, rms_rel``; ``at_bound`` (the fit is pinned at a bound:
        the law cannot follow the data) and ``unconstrained`` (pinned, or a parameter whose
        standard error exceeds half its value, ``MAX_RELATIVE_ERROR``: the data do not determine
        it, however small the residual; such a fit is no measurement of b and f).

    Raises
    ------
    CollapseError
        Fewer than three runs, or the fit does not converge.
    """
    # Imported here: the figures read this module's laws, and scipy.optimize is a third of
    # their stages' import time.
    from scipy.optimize import curve_fit

    if k_i.size < 3:
        raise CollapseError(f"{k_i.size} runs: at least 3 are needed to fit b and f")
    start = (1.0, 3.0 * m * g)
    try:
        (b, f), cov = curve_fit(
            lambda k, b, f: law(k, b, f, m, g),
            k_i,
            y,
            p0=start,
            bounds=([1e-6, m * g * (1 + 1e-6)], [1e3, 1e4]),
            maxfev=20000,
        )
    except RuntimeError as err:
        raise CollapseError(f"fit did not converge: {err}") from None
    err_b, err_f = np.sqrt(np.diag(cov))
    residual = y - law(k_i, b, f, m, g)
    # A fit pinned at a bound means the law cannot follow the data (e.g. eq. 4 against a t_stop
    # that falls with K_i): it is reported and flagged, not hidden.
    pinned = bool(b > 0.99e3 or b < 1e-5 or f < m * g * (1 + 1e-4))
    loose = not (err_b <= MAX_RELATIVE_ERROR * b and err_f <= MAX_RELATIVE_ERROR * f)
    return {
        "b_kg_m": b,
        "b_err": err_b,
        "f_N": f,
        "f_err": err_f,
        "rms_rel": float(np.sqrt(np.mean((residual / y) ** 2))),
        "at_bound": pinned,
        "unconstrained": pinned or loose,
    }


def plateau_trend(k_i: np.ndarray, t_stop: np.ndarray, from_j: float) -> dict:
    """Mean t_stop above ``from_j`` and its trend d t_stop / d log10 K_i there, with the trend's
    standard error (NaN with fewer than three energies above ``from_j``)."""
    high = k_i > from_j
    trend = {"t_stop_plateau_s": float(np.mean(t_stop[high])) if high.any() else float("nan")}
    if np.unique(np.round(k_i[high], 3)).size < 3:
        return trend | {"t_stop_trend_s_per_decade": np.nan, "t_stop_trend_err": np.nan}
    (slope, _), cov = np.polyfit(np.log10(k_i[high]), t_stop[high], 1, cov=True)
    return trend | {
        "t_stop_trend_s_per_decade": float(slope),
        "t_stop_trend_err": float(np.sqrt(cov[0, 0])),
    }


#: Where the curves' mean lies within this many of its standard errors of zero, it is not
#: resolved from zero and their spread relative to it is undefined.
UNRESOLVED_SIGMA = 2.0


def spread(
    curves: list[tuple[np.ndarray, np.ndarray]],
    lo: float,
    hi: float,
    points: int = 200,
    errors: list[np.ndarray] | None = None,
) -> float:
    """Mean over [lo, hi] of std / |mean| across curves (x, y) interpolated on a common grid.

    ``errors`` are the curves' standard errors on their own x (NaN where unknown): the depths
    where the mean of the curves is within ``UNRESOLVED_SIGMA`` standard errors of zero are left
    out. Every int h dz starts at 0: there its measured values are noise about zero, and their
    std over their nearly cancelling mean, a ratio of two noises, is heavy-tailed (one depth out
    of 200 gave a campaign a spread of 138 % instead of 2 %).
    """
    if len(curves) < 2 or not hi > lo:
        return float("nan")
    x = np.linspace(lo, hi, points)
    values = np.array([np.interp(x, cx, cy) for cx, cy in curves])
    mean = np.abs(values.mean(axis=0))
    inside = mean > 1e-12 * mean.max()  # exactly 0 without noise (a true model)
    if errors is not None:
        sigma = np.array([np.interp(x, cx, e) for (cx, _), e in zip(curves, errors, strict=True)])
        standard_error = np.sqrt(np.sum(sigma**2, axis=0)) / len(curves)
        inside &= ~(mean <= UNRESOLVED_SIGMA * standard_error)  # NaN errors keep the depth
    if not inside.any():
        return float("nan")
    return float(np.mean(values.std(axis=0)[inside] / mean[inside]))


def _common_range(curves: list[tuple[np.ndarray, np.ndarray]], lo: float) -> tuple[float, float]:
    """Depths every curve covers, from ``lo`` on; NaN for a family absent from the campaign."""
    if not curves:
        return float("nan"), float("nan")
    return max([lo] + [float(c[0][0]) for c in curves]), min(float(c[0][-1]) for c in curves)


def plateau_slope(curve: pd.DataFrame, from_cm: float) -> tuple[float, float]:
    """d(int h dz)/dz beyond ``from_cm`` (kg/m) by a straight-line fit, and its error.

    Each depth is weighted by its band (``int_h_std_kg``): the end of a curve, where only the
    deepest runs remain, would otherwise pull the slope. The error comes from h(z)'s own
    pointwise standard error (``h_std_kg_m``, the drag stage's jackknife), carried through the
    fit as a weighted sum of the depth increments, and
    inflated by the integrated autocorrelation time of h's normalised residuals (depths per
    independent one). The fit's own residuals cannot give it: the errors of int h dz accumulate
    along depth, so the curve wanders about its line with small residuals while its slope is
    off by much more (on 400 independent virtual campaigns the fit's formal error, even
    inflated, was 5-7 times too small). Without a band (a true model, a group of two runs) the
    fit is unweighted and the error NaN; NaN for both with fewer than five depths. On those
    campaigns the new error is still about 20 % short of the scatter (the autocorrelation time
    of a few independent stretches comes out low).
    """
    beyond = curve[curve["z_cm"] >= from_cm]
    band = beyond.get("int_h_std_kg", pd.Series(np.nan, index=beyond.index)).to_numpy()
    banded = beyond[np.isfinite(band) & (band > 0.0)]
    if len(banded) < 5:
        if len(beyond) < 5:
            return float("nan"), float("nan")
        return float(np.polyfit(beyond["z_cm"] / 100.0, beyond["int_h_kg"], 1)[0]), float("nan")
    z_m, y = banded["z_cm"].to_numpy() / 100.0, banded["int_h_kg"].to_numpy()
    weight = banded["int_h_std_kg"].to_numpy() ** -2.0
    centred = z_m - np.sum(weight * z_m) / np.sum(weight)
    # slope = sum_i c_i y_i with sum c_i = 0, i.e. sum_j A_j (y_j - y_j-1): A_j = sum_{i>=j} c_i.
    c = weight * centred / np.sum(weight * centred**2)
    slope = float(c @ y)
    on_increment = np.cumsum(c[::-1])[::-1][1:]
    h_std = banded.get("h_std_kg_m", pd.Series(np.nan, index=banded.index)).to_numpy()
    # h of the increment between two depths: the mean of its ends'.
    step_h = 0.5 * (banded["h_kg_m"].to_numpy()[1:] + banded["h_kg_m"].to_numpy()[:-1])
    step_std = 0.5 * (h_std[1:] + h_std[:-1])
    if not np.all(np.isfinite(step_std) & (step_std > 0.0)):
        return slope, float("nan")
    tau = autocorrelation_time((step_h - slope) / step_std)
    variance = tau * np.sum((on_increment * step_std * np.diff(z_m)) ** 2)
    return slope, float(np.sqrt(variance))


def autocorrelation_time(series: np.ndarray) -> float:
    """1 + 2 sum of the autocorrelation up to its first non-positive lag (1 for white noise)."""
    centred = series - series.mean()
    power = float(centred @ centred)
    if power == 0.0:
        return 1.0
    tau = 1.0
    for lag in range(1, centred.size):
        rho = float(centred[lag:] @ centred[:-lag]) / power
        if rho <= 0.0:
            break
        tau += 2.0 * rho
    return tau


def tip_factor(slope: float, h_side: float, h_tip: float) -> float:
    """What int h dz of a cone is multiplied by to collapse with the others once its tip term is
    counted: (1 + s^2) / (1 + h_tip / h_side), with h_side = the face term C rho w^2 / (1 + s^2)."""
    return (1 + slope * slope) / (1 + h_tip / h_side)


def shape_collapse(
    curves: dict[float, pd.DataFrame], width_cm: float, tip_slope: float
) -> tuple[dict, pd.DataFrame]:
    """(1 + s^2) collapse across slopes, and the tip term of cones sharper than ``tip_slope``.

    Parameters
    ----------
    curves
        The drag stage's table (``z_cm``, ``int_h_kg``) of each slope s, one width, one target.
    width_cm
        Their width; a cone's tip is s w / 2 long.
    tip_slope
        Cones with s above this carry a tip term; the others give the face term C rho w^2.

    Returns
    -------
    metrics : dict
        Spreads of int h dz beyond the longest tip (``range_cm``; NaN if a curve ends before it),
        of the same at equal displaced volume (``volume_range_cm``, against z - 2 l_tip / 3: the
        tip's offset as the hypothesis has it) and of h beyond each cone's own tip, unscaled,
        scaled by (1 + s^2) and with the tip term.
    tips : pandas.DataFrame
        Per slope: h beyond the tip (``h_plateau_kg_m``), its face and tip parts, both scalings.
    """
    tips = {s: s * width_cm / 2.0 for s in curves}
    plateau = {s: plateau_slope(c, tips[s]) for s, c in curves.items()}
    blunt = [s for s in curves if s <= tip_slope]
    # The face term C rho w^2 from the cones without a tip term, each scaled back by (1 + s^2).
    side = np.nanmean([plateau[s][0] * (1 + s * s) for s in blunt])
    side_err = np.sqrt(np.nansum([(plateau[s][1] * (1 + s * s)) ** 2 for s in blunt])) / max(
        len(blunt), 1
    )
    rows, raw, scaled, corrected, slopes = [], [], [], [], {"raw": [], "scaled": [], "tip": []}
    volume, volume_tip = [], []
    for s, c in sorted(curves.items()):
        z, y = c["z_cm"].to_numpy(), c["int_h_kg"].to_numpy()
        h, h_err = plateau[s]
        sharp = s > tip_slope
        tip = h - side / (1 + s * s) if sharp else 0.0
        tip_err = float(np.hypot(h_err, side_err / (1 + s * s))) if sharp else 0.0
        factor = tip_factor(s, side / (1 + s * s), tip)
        rows.append(
            {
                "slope": s,
                "tip_length_cm": tips[s],
                "h_plateau_kg_m": h,
                "h_plateau_err_kg_m": h_err,
                "h_side_kg_m": side / (1 + s * s),
                "h_tip_kg_m": tip,
                "h_tip_err_kg_m": tip_err,
                "h_scaled_1_plus_s2_kg_m": h * (1 + s * s),
                "h_scaled_with_tip_kg_m": h * factor,
            }
        )
        raw.append((z, y))
        scaled.append((z, y * (1 + s * s)))
        corrected.append((z, y * factor))
        # Beyond its tip a cone has displaced the volume of a cylinder 2 l_tip / 3 shorter.
        volume.append((z - 2.0 * tips[s] / 3.0, y * (1 + s * s)))
        volume_tip.append((z - 2.0 * tips[s] / 3.0, y * factor))
        slopes["raw"].append(h)
        slopes["scaled"].append(h * (1 + s * s))
        slopes["tip"].append(h * factor)
    # Inside a tip the curves differ for geometric reasons, so the integrals are compared beyond
    # the longest tip only: NaN when some curve ends before it (the h spreads still apply).
    lo, hi = _common_range(raw, max(tips.values()))
    # The same at equal displaced volume: h grows as w_eff^2, so the hypothesis makes int h dz of
    # every cone (1 + s^2) times a function of the volume below the surface, a cylinder's depth
    # z - 2 l_tip / 3 beyond the tip.
    v_lo, v_hi = _common_range(volume, max(t / 3.0 for t in tips.values()))

    def rel(values: list[float]) -> float:
        return float(np.nanstd(values) / np.nanmean(values))

    # The curves keep offsets from their tip regions; the slopes beyond l_tip (h itself) are
    # the cleaner test of the scaling, so both are reported.
    metrics = {
        "range_cm": [lo, hi],
        "spread_unscaled": spread(raw, lo, hi),
        "spread_1_plus_s2": spread(scaled, lo, hi),
        "spread_with_tip": spread(corrected, lo, hi),
        "volume_range_cm": [v_lo, v_hi],
        "spread_1_plus_s2_volume": spread(volume, v_lo, v_hi),
        "spread_with_tip_volume": spread(volume_tip, v_lo, v_hi),
        "h_spread_unscaled": rel(slopes["raw"]),
        "h_spread_1_plus_s2": rel(slopes["scaled"]),
        "h_spread_with_tip": rel(slopes["tip"]),
    }
    return metrics, pd.DataFrame(rows)


def scaled_spread(curves: dict[float, pd.DataFrame], scale: dict[float, float], lo: float) -> dict:
    """Spread of int h dz before and after dividing each curve by its ``scale``.

    Parameters
    ----------
    curves
        Drag tables (``z_cm``, ``int_h_kg``) by a key (a width, a target).
    scale
        The divisor of each curve under the same key (w^2, rho_g).
    lo
        Depth (cm) from which the curves are compared; depths where their mean is not resolved
        from zero by their bands (``int_h_std_kg``, if given) are left out (``spread``).

    Returns
    -------
    dict
        ``range_cm`` compared, ``spread_unscaled`` and ``spread_scaled`` (mean std / mean).
    """
    raw = [(c["z_cm"].to_numpy(), c["int_h_kg"].to_numpy()) for c in curves.values()]
    scaled = [(x, y / scale[k]) for (x, y), k in zip(raw, curves, strict=True)]
    errors = [
        c.get("int_h_std_kg", pd.Series(np.nan, index=c.index)).to_numpy() for c in curves.values()
    ]
    scaled_errors = [e / scale[k] for e, k in zip(errors, curves, strict=True)]
    low, high = _common_range(raw, lo)
    return {
        "range_cm": [low, high],
        "spread_unscaled": spread(raw, low, high, errors=errors),
        "spread_scaled": spread(scaled, low, high, errors=scaled_errors),
    }


def stop_scaling(events: pd.DataFrame, density: dict[str, float], plateau_energy: float) -> dict:
    """rho_g z_stop (against log K_i), and rho_g^(1/2) t_stop (the reference's scaling) and
    rho_g t_stop (eq. 4's plateau when f - m g and h both scale with rho_g) above the plateau
    energy."""
    z_curves, z_scaled, t_raw, t_scaled, t_rho = [], [], [], [], []
    for target, rows in events.groupby("target"):
        rows = rows.sort_values("K_i_J")
        log_k = np.log(rows["K_i_J"].to_numpy())
        z_curves.append((log_k, rows["z_stop_cm"].to_numpy()))
        z_scaled.append((log_k, rows["z_stop_cm"].to_numpy() * density[target]))
        high = rows[rows["K_i_J"] > plateau_energy]["t_stop_s"].to_numpy()
        t_raw.append(np.mean(high))
        t_scaled.append(np.mean(high) * np.sqrt(density[target]))
        t_rho.append(np.mean(high) * density[target])
    lo, hi = _common_range(z_curves, -np.inf)

    def rel(values: list[float]) -> float:
        return float(np.std(values) / np.mean(values))

    return {
        "z_stop": {
            "spread_unscaled": spread(z_curves, lo, hi),
            "spread_rho": spread(z_scaled, lo, hi),
        },
        "t_stop_plateau": {
            "spread_unscaled": rel(t_raw),
            "spread_rho_half": rel(t_scaled),
            "spread_rho": rel(t_rho),
        },
    }


def repeat_stops(events: pd.DataFrame) -> dict:
    """Mean and standard deviation of t_stop (s) over the runs of the repeatability series."""
    repeats = events[events["series"].str.split("+").apply(lambda s: "repeatability" in s)]
    t_stop = repeats["t_stop_s"]
    return {
        "runs": len(repeats),
        "t_stop_mean_s": float(t_stop.mean()) if len(repeats) else float("nan"),
        "t_stop_std_s": float(t_stop.std()) if len(repeats) > 1 else float("nan"),
    }


#: |pull| up to this is consistent with the hypothesis; above REJECT_SIGMA it is rejected.
CONSISTENT_SIGMA, REJECT_SIGMA = 2.0, 3.0


def power_exponent(x: np.ndarray, h: np.ndarray, h_err: np.ndarray) -> tuple[float, float]:
    """Exponent p of h = A x^p: a straight line through ln h against ln x weighted by h's
    relative errors, and the standard error of its slope from those errors alone (exact with two
    points, whose line has no residual). NaN for fewer than two distinct x, an error NaN with any
    h error missing (the fit is then unweighted)."""
    x, h, h_err = (np.asarray(v, dtype=float) for v in (x, h, h_err))
    keep = np.isfinite(h) & (h > 0.0) & (x > 0.0)
    x, h, h_err = x[keep], h[keep], h_err[keep]
    if np.unique(x).size < 2:
        return float("nan"), float("nan")
    log_x, log_h = np.log(x), np.log(h)
    rel = h_err / h
    weighted = bool(np.all(np.isfinite(rel) & (rel > 0.0)))
    weight = rel**-2.0 if weighted else np.ones_like(rel)
    centred = log_x - np.sum(weight * log_x) / np.sum(weight)
    slope = float(np.sum(weight * centred * log_h) / np.sum(weight * centred**2))
    err = float(np.sqrt(1.0 / np.sum(weight * centred**2))) if weighted else float("nan")
    return slope, err


def shape_exponent(slopes: np.ndarray, h: np.ndarray, h_err: np.ndarray) -> tuple[float, float]:
    """Exponent q of h = A / (1 + s^q) over cones without a tip term, by weighted least squares,
    and its standard error from h's errors. Only slopes other than 0 and 1 tell q (1 + s^q is 1
    and 2 there whatever q): NaN without one, or without h errors."""
    from scipy.optimize import curve_fit

    s, h, h_err = (np.asarray(v, dtype=float) for v in (slopes, h, h_err))
    keep = np.isfinite(h) & np.isfinite(h_err) & (h_err > 0.0)
    s, h, h_err = s[keep], h[keep], h_err[keep]
    telling = (s > 0.0) & ~np.isclose(s, 1.0)
    if not telling.any() or s.size < 3:
        return float("nan"), float("nan")

    def law(slope: np.ndarray, amplitude: float, q: float) -> np.ndarray:
        return amplitude / (1.0 + slope**q)

    start = (float(h[np.argmin(s)]) * (1.0 + float(s.min()) ** 2), 2.0)
    try:
        (_, q), cov = curve_fit(
            law, s, h, p0=start, sigma=h_err, absolute_sigma=True, bounds=([0, 0.05], [np.inf, 8.0])
        )
    except RuntimeError:
        return float("nan"), float("nan")
    return float(q), float(np.sqrt(cov[1, 1]))


def exponent_test(value: float, err: float, hypothesis: float) -> dict:
    """A recovered exponent against the hypothesis: its pull and the verdict (``consistent``
    within CONSISTENT_SIGMA, ``rejected`` beyond REJECT_SIGMA, ``tension`` between,
    ``undetermined`` without an error)."""
    pull = (value - hypothesis) / err if np.isfinite(err) and err > 0.0 else float("nan")
    if not np.isfinite(pull):
        verdict = "undetermined"
    elif abs(pull) <= CONSISTENT_SIGMA:
        verdict = "consistent"
    elif abs(pull) > REJECT_SIGMA:
        verdict = "rejected"
    else:
        verdict = "tension"
    return {"hypothesis": hypothesis, "value": value, "err": err, "pull": pull, "verdict": verdict}
