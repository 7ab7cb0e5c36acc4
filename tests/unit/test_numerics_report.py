"""The numerics report's wall times (read from the committed benchmark file) and its CSV tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.checks import numerics_report
from granular_impact.checks.work_precision import Setting
from tests.helpers import ROOT, load_params

TIMINGS = ROOT / "benchmarks" / "results" / "timings.json"


def _table(evaluations: list[int]) -> pd.DataFrame:
    n = len(evaluations)
    return pd.DataFrame(
        {
            "method": ["RK45"] * n,
            "rtol": [10.0 ** -(4 + i) for i in range(n)],
            "atol_m": [10.0 ** -(8 + i) for i in range(n)],
            "evaluations": evaluations,
            "error": [10.0 ** -(2 + i) for i in range(n)],
            "skipped": [False] * n,
            "pareto": [True] * n,
        }
    )


def _timings(rows: list[dict]) -> dict:
    return {
        "date_utc": "2025-01-01T00:00:00+00:00",
        "machine": {"cores": 2, "cpu": "test cpu"},
        "integrators": {"rows": rows},
        "trackers": {
            "rows": [
                {"method": "ours", "frames": 15, "wall_ms_per_frame": 3.0, "rms_px": 0.006},
                {"method": "plain read", "frames": 15, "wall_ms_per_frame": 0.3, "rms_px": None},
            ]
        },
    }


def test_a_setting_gets_only_the_time_of_the_same_computation() -> None:
    rows = [
        {"problem": "full_model", "campaign": "small", "method": "RK45", "rtol": 1e-4,
         "evaluations": 100, "wall_ms": 1.5},
        # same setting, other evaluations (params changed since the benchmark): no time
        {"problem": "full_model", "campaign": "small", "method": "RK45", "rtol": 1e-5,
         "evaluations": 999, "wall_ms": 2.5},
        # the other campaign's drops
        {"problem": "full_model", "campaign": "paper", "method": "RK45", "rtol": 1e-5,
         "evaluations": 200, "wall_ms": 9.0},
    ]  # fmt: skip
    timed = numerics_report.with_wall_times(
        _table([100, 200]), _timings(rows), "full_model", "small"
    )
    assert timed["wall_ms"].iloc[0] == 1.5
    assert np.isnan(timed["wall_ms"].iloc[1])
    other = numerics_report.with_wall_times(_table([100]), _timings(rows), "constant_f_h", "small")
    assert np.isnan(other["wall_ms"]).all()


def test_the_committed_timings_cover_the_grid_of_both_campaigns() -> None:
    timings = numerics_report.load_timings(TIMINGS)
    assert timings["date_utc"] and timings["machine"]["cpu"] and timings["machine"]["cores"]
    rows = pd.DataFrame(timings["integrators"]["rows"])
    num = load_params().numerics
    for key in ("constant_f_h", "linear_f_constant_h", "full_model"):
        measured = rows[rows["problem"] == key]
        assert set(measured["method"]) == set(num.methods), key
        assert (measured["wall_ms"] > 0).all(), key
    assert set(rows.loc[rows["problem"] == "full_model", "campaign"]) == {"paper", "small"}
    trackers = numerics_report.tracker_timings(timings).set_index("method")
    assert {"ours", "plain read", "OpenCV matchTemplate"} <= set(trackers.index)
    assert trackers.at["ours", "rms_px"] < trackers.at["OpenCV matchTemplate", "rms_px"]


def test_missing_keys_in_the_timings_file_are_refused(tmp_path: Path) -> None:
    path = tmp_path / "timings.json"
    path.write_text('{"machine": {}}')
    with pytest.raises(ValueError, match="benchmarks/timings.py --write"):
        numerics_report.load_timings(path)


def test_tables_and_wall_time_figure(tmp_path: Path) -> None:
    rows = [
        {"problem": "full_model", "campaign": "small", "method": "RK45", "rtol": 10.0 ** -(4 + i),
         "evaluations": e, "wall_ms": w}
        for i, (e, w) in enumerate([(100, 5.0), (200, 4.0), (300, 9.0)])
    ]  # fmt: skip
    timings = _timings(rows)
    wp = {"full_model": numerics_report.with_wall_times(_table([100, 200, 300]), timings,
                                                         "full_model", "small")}  # fmt: skip
    trackers = numerics_report.tracker_timings(timings)
    sweep = pd.DataFrame({"group": ["g"], "width_fraction": [0.025], "int_h_max_rel_error": [0.1]})
    tables = numerics_report.report_tables(wp, trackers, sweep, sweep, sweep)
    table = tables["work_precision.csv"]
    # 200 evaluations took 4 ms, less than the 100 of 5 ms: on the front in time, not the other
    assert table["pareto_wall_time"].tolist() == [False, True, True]
    assert table["pareto_evaluations"].all()
    numerics_report.write_tables(tables, tmp_path / "tables")
    assert sorted(p.name for p in (tmp_path / "tables").iterdir()) == sorted(tables)
    default = Setting("RK45", 1e-5, 1e-9)
    paths = [tmp_path / "a.pdf", tmp_path / "b.pdf"]
    for path in paths:
        numerics_report.plot_work_precision_time(
            wp, {"full_model": "full"}, {"full_model": "error"}, default, timings, path
        )
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_group_titles_read_as_words() -> None:
    assert numerics_report.group_title("sand_s2.1_w3.8") == "sand, s = 2.1, w = 3.8 cm"
    assert numerics_report.group_title("glass_sphere_s0_w2") == "glass_sphere, s = 0, w = 2 cm"


def test_one_value_per_point_is_drawn_without_error_bars(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A frame-rate sweep has one value per rate: no bars and no bar glyphs in the legend; a
    runs sweep (several random subsets per count) keeps its quartile bars."""
    calls = []
    monkeypatch.setattr(numerics_report, "write_pdf", lambda fig, *a: calls.append(fig))
    errors = {column: 0.1 for column in numerics_report.CHAIN_ERRORS}
    rates = pd.DataFrame([{"group": "sand_s0_w3.8", "frame_rate_hz": r, **errors} for r in (1, 2)])
    runs = pd.DataFrame(
        [{"group": "sand_s0_w3.8", "runs": n, "draw": d, **errors} for n in (2, 3) for d in (0, 1)]
    )
    numerics_report.plot_against(rates, "frame_rate_hz", "rate", tmp_path / "a.pdf")
    numerics_report.plot_against(runs, "runs", "runs", tmp_path / "b.pdf")
    assert [len(fig.axes[0].containers) for fig in calls] == [0, 1]
    assert calls[0].axes[0].get_legend().get_texts()[0].get_text() == "sand, s = 0, w = 3.8 cm"
