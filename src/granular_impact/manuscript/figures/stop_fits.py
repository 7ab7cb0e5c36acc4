"""The stopping-law fit lines that figures 4 and 8 draw over z_stop(K_i) and t_stop(K_i): each
group's eq. 3 or eq. 4 from the collapse stage's fits.csv, solid in its group's colour, or dashed
in a paler shade of it and labelled "unconstrained" where the fit does not determine b and f
(fits.csv ``eqN_unconstrained``: pinned at a bound, or a 2-sigma interval reaching zero)."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.colors import to_rgb

from granular_impact.analysis.collapse import t_stop_law, z_stop_law

#: The line of an unconstrained fit (a determined one is solid): dashed, in its group's colour
#: paled, so that two groups' unconstrained fits keep apart in one legend.
UNCONSTRAINED_STYLE = {"linestyle": "--"}
#: How far an unconstrained fit's colour is moved towards white.
UNCONSTRAINED_PALE = 0.45
#: A fit's line is its group's colour darkened by this factor: viridis' yellow is pale on white.
FIT_SHADE = 0.75


def fit_curve(
    fits: pd.DataFrame, group: str, law: str, k: np.ndarray, m: float, g: float
) -> tuple[np.ndarray, bool]:
    """The fitted law (``eq3``: z_stop in m, ``eq4``: t_stop in s) of ``group`` on energies
    ``k``, and whether the fit is unconstrained (NaN, False if it was not fitted)."""
    rows = fits.set_index("group") if "group" in fits.columns else pd.DataFrame()
    if group not in rows.index or not np.isfinite(rows.loc[group, f"{law}_b_kg_m"]):
        return np.full_like(k, np.nan), False
    row = rows.loc[group]
    func = z_stop_law if law == "eq3" else t_stop_law
    curve = func(k, row[f"{law}_b_kg_m"], row[f"{law}_f_N"], m, g)
    return curve, bool(row[f"{law}_unconstrained"])


def draw_fit(
    ax: Axes, k: np.ndarray, y: np.ndarray, loose: bool, label: str, color, linestyle: str = "-"
) -> None:
    """A fitted law: ``linestyle`` in ``color`` darkened, or dashed in ``color`` paled and
    labelled "unconstrained"."""
    if loose:
        pale = tuple(c + UNCONSTRAINED_PALE * (1.0 - c) for c in to_rgb(color))
        style = {**UNCONSTRAINED_STYLE, "color": pale}
    else:
        style = {"color": tuple(FIT_SHADE * c for c in to_rgb(color)), "linestyle": linestyle}
    ax.plot(k, y, **style, label=label + (" (unconstrained)" if loose else ""))
