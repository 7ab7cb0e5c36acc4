"""Stiff and extreme cases of the whole chain: each ends in a finite, scored result or a refusal.

Every case returns a ``CaseResult``: what was done, how it ended (the trajectory's outcome, a
finite analysis result, or ``refused`` with the exception's message) and the error against a
closed form, a tight reference or the virtual experiment's truth. Runs with the project's
default integrator and analysis settings unless the case is about a setting.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.collapse import t_stop_law, z_stop_law
from granular_impact.analysis.config import DragConfig
from granular_impact.analysis.drag import DragError, group_drag, integral_of_drag
from granular_impact.analysis.kinematics import KinematicsError, kinematics
from granular_impact.analysis.tracking import TrackingError, track_video
from granular_impact.checks.config import CheckParams
from granular_impact.checks.validation import drag_errors, read_input
from granular_impact.checks.work_precision import (
    NO_FLOOR,
    closed_form_inputs,
    constant_profile,
    spring_profile,
    spring_stop,
    stop_error,
)
from granular_impact.experiment.forces import (
    DepthProfile,
    Floor,
    PhysicsError,
    Trajectory,
    integrate,
)
from granular_impact.experiment.synthesis import (
    DEPTH_STEP_M,
    container_floor,
    force_law,
    model_table,
)
from granular_impact.geometry import Intruder
from granular_impact.io import photron
from granular_impact.io.outputs import atomic_path, write_csv, write_metrics, write_text
from granular_impact.io.runs import read_runs

#: Significant digits of the errors in the report and table: last-bit differences between
#: machines in long integrations must not change the files.
REPORT_DIGITS = 6
#: Refusals a case may end in: each names what is wrong.
REFUSALS = (PhysicsError, KinematicsError, DragError, TrackingError)


@dataclass(frozen=True)
class CaseResult:
    """How one case ended."""

    case: str
    setup: str
    outcome: str  # 'stopped' | 'floor' | 'moving' | 'finite' | 'refused'
    error: float  # NaN for a refusal
    error_label: str
    message: str = ""  # the refusal's message


@dataclass(frozen=True)
class Context:
    """What the cases read: params and the stage inputs, a scratch folder for edited copies."""

    params: CheckParams
    raw_dir: Path
    tracks_dir: Path
    truth_dir: Path
    work_dir: Path

    @property
    def run_id(self) -> str:
        """The recorded run the video and track cases start from."""
        return self.params.numerics_runs()[0]


def _integrate(
    ctx: Context, profile: DepthProfile, v_i: float, floor: Floor, t_end: float = 1.0
) -> Trajectory:
    """One drop with the project's integrator settings (section ``physics``)."""
    ph, m, g = ctx.params.physics, ctx.params.intruder.mass_kg, ctx.params.constants.g_m_s2
    return integrate(profile, m, g, v_i, t_end, floor, ph.rtol, ph.atol_m, ph.integrator)


def case_floor(ctx: Context) -> CaseResult:
    """A weak bed: the intruder reaches the stiff container floor at 5 m/s."""
    m, g, b, _, _ = closed_form_inputs(ctx.params)
    floor = container_floor(ctx.params)
    profile = constant_profile(0.01, 0.5 * m * g)
    traj = _integrate(ctx, profile, 5.0, floor)
    ref = integrate(profile, m, g, 5.0, 1.0, floor, 1e-11, 1e-15, method="Radau")
    overlap, ref_overlap = traj.z_stop - floor.depth_m, ref.z_stop - floor.depth_m
    return CaseResult(
        "floor contact",
        f"f = mg/2, h = 0.01 kg/m, v_i = 5 m/s, floor k = {floor.stiffness_n_m:.0e} N/m",
        traj.outcome,
        abs(overlap / ref_overlap - 1.0),
        "rel. floor overlap vs Radau 1e-11",
    )


def _spring_case(ctx: Context, name: str, h: float, k: float, v_i: float) -> CaseResult:
    m, g, *_ = closed_form_inputs(ctx.params)
    z_exact, t_exact = spring_stop(m, g, h, k, v_i)
    traj = _integrate(ctx, spring_profile(h, k, depth_m=max(2.0 * z_exact, 0.05)), v_i, NO_FLOOR)
    return CaseResult(
        name,
        f"f = k z, k = {k:.3g} N/m, h = {h:.3g} kg/m, v_i = {v_i:g} m/s",
        traj.outcome,
        stop_error(traj, z_exact, t_exact),
        "rel. z_stop, t_stop vs closed form",
    )


def case_large_k(ctx: Context) -> CaseResult:
    """k ten thousand times the sand's: a stop within a millimetre."""
    _, _, h, k, v_i = closed_form_inputs(ctx.params)
    return _spring_case(ctx, "very large k", h, 1e4 * k, v_i)


def case_small_energy(ctx: Context) -> CaseResult:
    """K_i = 5e-8 J: the drop barely moves before the bed holds it."""
    _, _, h, k, _ = closed_form_inputs(ctx.params)
    return _spring_case(ctx, "K_i near 0", h, k, 1e-3)


def case_fast(ctx: Context) -> CaseResult:
    """Impact at 20 m/s (a 20 m drop): three times the fastest of the campaign."""
    _, _, h, k, _ = closed_form_inputs(ctx.params)
    return _spring_case(ctx, "impact at 20 m/s", h, k, 20.0)


def case_large_h(ctx: Context) -> CaseResult:
    """Constant h 4000 times the sand's: the drag stops the intruder within microseconds."""
    m, g, b, _, v_i = closed_form_inputs(ctx.params)
    b, force, k_i = 4e3 * b, 5.0, 0.5 * m * v_i**2
    traj = _integrate(ctx, constant_profile(b, force), v_i, NO_FLOOR)
    z_exact, t_exact = z_stop_law(k_i, b, force, m, g), t_stop_law(k_i, b, force, m, g)
    return CaseResult(
        "very large h",
        f"f = {force:g} N, h = {b:.3g} kg/m, v_i = {v_i:.2f} m/s",
        traj.outcome,
        stop_error(traj, float(z_exact), float(t_exact)),
        "rel. z_stop, t_stop vs eq. 3, 4",
    )


def case_never_stops(ctx: Context) -> CaseResult:
    """f < m g in a deep container: the intruder sinks towards its terminal speed, never stops."""
    m, g, b, _, v_i = closed_form_inputs(ctx.params)
    force, t_end = 0.5 * m * g, 0.5
    traj = _integrate(ctx, constant_profile(b, force), v_i, NO_FLOOR, t_end=t_end)
    v_end = float(traj.state(np.array([t_end]))[1][0])
    # m v' = (m g - F) - b v^2 from v_i > v_t: v = v_t coth(b v_t t / m + arcoth(v_i / v_t))
    v_t = np.sqrt((m * g - force) / b)
    v_exact = v_t / np.tanh(b * v_t * t_end / m + np.arctanh(v_t / v_i))
    return CaseResult(
        "f < m g",
        f"f = mg/2, h = {b:.3g} kg/m, v_i = {v_i:.2f} m/s, no floor, {t_end:g} s",
        traj.outcome,
        abs(v_end / v_exact - 1.0),
        f"rel. v({t_end:g} s) vs closed form",
    )


def _exact_kinematics(traj: Trajectory, rate_hz: float) -> pd.DataFrame:
    """A run's kinematics table sampled from the integrated trajectory itself (no camera)."""
    t = np.arange(int(np.ceil(traj.t_stop * rate_hz)) + 1) / rate_hz
    z, v, a = traj.state(t)
    return pd.DataFrame({"t_s": t, "z_cm": z * 100.0, "v_m_s": v, "a_m_s2": a})


def _slope_case(ctx: Context, slope: float, heights_m: tuple[float, float]) -> CaseResult:
    """Two drops of the mean model through the pair analysis, against the true int h dz."""
    p = ctx.params
    m, g = p.intruder.mass_kg, p.constants.g_m_s2
    law = force_law(p, Intruder(slope, 3.8, m), "sand")
    profile = DepthProfile.tabulate(law, p.physics.container_depth_cm / 100.0 + 0.01, DEPTH_STEP_M)
    trajs = [_integrate(ctx, profile, np.sqrt(2 * g * h), container_floor(p)) for h in heights_m]
    tables = [_exact_kinematics(t, p.camera.frame_rate_hz) for t in trajs]
    events = pd.DataFrame(
        {
            "K_i_J": [0.5 * m * t.v_impact**2 for t in trajs],
            "t_stop_s": [t.t_stop for t in trajs],
            "z_stop_cm": [t.z_stop * 100.0 for t in trajs],
        }
    )
    table, _ = group_drag(tables, events, m, p.drag)
    model = model_table(law, p.physics.container_depth_cm)
    error = drag_errors(table, model, 0.5)["max_rel_error"]
    return CaseResult(
        f"s = {slope:g}",
        f"w = 3.8 cm in sand, drops from {heights_m[0] * 100:g} and {heights_m[1] * 100:g} cm, "
        f"exact v(z) to pair analysis",
        " / ".join(t.outcome for t in trajs),
        error,
        "max rel. int h dz (z > 0.5 cm)",
    )


def case_flat(ctx: Context) -> CaseResult:
    """s = 0: the full drag from the first contact (h jumps at z = 0)."""
    return _slope_case(ctx, 0.0, (0.4, 2.0))


def case_needle(ctx: Context) -> CaseResult:
    """s = 10: a 19 cm tip, drag growing like z^2 over the whole bed."""
    return _slope_case(ctx, 10.0, (0.1, 0.4))


def _refusal(ctx: Context, name: str, setup: str, action: Callable[[], object]) -> CaseResult:
    """Run ``action``, which must refuse; its message (folders cut) goes into the table."""
    try:
        action()
    except REFUSALS as err:
        message = str(err)
        for folder in (ctx.work_dir, ctx.tracks_dir, ctx.raw_dir):
            message = message.replace(f"{folder}/", "")
        return CaseResult(name, setup, "refused", float("nan"), "", message)
    raise AssertionError(f"{name}: expected a refusal, got a result")


def case_equal_energies(ctx: Context) -> CaseResult:
    """Two runs of equal K_i, with the ill-conditioned-pair guard switched off."""
    m = ctx.params.intruder.mass_kg
    energies = np.array([np.linspace(1.0, 0.2, 50)] * 2)
    config = dataclasses.replace(ctx.params.drag, min_relative_dk=0.0)
    return _refusal(
        ctx,
        "equal K_i",
        "two runs with K_i = 1 J, drag.min_relative_dk = 0",
        lambda: integral_of_drag(energies, np.array([1.0, 1.0]), m, config),
    )


def case_kp_zero(ctx: Context) -> CaseResult:
    """K_p decays to 0 (and below, through noise): ln K_p stops at the cutoff."""
    m = ctx.params.intruder.mass_kg
    config: DragConfig = ctx.params.drag
    b, phi = 20.0, 0.05  # kg/m; phi = m (f - m g) / 2b in J
    z = np.arange(400) * config.dz_cm / 100.0
    k_i = np.array([0.5, 2.0])
    decay = np.exp(-2.0 * b * z / m)
    rng = np.random.default_rng(0)
    energies = (k_i[:, None] + phi) * decay - phi + 1e-4 * rng.standard_normal((2, z.size))
    table, _ = integral_of_drag(energies, k_i, m, config)
    z_cut = -(m / (2.0 * b)) * np.log(config.kp_cutoff)
    exact = b * table["z_cm"].to_numpy() / 100.0
    interior = table["z_cm"].to_numpy() > 0.05
    rel = np.abs(table["int_h_kg"].to_numpy()[interior] / exact[interior] - 1.0)
    return CaseResult(
        "K_p reaching 0",
        f"h = {b:g} kg/m, K_p = exp(-2 h z / m) + 1e-4 J noise; cut at K_p = {config.kp_cutoff:g} "
        f"({z_cut * 100:.2f} cm), kept to {table['z_cm'].iloc[-1]:.2f} cm",
        "finite",
        float(np.max(rel)),
        "max rel. int h dz (z > 0.05 cm)",
    )


def _run_row(ctx: Context) -> pd.Series:
    # RunsError (read_input: ValueError), none of REFUSALS: a bad input is no case's result.
    runs = read_runs(ctx.raw_dir / "runs.csv", ("mass_kg", "slope", "cm_per_px", "video"))
    return runs.set_index("run").loc[ctx.run_id]


def _kinematics(ctx: Context, track: Path, **smoothing) -> tuple[pd.DataFrame, dict]:
    row = _run_row(ctx)
    config = dataclasses.replace(ctx.params.smoothing, **smoothing)
    # The exact contact: these cases probe the kinematics, not the calibration.
    contact = _true_stop(ctx).marker_row_at_impact_px * row.cm_per_px
    return kinematics(track, row.mass_kg, row.slope, config, ctx.params.constants.g_m_s2, contact)


def _true_stop(ctx: Context) -> pd.Series:
    columns = ("run", "t_stop_s", "marker_row_at_impact_px")
    truth = read_input(ctx.truth_dir / "runs.csv", columns, "true runs table")
    return truth.set_index("run").loc[ctx.run_id]


def case_wide_filter(ctx: Context) -> CaseResult:
    """A Gaussian window 1.5 times the record (params.yaml refuses this on load already)."""
    track = ctx.tracks_dir / f"{ctx.run_id}.csv"
    return _refusal(
        ctx,
        "filter wider than the record",
        f"{ctx.run_id}, smoothing.width_fraction = 1.5",
        lambda: _kinematics(ctx, track, width_fraction=1.5),
    )


def _gapped_track(ctx: Context, frames: int) -> Path:
    """The run's track with ``frames`` frames lost from 2 ms after impact."""
    track = read_input(
        ctx.tracks_dir / f"{ctx.run_id}.csv", ("t_s", "z_px", "z_cm", "quality"), "track"
    )
    first = int(np.searchsorted(track["t_s"].to_numpy(), 0.002))
    lost = slice(first, first + frames)
    track.loc[track.index[lost], "z_px"] = np.nan
    track.loc[track.index[lost], "z_cm"] = np.nan
    track.loc[track.index[lost], "quality"] = "lost"
    ctx.work_dir.mkdir(parents=True, exist_ok=True)
    path = ctx.work_dir / f"{ctx.run_id}_gap{frames}.csv"
    with atomic_path(path) as tmp:  # pandas' own float format, as the case was measured with
        track.to_csv(tmp, index=False)
    return path


def case_marker_lost(ctx: Context) -> CaseResult:
    """150 lost frames (5 ms) in the penetration, with the default max_gap_frames = 0."""
    path = _gapped_track(ctx, 150)
    return _refusal(
        ctx,
        "marker lost (default)",
        f"{ctx.run_id}: 150 frames lost 2 ms after impact",
        lambda: _kinematics(ctx, path),
    )


def case_marker_bridged(ctx: Context) -> CaseResult:
    """The same gap bridged (smoothing.max_gap_frames = 150): t_stop against the truth."""
    _, summary = _kinematics(ctx, _gapped_track(ctx, 150), max_gap_frames=150)
    truth = _true_stop(ctx)
    rate = ctx.params.camera.frame_rate_hz
    return CaseResult(
        "marker lost (bridged)",
        f"{ctx.run_id}: the same gap, smoothing.max_gap_frames = 150",
        "finite",
        abs(summary["t_stop_s"] - truth["t_stop_s"]) * rate,
        "|t_stop error| (frames)",
    )


def case_saturated(ctx: Context) -> CaseResult:
    """The video at 1.6 times the exposure: background and marker band clip at full scale."""
    gain = 1.6
    source = photron.Video(ctx.raw_dir / _run_row(ctx).video)
    header = source.header
    full = 2**header.color_bit - 1

    def chunks():
        for _, block in source.iter_chunks(512):
            yield np.minimum(np.round(block * gain), full).astype(block.dtype)

    ctx.work_dir.mkdir(parents=True, exist_ok=True)
    out = ctx.work_dir / f"{ctx.run_id}_saturated.cih"
    photron.write_video(
        out,
        chunks(),
        **photron.recording_of(header),
    )
    track = track_video(out, float(_run_row(ctx).cm_per_px), settings=ctx.params.tracking.method)
    truth = read_input(
        ctx.truth_dir / "runs" / f"{ctx.run_id}.csv", ("marker_row_px",), "true track"
    )
    ok = (track["quality"] == "ok").to_numpy()
    error = (track["z_px"] - truth["marker_row_px"]).to_numpy()[ok]
    return CaseResult(
        "saturated pixels",
        f"{ctx.run_id} at {gain:g} x exposure, clipped; {ok.mean():.0%} of frames tracked",
        "finite",
        float(np.sqrt(np.mean(error**2))),
        "RMS track error (px)",
    )


CASES: tuple[Callable[[Context], CaseResult], ...] = (
    case_floor,
    case_large_k,
    case_large_h,
    case_small_energy,
    case_fast,
    case_flat,
    case_needle,
    case_never_stops,
    case_equal_energies,
    case_kp_zero,
    case_wide_filter,
    case_marker_lost,
    case_marker_bridged,
    case_saturated,
)


def run_cases(ctx: Context) -> pd.DataFrame:
    """Every case, one row each, in table order."""
    return pd.DataFrame([dataclasses.asdict(case(ctx)) for case in CASES])


def _latex(text: str) -> str:
    """Plain text made safe for LaTeX."""
    table = {
        "\\": r"\textbackslash{}",
        "_": r"\_",
        "%": r"\%",
        "&": r"\&",
        "#": r"\#",
        "$": r"\$",
        "{": r"\{",
        "}": r"\}",
        "^": r"\^{}",
        "~": r"\~{}",
        "<": r"$<$",  # OT1 text fonts print < > | as other glyphs
        ">": r"$>$",
        "|": r"$|$",
    }
    return "".join(table.get(c, c) for c in text)


#: The symbols a case's set-up and error label write in plain text (after ``_latex``), and how
#: the table sets them: subscripts as math, not as underscores.
SYMBOLS = {
    r"\bv\\_i\b": r"$v_i$",
    r"\bK\\_i\b": r"$K_i$",
    r"\bK\\_p\b": r"$K_p$",
    r"\bz\\_stop\b": r"$z_{\mathrm{stop}}$",
    r"\bt\\_stop\b": r"$t_{\mathrm{stop}}$",
    r"\bint h dz\b": r"$\int h\,\mathrm{d}z$",
}
#: A number in e-notation (1e+07, 9.69e+05), set as a power of ten.
E_NOTATION = re.compile(r"\b(\d+(?:\.\d+)?)e([+-]?)0*(\d+)\b")


def _power_of_ten(match: re.Match) -> str:
    power = f"10^{{{'-' if match[2] == '-' else ''}{match[3]}}}"
    return f"${power}$" if match[1] == "1" else f"${match[1]}\\times {power}$"


def _typeset(text: str) -> str:
    """A case's plain set-up or error label as the table prints it: made safe for LaTeX, with
    its symbols and powers of ten set as math."""
    out = _latex(text)
    for pattern, symbol in SYMBOLS.items():
        out = re.sub(pattern, lambda _, symbol=symbol: symbol, out)
    return E_NOTATION.sub(_power_of_ten, out)


def _outcome(text: str) -> str:
    """A case's outcome; the outcomes of several runs that all agree, said once ("stopped
    (both)")."""
    parts = [p.strip() for p in text.split("/")]
    if len(parts) > 1 and len(set(parts)) == 1:
        return _latex(f"{parts[0]} ({'both' if len(parts) == 2 else 'all'})")
    return _latex(", ".join(parts))


def _number(x: float) -> str:
    """A measured error as LaTeX, two significant digits."""
    mantissa, exponent = f"{x:.1e}".split("e")
    power = int(exponent)
    return f"${mantissa}$" if power == 0 else f"${mantissa}\\times 10^{{{power}}}$"


def table_tex(cases: pd.DataFrame) -> str:
    """A booktabs tabular of the stability cases (for \\input into a table float)."""
    lines = [
        r"\begin{tabular}{@{}p{0.16\linewidth}p{0.34\linewidth}p{0.11\linewidth}p{0.30\linewidth}@{}}",
        r"\toprule",
        r"Case & Set-up & Outcome & Error, or the refusal \\",
        r"\midrule",
    ]
    for row in cases.itertuples():
        if row.outcome == "refused":
            result = r"\emph{" + _latex(row.message) + "}"
        else:
            result = f"{_number(row.error)} ({_typeset(row.error_label)})"
        cells = [_typeset(row.case), _typeset(row.setup), _outcome(row.outcome), result]
        lines.append(" & ".join(cells) + r" \\")
    lines += [r"\bottomrule", r"\end{tabular}"]
    return "\n".join(lines) + "\n"


def summary(cases: pd.DataFrame) -> dict:
    """The stage's report: each case's outcome and error, by case name."""
    return {
        row.case: {"outcome": row.outcome, "error": row.error, "error_label": row.error_label}
        for row in cases.itertuples()
    }


def write_report(cases: pd.DataFrame, tex_path: Path, report_path: Path, table_path: Path) -> None:
    """The cases as a LaTeX tabular, as the stage's JSON report and as a CSV table."""
    write_text(table_tex(cases), tex_path)
    write_metrics(summary(cases), report_path, significant_digits=REPORT_DIGITS)
    write_csv(cases, table_path, float_format=f"%.{REPORT_DIGITS}g")
