"""The reviewer's loop's arguments and table (``granular_impact.pipeline.review``); the loop
itself runs in ``tests/pipeline/test_review.py`` (full tier)."""

from __future__ import annotations

import pytest

from granular_impact.pipeline import review


def test_a_sweep_is_a_key_and_its_values() -> None:
    sweep = review.Sweep.parse("smoothing.width_fraction=0.02, 0.03")
    assert sweep == review.Sweep("smoothing.width_fraction", ("0.02", "0.03"))
    for bad in ("smoothing.width_fraction", "=0.02", "smoothing.width_fraction=0.02,"):
        with pytest.raises(ValueError, match="expected KEY=VALUE"):
            review.Sweep.parse(bad)


def test_the_table_puts_the_knob_beside_the_metrics_it_moves() -> None:
    base = {"moved_pct": 6.839, "still_mm": 1.0}
    rows = [
        review.Row(
            "review-1", "0.02", {"moved_pct": 6.721, "still_mm": 1.0}, ("paper/figures/fig7.pdf",)
        ),
        review.Row("review-2", "0.03", {"moved_pct": 6.9, "still_mm": 1.0}, ()),
    ]
    lines = review.table("smoothing.width_fraction", base, rows).splitlines()
    assert [line.split() for line in lines] == [
        ["experiment", "baseline", "review-1", "review-2"],
        ["smoothing.width_fraction", "(committed)", "0.02", "0.03"],
        ["moved_pct", "6.839", "6.721", "6.9"],
        ["figures", "changed", "-", "fig7", "none"],
    ]


@pytest.mark.parametrize(
    "argv",
    [
        ["width=0.02,"],
        ["smoothing.width_fraction=0.02", "--jobs", "0"],
        ["smoothing.width_fraction=0.02", "--name", "../x"],
    ],
)
def test_bad_arguments_are_one_line_and_status_2(argv, capsys: pytest.CaptureFixture) -> None:
    assert review.main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("review: ")
