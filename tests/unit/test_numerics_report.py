"""The numerics report's wall times (read from the committed benchmark file) and its CSV tables."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.checks import chain_accuracy, numerics_report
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
            wp, {"full_model": "full"}, {"full_model": "error"}, default, path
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
    assert calls[0].legends[0].get_texts()[0].get_text() == "sand, s = 0, w = 3.8 cm"
    assert type(calls[0].legends[0].legend_handles[0]).__name__ == "Line2D"


def _figures(monkeypatch: pytest.MonkeyPatch) -> list:
    """The figures the report would write, kept instead of written."""
    figures: list = []
    monkeypatch.setattr(numerics_report, "write_pdf", lambda fig, *a: figures.append(fig))
    return figures


def _timed_table(timed: int) -> dict[str, pd.DataFrame]:
    table = _table([100, 200, 300, 400])
    wall = [1.0, 2.0, 3.0, 4.0][:timed] + [np.nan] * (4 - timed)
    return {"full_model": table.assign(wall_ms=wall)}


def test_wall_time_figure_carries_no_provenance_title(monkeypatch: pytest.MonkeyPatch) -> None:
    """A journal figure has no suptitle: the machine and date are the caption's and the file's."""
    figures = _figures(monkeypatch)
    default = Setting("RK45", 1e-5, 1e-9)
    numerics_report.plot_work_precision_time(
        _timed_table(4), {"full_model": "full"}, {"full_model": "error"}, default, Path("x.pdf")
    )
    assert figures[0]._suptitle is None
    assert len(figures[0].axes) == 1  # one panel per problem, no other (e.g. a video's)
    legend = [t.get_text() for t in figures[0].legends[0].get_texts()]
    assert legend == ["RK45", "Pareto front", "default (RK45, rtol $10^{-5}$)"]


def test_a_barely_timed_problem_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    """One timed setting of four is a panel of one point: the benchmark timed other
    computations, and the message says how to measure these."""
    _figures(monkeypatch)
    with pytest.raises(ValueError, match="times 1 of the 4 settings of full_model.*timings.py"):
        numerics_report.plot_work_precision_time(
            _timed_table(1), {"full_model": "f"}, {"full_model": "e"}, Setting("RK45", 1e-4, 1e-8),
            Path("x.pdf"),
        )  # fmt: skip


@pytest.mark.parametrize(
    ("value", "label"),
    [(1e-6, "$10^{-6}$"), (2e-6, "$2\\times10^{-6}$"), (1e-4, "$10^{-4}$"), (0.05, "0.05"),
     (1.0, "1"), (3000.0, "3000"), (1e5, "$10^{5}$")],
)  # fmt: skip
def test_log_tick_labels_are_plain_or_powers_of_ten(value: float, label: str) -> None:
    assert numerics_report.log_tick_label(value) == label


@pytest.mark.parametrize(
    ("low", "high", "minors"),
    [(1e-11, 1e-4, ()), (0.09, 0.6, (2, 3, 5)), (0.25, 0.55, (2, 3, 5)), (8.8, 22.0, (2, 3, 5)),
     (6.0, 16.0, tuple(range(2, 10))), (0.21, 0.29, tuple(range(2, 10)))],
)  # fmt: skip
def test_a_log_axis_labels_enough_minor_ticks(low: float, high: float, minors: tuple) -> None:
    """Two decades in range: their labels suffice; else the 2, 3, 5 between if they make two
    labels, else all minors, so that no axis carries a single label."""
    assert numerics_report.labelled_minors(low, high) == minors


def _tick_labels(axis) -> list[str]:
    """The labels of the ticks an axis draws within its limits, majors and minors."""
    low, high = sorted(axis.get_view_interval())
    labels = []
    for locator, formatter in ((axis.get_major_locator(), axis.get_major_formatter()),
                               (axis.get_minor_locator(), axis.get_minor_formatter())):  # fmt: skip
        ticks = [t for t in locator() if low <= t <= high]
        formatter.set_locs(ticks)
        labels += [formatter(t, i) for i, t in enumerate(ticks)]
    return [label for label in labels if label]


def test_work_precision_labels_every_decade_without_e_notation(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Errors from 1e-11 to 1e-4: each decade labelled, as $10^{-n}$, never "1e-06"."""
    figures = _figures(monkeypatch)
    table = _table([60, 100, 300, 1000, 3000, 10000, 20000, 30000])
    table["error"] = [10.0 ** -(4 + i) for i in range(8)]
    numerics_report.plot_work_precision(
        {"a": table}, {"a": "a"}, {"a": "e"}, Setting("RK45", 1e-5, 1e-9), Path("x.pdf")
    )
    ax = figures[0].axes[0]
    assert _tick_labels(ax.yaxis) == [f"$10^{{{-n}}}$" for n in range(11, 3, -1)]
    assert _tick_labels(ax.xaxis) == ["100", "1000", "10000"]


def test_chain_axes_carry_no_offset_and_legends_their_bars(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Many runs per group on a linear axis: integer ticks without an offset (a "+1e5" at the
    axis' end); the legend is the figure's, its glyphs with the quartile bars the points have."""
    figures = _figures(monkeypatch)
    errors = {column: 0.1 for column in numerics_report.CHAIN_ERRORS}
    runs = pd.DataFrame(
        [{"group": "sand_s0_w3.8", "runs": 100000 + n, "draw": d, **errors | {
            "int_h_max_rel_error": 0.1 + 0.01 * d}} for n in range(10) for d in range(3)]
    )  # fmt: skip
    numerics_report.plot_against(runs, "runs", "runs", Path("x.pdf"))
    fig = figures[0]
    fig.canvas.draw()
    for ax in fig.axes:
        assert ax.xaxis.get_offset_text().get_text() == ""
        assert ax.yaxis.get_offset_text().get_text() == ""
    (legend,) = fig.legends
    assert [t.get_text() for t in legend.get_texts()] == ["sand, s = 0, w = 3.8 cm"]
    assert len(fig.axes[0].containers) == 1
    assert type(legend.legend_handles[0]).__name__ == "LineCollection"  # the bar glyph


def test_a_smallest_error_at_the_end_of_the_scan_is_flagged(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """Errors that fall up to the widest window scanned have no bracketed minimum: the report
    says so, and the panel's title calls it the scan's edge; one inside is an optimum."""
    figures = _figures(monkeypatch)
    widths = [0.01, 0.02, 0.05, 0.1]
    sweep = pd.DataFrame(
        [{"group": "sand_s0_w3.8", "width_fraction": w, "int_h_max_rel_error": 1 - w,
          "t_stop_rms_frames": 1 + w, "a_rms_rel_error": (w - 0.05) ** 2} for w in widths]
    )  # fmt: skip
    optima = {column: chain_accuracy.optimum(sweep, column) for column in sweep.columns[2:]}
    rates, runs = (sweep.rename(columns={"width_fraction": x}) for x in ("frame_rate_hz", "runs"))
    default = Setting("RK45", 1e-5, 1e-9)
    metrics = numerics_report.summary_metrics({}, default, sweep, optima, rates, runs)
    assert metrics["chain"]["optimum_at_scan_edge"] == {
        "int_h_max_rel_error": True,
        "t_stop_rms_frames": True,
        "a_rms_rel_error": False,
    }
    numerics_report.plot_width_sweep(sweep, optima, Path("x.pdf"))
    assert [ax.get_title() for ax in figures[0].axes] == [
        "smallest at scan's edge, 10 %",
        "smallest at scan's edge, 1 %",
        "minimum at 5 %",
    ]
    assert figures[0]._suptitle is None
