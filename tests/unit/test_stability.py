"""Stiff and extreme cases: each ends in a finite result within its stated error, or refuses
with a message naming what is wrong (never NaN, never a hang).

The cases are those of the numerics report (``granular_impact.checks.stability``); the video
and track cases read the repository's recorded run, the first of ``numerics.runs``, from ``data/``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.kinematics import KinematicsError
from granular_impact.checks import stability, work_precision
from granular_impact.experiment.forces import integrate
from granular_impact.experiment.synthesis import container_floor
from granular_impact.params import ParamsError
from tests.helpers import ROOT, campaign_params, load_params, write_params

DATA = ROOT / "data"


@pytest.fixture(scope="module")
def ctx(
    tmp_path_factory: pytest.TempPathFactory, request: pytest.FixtureRequest
) -> stability.Context:
    """The paper campaign's data when checked out; otherwise (a clean clone, CI) the small
    campaign (the session's recordings and tracks), so the video and track cases always run."""
    paper = load_params()
    work = tmp_path_factory.mktemp("stab")
    if (DATA / "tracks" / f"{paper.numerics_runs()[0]}.csv").exists():
        return stability.Context(paper, DATA / "raw", DATA / "tracks", DATA / "truth", work)
    small = request.getfixturevalue("small_campaign")
    params = load_params(write_params(work / "params.yaml", **campaign_params("small")))
    return stability.Context(params, small["raw"], small["tracks"], small["truth"], work)


#: case, expected outcome, largest error allowed: about 5x what the default integrator (rtol
#: 1e-8) and analysis achieve, in the comment (small campaign).
INTEGRATOR_CASES = [
    (stability.case_floor, "floor", 3e-6),  # 6.9e-7 (the 30 cm bed)
    (stability.case_large_k, "stopped", 1e-8),  # 2.0e-9
    (stability.case_large_h, "stopped", 4e-7),  # 8.0e-8
    (stability.case_small_energy, "stopped", 1e-8),  # 1.7e-9
    (stability.case_fast, "stopped", 1.5e-8),  # 3.5e-9
    (stability.case_never_stops, "moving", 1.5e-8),  # 3.0e-9
    (stability.case_flat, "stopped / stopped", 2.5e-4),  # 4.7e-5
    (stability.case_needle, "stopped / stopped", 0.02),  # 6.1e-3
    (stability.case_kp_zero, "finite", 4.5e-3),  # 8.9e-4
]


@pytest.mark.parametrize(("case", "outcome", "bound"), INTEGRATOR_CASES)
def test_finite_within_its_error(ctx, case, outcome: str, bound: float) -> None:
    result = case(ctx)
    print(f"\n{result.case}: {result.outcome}, {result.error:.2e} ({result.error_label})")
    assert result.outcome == outcome
    assert np.isfinite(result.error) and result.error <= bound


def test_floor_overlap_is_what_the_contact_allows(ctx) -> None:
    """At rest on the floor, the overlap is below the static compression m g / k x 2."""
    m, g = ctx.params.intruder.mass_kg, ctx.params.constants.g_m_s2
    floor = container_floor(ctx.params)
    traj = stability._integrate(ctx, work_precision.constant_profile(0.01, 0.5 * m * g), 5.0, floor)
    overlap = traj.z_stop - floor.depth_m
    # The impact at ~4 m/s compresses the floor by about v sqrt(m / k), far more than m g / k.
    assert 0.0 < overlap < 5.0 * np.sqrt(m / floor.stiffness_n_m)


def test_spring_closed_form_matches_quadrature_of_the_energy_equation() -> None:
    """The closed form the large-k, small-K_i and 20 m/s cases are scored against."""
    m, g, h, k = 0.101, 9.81, 2.4, 107.0
    z_stop, t_stop = work_precision.spring_stop(m, g, h, k, 3.0)
    traj = integrate(
        work_precision.spring_profile(h, k),
        m,
        g,
        3.0,
        1.0,
        work_precision.NO_FLOOR,
        1e-11,
        1e-15,
        "DOP853",
    )
    # DOP853 at rtol 1e-11: achieved 3.0e-13 and 4.9e-13.
    assert traj.z_stop == pytest.approx(z_stop, rel=2e-12)
    assert traj.t_stop == pytest.approx(t_stop, rel=2e-12)


def test_equal_energies_refused_even_without_the_guard(ctx) -> None:
    result = stability.case_equal_energies(ctx)
    assert result.outcome == "refused"
    assert "no usable pair" in result.message and "drag.min_relative_dk" in result.message


def test_filter_wider_than_the_record_refused(ctx, tmp_path: Path) -> None:
    result = stability.case_wide_filter(ctx)
    assert result.outcome == "refused"
    assert "smoothing.width_fraction" in result.message
    assert f"{ctx.run_id}.csv:" in result.message  # names the track file
    # params.yaml never lets it that far
    bad = write_params(tmp_path / "params.yaml", smoothing={"width_fraction": 1.5})
    with pytest.raises(ParamsError, match="smoothing.width_fraction"):
        load_params(bad)


def test_filter_hiding_the_stop_is_refused_not_reported_moving(ctx) -> None:
    """A window of 90 % of the record smears the stop into the record's end: refuse."""
    track = ctx.tracks_dir / f"{ctx.run_id}.csv"
    with pytest.raises(KinematicsError, match="stop cannot be located"):
        stability._kinematics(ctx, track, width_fraction=0.9)


def test_marker_lost_refused_then_bridged(ctx) -> None:
    refused = stability.case_marker_lost(ctx)
    assert refused.outcome == "refused"
    assert "150 frames without a position" in refused.message
    assert "smoothing.max_gap_frames" in refused.message
    bridged = stability.case_marker_bridged(ctx)
    # Achieved 1.86 frames on the small campaign (1.14 with the earlier cubic stop fit, which is
    # biased on exact tracks): t_stop is timed from the impact, whose contact row misses the
    # bed level's scatter, and the scene's fixed pattern bends the slow approach to rest.
    assert bridged.outcome == "finite" and bridged.error <= 3.0


def test_saturated_pixels_still_tracked(ctx) -> None:
    result = stability.case_saturated(ctx)
    assert result.outcome == "finite"
    tracked = float(result.setup.split("clipped; ")[1].split("%")[0])
    assert tracked >= 97.0, result.setup  # the rest: grains thrown up across the band (98 % kept)
    assert result.error < 0.03  # px; achieved 0.012 (small campaign), 0.007 (paper)


def test_table_has_every_case_and_escapes_latex() -> None:
    rows = pd.DataFrame(
        [
            stability.CaseResult("K_p 5%", "a_b", "finite", 1.5e-7, "rel. error"),
            stability.CaseResult("equal K_i", "x", "refused", float("nan"), "", "no pair & #1"),
        ]
    )
    tex = stability.table_tex(rows)
    assert tex.startswith(r"\begin{tabular}") and tex.rstrip().endswith(r"\end{tabular}")
    assert r"\toprule" in tex and r"\bottomrule" in tex
    assert r"$K_p$ 5\%" in tex and r"a\_b" in tex and r"no pair \& \#1" in tex
    assert r"$1.5\times 10^{-7}$" in tex
    assert "nan" not in tex.lower()
    assert len(stability.CASES) >= 12


def test_table_sets_symbols_and_powers_of_ten_as_math() -> None:
    """Subscripts and e-notation of a set-up are typeset, not printed as underscores and
    "1e+07"; a refusal's message (a file or setting name) is only escaped; agreeing outcomes
    of several runs are said once."""
    rows = pd.DataFrame(
        [
            stability.CaseResult(
                "K_i near 0",
                "v_i = 0.001 m/s, k = 9.69e+05 N/m, floor 1e+07",
                "stopped / stopped",
                2e-9,
                "rel. z_stop, t_stop",
            ),
            stability.CaseResult("lost", "x", "refused", float("nan"), "", "max_gap_frames = 40"),
        ]
    )
    tex = stability.table_tex(rows)
    assert r"$K_i$ near 0" in tex and r"$v_i$ = 0.001 m/s" in tex
    assert r"$9.69\times 10^{5}$ N/m" in tex and r"floor $10^{7}$" in tex
    assert r"$z_{\mathrm{stop}}$, $t_{\mathrm{stop}}$" in tex and "stopped (both)" in tex
    assert r"max\_gap\_frames = 40" in tex
