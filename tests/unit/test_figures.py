"""Figure behaviour on small hand-made tables: where insets go, how a pinned fit is drawn, the
tip-term inset."""

from __future__ import annotations

import matplotlib
import numpy as np
import pandas as pd

from granular_impact.manuscript.figures import fig4_shape_stops, fig6_shape_drag
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    clear_inset,
    data_points,
    figure,
    inset_footprint,
    scaled_with_inset,
)

matplotlib.use("Agg")


def _inset_box(ax, inset) -> tuple[float, ...]:
    """The inset's box with its labels (axes fractions of ``ax``), as ``clear_inset`` placed it."""
    x0, y0, width, height = inset.get_axes_locator()._bounds
    return inset_footprint(x0, y0, width, height)


def _points_under(points: np.ndarray, box: tuple[float, ...]) -> int:
    left, bottom, right, top = box
    x, y = points[:, 0], points[:, 1]
    return int(((x >= left) & (x <= right) & (y >= bottom) & (y <= top)).sum())


def _curve(z_max: float, slope: float) -> pd.DataFrame:
    z = np.linspace(0.0, z_max, 200)
    return pd.DataFrame(
        {"z_cm": z, "int_h_kg": slope * z, "int_h_band_kg": 0.05 * slope * z * (1 + z)}
    )


def test_scaled_inset_covers_no_curve_or_band() -> None:
    series = [
        ("a", "tab:red", _curve(15.0, 0.002), 1.0),
        ("b", "tab:blue", _curve(8.0, 0.003), 1.0),
    ]
    fig = scaled_with_inset(series, "y", "title")
    ax, inset = fig.axes[0], fig.axes[0].child_axes[0]
    assert _points_under(data_points(ax), _inset_box(ax, inset)) == 0


def test_inset_widens_the_axis_when_no_corner_is_clear() -> None:
    fig, axes = figure(COLUMN_IN, 2.5)
    ax = axes[0, 0]
    x = np.linspace(0, 1, 50)
    for level in np.linspace(0, 1, 11):  # horizontal lines fill every corner
        ax.plot(x, np.full_like(x, level), color="black")
    inset = clear_inset(ax, 0.3, 0.3, ["upper right"])
    assert _points_under(data_points(ax), _inset_box(ax, inset)) == 0
    assert ax.get_ylim()[1] > 1.05


def _fits(at_bound: bool) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "group": ["sand_s0_w3.8"],
            "eq4_b_kg_m": [3.0],
            "eq4_f_N": [2.0],
            "eq4_at_bound": [at_bound],
        }
    )


def test_pinned_fit_is_dashed_gray_and_says_so() -> None:
    k = np.geomspace(0.05, 2.0, 20)
    for at_bound, style, flagged in ((True, "--", True), (False, "-", False)):
        fig, axes = figure(COLUMN_IN, 2.0)
        y, pinned = fig4_shape_stops.fit_curve(_fits(at_bound), "sand_s0_w3.8", "eq4", k, 0.1, 9.81)
        fig4_shape_stops.draw_fit(axes[0, 0], k, y, pinned, "eq. (4)", "tab:blue")
        line = axes[0, 0].get_lines()[0]
        assert pinned is at_bound and line.get_linestyle() == style
        assert ("at bound" in line.get_label()) is flagged
        assert np.isfinite(line.get_ydata()).all()


def test_tip_inset_draws_recovered_with_error_bars_beside_true() -> None:
    tips = pd.DataFrame(
        {
            "slope": [0.0, 1.0, 1.4, 1.7, 2.1],
            "h_side_kg_m": [2.5, 1.2, 0.8, 0.6, 0.45],
            "h_tip_kg_m": [0.0, 0.0, 0.10, 0.12, 0.16],
            "h_tip_err_kg_m": [0.0, 0.0, 0.02, 0.03, 0.04],
            "h_tip_true_kg_m": [0.0, 0.0, 0.11, 0.12, 0.13],
        }
    )
    fig, axes = figure(COLUMN_IN, 2.5)
    ax = axes[0, 0]
    for s in (0.0, 2.1):
        ax.plot(*_curve(6.0, 0.01 / (1 + s))[["z_cm", "int_h_kg"]].to_numpy().T)
    inset = fig6_shape_drag.draw_tip_inset(ax, tips)
    assert _points_under(data_points(ax), _inset_box(ax, inset)) == 0
    recovered = [c for c in inset.containers if c.get_label() == "recovered"][0]
    assert np.allclose(recovered.lines[0].get_ydata(), [0.10, 0.12, 0.16])
    bars = recovered.lines[2][0].get_segments()
    assert np.allclose([seg[1, 1] - seg[0, 1] for seg in bars], [0.04, 0.06, 0.08])
    true = [line for line in inset.get_lines() if line.get_label() == "true"][0]
    assert np.allclose(true.get_ydata(), [0.11, 0.12, 0.13])
    # Without the new columns the recovered values are still drawn, without bars or truth.
    bare = fig6_shape_drag.draw_tip_inset(
        figure(COLUMN_IN, 2.5)[1][0, 0], tips.drop(columns=["h_tip_err_kg_m", "h_tip_true_kg_m"])
    )
    assert not [line for line in bare.get_lines() if line.get_label() == "true"]
