"""Figure 9: int h dz of the flat intruder in both targets (inset) and divided by rho_g."""

from __future__ import annotations

from pathlib import Path

import pandas as pd
from matplotlib.figure import Figure

from granular_impact import params
from granular_impact.manuscript.figures.provenance import save
from granular_impact.manuscript.figures.selection import drag_curve, group_runs
from granular_impact.manuscript.figures.style import TARGET_COLORS, scaled_with_inset


def draw(curves: dict[str, pd.DataFrame], density: dict[str, float], slope: float) -> Figure:
    """``curves``: the drag table of each target; ``density``: its grain density (g/cm^3)."""
    series = [
        (
            rf"{target}, $\rho_g$={density[target]:g} g/cm$^3$",
            TARGET_COLORS.get(target, "tab:gray"),
            curve,
            density[target],
        )
        for target, curve in sorted(curves.items())
    ]
    ylabel = r"$\int h\,dz\,/\,\rho_g$ (kg cm$^3$/g)"
    return scaled_with_inset(series, ylabel, f"$s$={slope:g}")


def make(params_path: str, raw_dir: str, drag_dir: str, output: str, notebook: str) -> Figure:
    """Figure 9 for the density family named in ``collapse``."""
    config = params.load(params_path).collapse
    runs = pd.read_csv(Path(raw_dir) / "runs.csv")
    family = group_runs(runs, None, config.density_slope, config.density_width_cm)
    density = dict(zip(family["target"], family["grain_density_g_cm3"], strict=False))
    paths = {
        t: drag_curve(drag_dir, t, config.density_slope, config.density_width_cm) for t in density
    }
    fig = draw({t: pd.read_csv(p) for t, p in paths.items()}, density, config.density_slope)
    save(fig, output, notebook, [Path(raw_dir) / "runs.csv", *paths.values()])
    return fig
