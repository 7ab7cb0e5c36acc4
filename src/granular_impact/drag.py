"""Inertial drag from pairs of runs: K(z), the pair ratio K_p, the integral of h dz and h(z).

With m z'' = m g - f(z) - h(z) z'^2, the kinetic energy K = m v^2 / 2 obeys the linear equation
dK/dz = m g - f(z) - (2 / m) h(z) K. Two runs of one intruder in one target share f and h, so
their difference decays as K_b - K_a = (K_b,i - K_a,i) exp(-(2/m) int_0^z h dz'): the ratio
K_p = (K_b - K_a) / (K_b,i - K_a,i) gives int h dz = -(m / 2) ln K_p without knowing f.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import combinations
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.ndimage import gaussian_filter1d

from .outputs import staged_directory, write_csv
from .runs import read_runs
from .settings import bounded


class DragError(ValueError):
    """Runs that cannot be paired; the message names the group or the file."""


@dataclass(frozen=True)
class DragConfig:
    """The ``drag`` section of params.yaml."""

    dz_cm: float = bounded(0.02, gt=0.0, le=1.0)  # step of the common depth grid
    kp_cutoff: float = bounded(0.05, gt=0.0, lt=1.0)  # K_p below this is not used
    min_relative_dk: float = bounded(0.2, ge=0.0, lt=2.0)  # |dK_i| / mean K_i to keep a pair
    h_smoothing_cm: float = bounded(0.3, gt=0.0)  # Gaussian sigma of the derivative giving h


def energy_on_grid(
    kin: pd.DataFrame, mass_kg: float, k_i: float, t_stop: float, z_grid: np.ndarray
) -> np.ndarray:
    """K(z) = m v(z)^2 / 2 of one run on ``z_grid`` (m), from K_i at the surface; NaN past its
    stop or its record."""
    moving = (kin["t_s"] > 0.0) & ((kin["t_s"] <= t_stop) if np.isfinite(t_stop) else True)
    z = np.concatenate([[0.0], kin.loc[moving, "z_cm"].to_numpy() / 100.0])
    v = np.clip(kin.loc[moving, "v_m_s"].to_numpy(), 0.0, None)
    energy = np.concatenate([[k_i], 0.5 * mass_kg * v**2])
    z = np.maximum.accumulate(z)  # the smoothed track is monotonic while moving; make it so
    return np.interp(z_grid, z, energy, left=np.nan, right=np.nan)


def pair_ratio(k_a: np.ndarray, k_ai: float, k_b: np.ndarray, k_bi: float) -> np.ndarray:
    """K_p = (K_b - K_a) / (K_b,i - K_a,i): symmetric in the pair, free of the energy unit."""
    return (k_b - k_a) / (k_bi - k_ai)


def usable_pairs(k_i: np.ndarray, min_relative_dk: float) -> tuple[list[tuple[int, int]], int]:
    """Pairs whose impact energies differ enough to condition K_p, and how many were dropped.

    The error of K_p scales as 1 / |K_b,i - K_a,i|: pairs closer than ``min_relative_dk`` of
    their mean energy are dropped; the rest are weighted by (K_b,i - K_a,i)^2.
    """
    kept, dropped = [], 0
    for a, b in combinations(range(k_i.size), 2):
        if abs(k_i[b] - k_i[a]) >= min_relative_dk * 0.5 * (k_i[a] + k_i[b]):
            kept.append((a, b))
        else:
            dropped += 1
    return kept, dropped


def integral_of_drag(
    energies: np.ndarray, k_i: np.ndarray, mass_kg: float, config: DragConfig
) -> tuple[pd.DataFrame, dict]:
    """Weighted mean and spread over pairs of int h dz = -(m/2) ln K_p on the common grid.

    ``energies`` is (runs, grid) K(z); ``k_i`` the impact energies.
    """
    pairs, dropped = usable_pairs(k_i, config.min_relative_dk)
    if not pairs:
        raise DragError(f"no usable pair among {k_i.size} runs (K_i = {np.round(k_i, 3)})")
    n_grid = energies.shape[1]
    values = np.full((len(pairs), n_grid), np.nan)
    weights = np.empty(len(pairs))
    for p, (a, b) in enumerate(pairs):
        ratio = pair_ratio(energies[a], k_i[a], energies[b], k_i[b])
        valid = np.isfinite(ratio) & (ratio > config.kp_cutoff)
        # Past its first invalid depth a pair says nothing more (K_p only decreases).
        first_bad = np.argmin(valid) if not valid.all() else n_grid
        values[p, :first_bad] = -0.5 * mass_kg * np.log(ratio[:first_bad])
        weights[p] = (k_i[b] - k_i[a]) ** 2
    present = np.isfinite(values)
    w = np.where(present, weights[:, None], 0.0)
    total = w.sum(axis=0)
    mean = np.where(
        total > 0,
        np.nansum(np.where(present, values, 0.0) * w, axis=0) / np.where(total > 0, total, 1.0),
        np.nan,
    )
    spread = np.sqrt(
        np.where(
            total > 0,
            np.nansum(np.where(present, (values - mean) ** 2, 0.0) * w, axis=0)
            / np.where(total > 0, total, 1.0),
            np.nan,
        )
    )
    counts = present.sum(axis=0)
    end = int(np.argmin(counts > 0)) if (counts == 0).any() else n_grid
    z_cm = np.arange(n_grid) * config.dz_cm
    mean, spread, counts, z_cm = mean[:end], spread[:end], counts[:end], z_cm[:end]
    sigma_cells = config.h_smoothing_cm / config.dz_cm
    h = (
        gaussian_filter1d(mean, sigma_cells, order=1, mode="nearest") / (config.dz_cm / 100.0)
        if mean.size > 1
        else np.full_like(mean, np.nan)
    )
    table = pd.DataFrame(
        {"z_cm": z_cm, "int_h_kg": mean, "int_h_std_kg": spread, "n_pairs": counts, "h_kg_m": h}
    )
    stats = {
        "runs": int(k_i.size),
        "pairs": len(pairs) + dropped,
        "pairs_used": len(pairs),
        "pairs_dropped_ill_conditioned": dropped,
    }
    return table, stats


def group_label(target: str, slope: float, width_cm: float) -> str:
    """``<target>_s<slope>_w<width>``, the name the truth models use too."""
    return f"{target}_s{slope:g}_w{width_cm:g}"


def drag_campaign(
    raw_dir: str | Path, kin_dir: str | Path, out_dir: str | Path, config: DragConfig
) -> pd.DataFrame:
    """int h dz and h(z) for every intruder and target with at least two runs."""
    runs = read_runs(Path(raw_dir) / "runs.csv", ("target", "slope", "width_cm", "mass_kg"))
    summary = pd.read_csv(Path(kin_dir) / "summary.csv").set_index("run")
    rows = []
    with staged_directory(out_dir) as out:
        for (target, slope, width), group in runs.groupby(["target", "slope", "width_cm"]):
            label = group_label(target, slope, width)
            if len(group) < 2:
                continue
            try:
                table, stats = group_drag(group, summary, Path(kin_dir), config)
            except DragError as err:  # e.g. repeats at one height: reported, not fatal
                rows.append(
                    {
                        "group": label,
                        "target": target,
                        "slope": slope,
                        "width_cm": width,
                        "runs": len(group),
                        "pairs_used": 0,
                        "note": str(err),
                    }
                )
                continue
            write_csv(table, out / f"{label}.csv")
            rows.append(
                {
                    "group": label,
                    "target": target,
                    "slope": slope,
                    "width_cm": width,
                    **stats,
                    "z_max_cm": float(table["z_cm"].iloc[-1]),
                }
            )
        result = pd.DataFrame(rows)
        write_csv(result, out / "summary.csv")
    return result


def group_drag(
    group: pd.DataFrame, summary: pd.DataFrame, kin_dir: Path, config: DragConfig
) -> tuple[pd.DataFrame, dict]:
    """Pair analysis of the runs of one intruder in one target."""
    paths = [kin_dir / f"{run}.csv" for run in group["run"]]
    return pair_runs(paths, summary.loc[group["run"]], float(group["mass_kg"].iloc[0]), config)


def pair_runs(
    kinematics: list[Path], events: pd.DataFrame, mass_kg: float, config: DragConfig
) -> tuple[pd.DataFrame, dict]:
    """int h dz from runs' kinematics CSVs and their events (``K_i_J``, ``t_stop_s``,
    ``z_stop_cm``, one row per file, in the same order)."""
    z_max_cm = float(np.nanmax(events["z_stop_cm"]))
    z_grid = np.arange(int(np.floor(z_max_cm / config.dz_cm)) + 1) * config.dz_cm / 100.0
    energies = np.array(
        [
            energy_on_grid(
                pd.read_csv(path), mass_kg, float(row.K_i_J), float(row.t_stop_s), z_grid
            )
            for path, row in zip(kinematics, events.itertuples(), strict=True)
        ]
    )
    return integral_of_drag(energies, events["K_i_J"].to_numpy(), mass_kg, config)
