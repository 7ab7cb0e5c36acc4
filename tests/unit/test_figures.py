"""Figure behaviour on small hand-made tables: where insets go, how a pinned fit is drawn, the
tip-term inset, the fits of figure 8, and that a figure notebook's steps write the bytes of its
module's make()."""

from __future__ import annotations

import importlib
import inspect
import json
from pathlib import Path

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
from matplotlib.colors import to_rgb

from granular_impact.analysis.collapse import z_stop_law
from granular_impact.io.runs import group_label
from granular_impact.manuscript.figures import (
    fig6_shape_drag,
    fig8_density_stops,
    fig9_density_drag,
    stop_fits,
)
from granular_impact.manuscript.figures.style import (
    COLUMN_IN,
    clear_inset,
    data_points,
    figure,
    inset_footprint,
    scaled_with_inset,
)
from tests.helpers import ROOT

matplotlib.use("Agg")

#: The figure modules, by figure number.
MODULES = {
    1: "fig1_setup",
    2: "fig2_dynamics",
    3: "fig3_accelerometer",
    4: "fig4_shape_stops",
    5: "fig5_pairs",
    6: "fig6_shape_drag",
    7: "fig7_width",
    8: "fig8_density_stops",
    9: "fig9_density_drag",
}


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


def test_density_drag_shades_the_depths_past_the_shorter_curve() -> None:
    """Figure 9 shades from the end of the sand curve to the end of the couscous curve, named
    there, and shades nothing where both curves end at one depth."""
    density = {"couscous": 1.2, "sand": 2.1}
    curves = {"couscous": _curve(7.2, 0.08), "sand": _curve(5.7, 0.14)}
    ax = fig9_density_drag.draw(fig9_density_drag.Inputs(curves, density, 0.0)).axes[0]
    (span,) = [patch for patch in ax.patches if patch.get_gid() == "untested"]
    assert np.isclose(span.get_x(), 5.7) and np.isclose(span.get_x() + span.get_width(), 7.2)
    assert "couscous\nonly" in [text.get_text() for text in ax.texts]
    curves["sand"] = _curve(7.2, 0.14)
    ax = fig9_density_drag.draw(fig9_density_drag.Inputs(curves, density, 0.0)).axes[0]
    assert not [patch for patch in ax.patches if patch.get_gid() == "untested"]


def test_inset_shrinks_before_it_widens_the_axis() -> None:
    """Over a diagonal the upper left is free but narrow: allowed to shrink, the inset fits
    there and the y range stays; at full size only, the range widens."""
    for smallest, widened in ((0.6, False), (1.0, True)):
        fig, axes = figure(COLUMN_IN, 2.5)
        ax = axes[0, 0]
        diagonal = np.linspace(0.0, 1.0, 50)  # the check reads vertices: many of them
        ax.plot(diagonal, diagonal, color="black")
        limits = ax.get_ylim()
        inset = clear_inset(ax, 0.36, 0.36, ["upper left"], smallest=smallest)
        assert _points_under(data_points(ax), _inset_box(ax, inset)) == 0
        assert (ax.get_ylim() != limits) is widened
        assert (inset.get_axes_locator()._bounds[2] < 0.36) is not widened


def _fits(unconstrained: bool) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "group": ["sand_s0_w3.8"],
            "eq4_b_kg_m": [3.0],
            "eq4_f_N": [2.0],
            "eq4_at_bound": [False],
            "eq4_unconstrained": [unconstrained],
        }
    )


def test_unconstrained_fit_is_dashed_pale_and_says_so() -> None:
    k = np.geomspace(0.05, 2.0, 20)
    for unconstrained, style in ((True, "--"), (False, "-")):
        fig, axes = figure(COLUMN_IN, 2.0)
        y, loose = stop_fits.fit_curve(_fits(unconstrained), "sand_s0_w3.8", "eq4", k, 0.1, 9.81)
        stop_fits.draw_fit(axes[0, 0], k, y, loose, "eq. (4)", "tab:blue")
        line = axes[0, 0].get_lines()[0]
        assert loose is unconstrained and line.get_linestyle() == style
        assert ("unconstrained" in line.get_label()) is unconstrained
        # Paled towards white when unconstrained, darkened when not: never the colour itself.
        assert (min(line.get_color()) > min(to_rgb("tab:blue"))) is unconstrained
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
    limits = ax.get_ylim()
    inset = fig6_shape_drag.draw_tip_inset(ax, tips)
    assert _points_under(data_points(ax), _inset_box(ax, inset)) == 0
    assert ax.get_ylim() == limits  # the inset shrinks rather than widen the panel's range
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


@pytest.mark.parametrize("number", sorted(MODULES))
def test_figure_module_has_the_notebook_steps(number: int) -> None:
    """load, layout, draw and make, make taking load's arguments then the output and notebook:
    the parameters cell's values, in its order."""
    module = importlib.import_module(f"granular_impact.manuscript.figures.{MODULES[number]}")
    for name in ("Inputs", "load", "layout", "draw", "make"):
        assert hasattr(module, name), f"{module.__name__} has no {name}"
    loads = list(inspect.signature(module.load).parameters)
    assert list(inspect.signature(module.make).parameters) == [*loads, "output", "notebook"]
    assert len(_parameters(number)) == len(loads) + 2


def _cells(number: int) -> list[dict]:
    notebook = json.loads((ROOT / "notebooks" / f"figure_{number}.ipynb").read_text())
    return [c for c in notebook["cells"] if c["cell_type"] == "code"]


def _parameters(number: int) -> dict[str, object]:
    """The parameters cell's names and default values, in its order."""
    (cell,) = [c for c in _cells(number) if "parameters" in c["metadata"].get("tags", [])]
    values: dict[str, object] = {}
    exec("".join(cell["source"]), {}, values)
    return values


def _trajectory(t: np.ndarray, scale: float) -> pd.DataFrame:
    z = scale * 8.0 * (1.0 - np.exp(-np.clip(t, 0.0, None) / 0.02))
    v = np.gradient(z, t) / 100.0
    return pd.DataFrame({"t_s": t, "z_cm": z, "v_m_s": v, "a_m_s2": np.gradient(v, t)})


#: Fits of the density family: eq. 3 determined in both targets, eq. 4 in sand only.
DENSITY_FITS = pd.DataFrame(
    {
        "group": ["couscous_s0_w3.8", "sand_s0_w3.8"],
        "eq3_b_kg_m": [2.0, 4.0],
        "eq3_f_N": [1.5, 1.8],
        "eq3_rms_rel": [0.05, 0.04],
        "eq3_unconstrained": [False, False],
        "eq4_b_kg_m": [1000.0, 3.0],
        "eq4_f_N": [1.0, 2.0],
        "eq4_rms_rel": [0.06, 0.05],
        "eq4_unconstrained": [True, False],
    }
)


@pytest.fixture(scope="module")
def campaign(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A hand-made raw folder, kinematics and drag tables with the families params.yaml names:
    the shape family (sand, w = 3.8 cm), the width family (s = 1 in sand), the density family
    (s = 0, w = 3.8 cm in both targets), a repeatability series and an accelerometer run; and
    the density family's fits (``DENSITY_FITS``)."""
    root = tmp_path_factory.mktemp("figures")
    raw, kin, drag = root / "raw", root / "kinematics", root / "drag"
    collapse = root / "collapse"
    for folder in (raw / "accel", kin, drag, collapse):
        folder.mkdir(parents=True)
    density = {"sand": 2.1, "couscous": 1.2}
    intruders = [("sand", s, 3.8) for s in (0.0, 0.5, 1.0, 2.1)]
    intruders += [("sand", 1.0, w) for w in (2.2, 3.0)] + [("couscous", 0.0, 3.8)]
    rows = []
    for target, slope, width in intruders:
        for height in (10, 40, 90):
            rows.append((target, slope, width, height, 1, "campaign"))
    rows += [("sand", 1.0, 3.8, 40, k, "repeatability") for k in (2, 3, 4)]
    runs = pd.DataFrame(
        rows, columns=["target", "slope", "width_cm", "release_height_cm", "k", "series"]
    )
    runs.insert(0, "run", [f"{group_label(*r[:3])}_h{r[3]}_{r[4]}" for r in rows])
    runs.loc[runs["run"] == "sand_s1_w3.8_h40_1", "series"] = "campaign+repeatability"
    runs["mass_kg"] = 0.101
    runs["grain_density_g_cm3"] = runs["target"].map(density)
    runs["frame_rate_hz"] = 30000.0
    runs["accelerometer"] = ""
    runs.loc[runs["run"] == "sand_s1_w3.8_h40_2", "accelerometer"] = "accel/sand_s1_w3.8_h40_2.csv"
    runs.drop(columns="k").to_csv(raw / "runs.csv", index=False)
    generator = np.random.default_rng(0)
    spread = 1.0 + 0.02 * generator.standard_normal(len(runs))
    energy = 0.101 * 9.81 * runs["release_height_cm"] / 100.0
    pd.DataFrame(
        {
            "run": runs["run"],
            "t_impact_s": 1.0e-3,
            "K_i_J": energy * spread,
            "t_stop_s": 0.04 * spread / np.sqrt(runs["grain_density_g_cm3"]),
            "z_stop_cm": 4.0 * energy**0.3 * spread / runs["grain_density_g_cm3"],
            "stopped": True,
        }
    ).to_csv(kin / "summary.csv", index=False)
    for k, run in enumerate(runs.loc[runs["series"].str.contains("repeatability"), "run"]):
        t = np.arange(-60 - k, 3000) / 30000.0
        _trajectory(t, 1.0 + 0.02 * k).to_csv(kin / f"{run}.csv", index=False)
    t = np.arange(0.0, 0.1, 1.0 / 500.0)
    force = pd.DataFrame({"t_s": t, "specific_force_g": 3.0 * np.exp(-t / 0.02)})
    force.to_csv(raw / "accel" / "sand_s1_w3.8_h40_2.csv", index=False)
    for target, slope, width in intruders + [("sand", 1.0, 3.8)]:
        z = np.linspace(0.0, 6.0 + width, 120)
        scale = density[target] * width**2 / (1.0 + slope**2) / 1000.0
        curve = pd.DataFrame({"z_cm": z, "int_h_kg": scale * z, "int_h_band_kg": 0.1 * scale * z})
        curve.to_csv(drag / f"{group_label(target, slope, width)}.csv", index=False)
    DENSITY_FITS.to_csv(collapse / "fits.csv", index=False)
    return {
        "params_path": ROOT / "params.yaml",
        "raw_dir": raw,
        "kinematics_dir": kin,
        "drag_dir": drag,
        "collapse_dir": collapse,
    }


@pytest.mark.parametrize("number", [1, 2, 3, 7, 8, 9])
def test_notebook_steps_write_the_bytes_of_make(
    number: int, campaign: dict[str, Path], tmp_path: Path
) -> None:
    """The notebook's cells after its parameters cell, run on hand-made tables as Jupyter runs
    them, write the PDF that make() writes from the same arguments."""
    parameters = _parameters(number)
    values = {name: str(campaign.get(name, value)) for name, value in parameters.items()}
    module = importlib.import_module(f"granular_impact.manuscript.figures.{MODULES[number]}")
    module.make(*{**values, "output": str(tmp_path / "make.pdf")}.values())
    namespace = {**values, "output": str(tmp_path / "notebook.pdf")}
    cells = _cells(number)
    at = next(i for i, c in enumerate(cells) if "parameters" in c["metadata"].get("tags", []))
    # Not the cell before the parameters: it would move this process into notebooks/.
    for cell in cells[at + 1 :]:
        exec("".join(cell["source"]), namespace)
        # What Jupyter's inline backend does when a cell ends: draw the figures pyplot holds.
        for num in plt.get_fignums():
            plt.figure(num).canvas.draw()
    made, stepped = (tmp_path / "make.pdf").read_bytes(), (tmp_path / "notebook.pdf").read_bytes()
    assert made.startswith(b"%PDF") and made == stepped


def test_density_stops_draw_each_targets_fit_scaled_as_its_data(campaign: dict[str, Path]) -> None:
    """Every panel of figure 8 carries the fit of its quantity's law for each target, scaled
    by rho_g as the panel's data; the unconstrained eq. 4 of couscous is dashed and paled and
    says so, and the one legend lists each line once."""
    paths = [campaign[k] for k in ("params_path", "raw_dir", "kinematics_dir", "collapse_dir")]
    fig = fig8_density_stops.draw(fig8_density_stops.load(*map(str, paths)))
    density = {"sand": 2.1, "couscous": 1.2}
    for ax, (letter, (quantity, exponent, _)) in zip(
        fig.axes, fig8_density_stops.PANELS.items(), strict=True
    ):
        fits = {line.get_label(): line for line in ax.get_lines() if "eq." in line.get_label()}
        law = "eq. (3)" if quantity == "z_stop" else "eq. (4)"
        expected = {
            f"{law}, sand",
            f"{law}, couscous" + (" (unconstrained)" if law == "eq. (4)" else ""),
        }
        assert set(fits) == expected, letter
        if quantity == "z_stop":
            sand = fits["eq. (3), sand"]
            k = np.asarray(sand.get_xdata())
            law_cm = 100.0 * z_stop_law(k, 4.0, 1.8, 0.101, 9.81)
            assert np.allclose(sand.get_ydata(), law_cm * density["sand"] ** exponent), letter
        else:
            loose = fits["eq. (4), couscous (unconstrained)"]
            sand_line = fits["eq. (4), sand"]
            # Paler than the determined line of the other target: a colour apart from it.
            assert loose.get_linestyle() == "--" and loose.get_color() != sand_line.get_color()
            assert min(loose.get_color()) > 0.4
            assert sand_line.get_linestyle() == "-"
    (legend,) = fig.legends
    assert len(legend.get_texts()) == 6
