"""What the analysis recovered against the virtual experiment's truth (the only reader of it).

- per run: the tracking error (px) against the rendered marker, and the t_stop (in frames) and
  z_stop errors;
- per intruder and target: the largest relative error of int h dz from ``from_cm`` to the end
  of the recovered curve, and the fraction of that range where the truth lies inside the
  reported 2-sigma band;
- the collapse numbers of the recovered curves beside the same numbers of the true model, cut to
  the same depth ranges.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.analysis.collapse import scaled_spread, shape_collapse
from granular_impact.analysis.config import CollapseConfig
from granular_impact.io.outputs import write_csv, write_metrics
from granular_impact.io.runs import group_label, read_runs
from granular_impact.io.tables import read_table

#: Depth (cm) from which int h dz is compared with the truth: above it the curve is a few grams
#: and any relative error is large (see the cones' tip in the injection-recovery test).
FROM_CM = 1.0
#: What is compared of a drag table and of a true model (``drag_errors``).
CURVE_COLUMNS = ("z_cm", "int_h_kg")


def read_input(path: Path, columns: tuple[str, ...], what: str) -> pd.DataFrame:
    """A stage's or the truth's table with ``columns`` (``io.tables.read_table``: run ids and
    targets as the text typed); a missing or unreadable one raises ValueError naming it."""
    return read_table(path, columns, ValueError, what)


def track_errors(tracks_dir: Path, truth_dir: Path, runs: pd.Series) -> pd.DataFrame:
    """RMS and largest error (px) of every run's tracked marker row against the rendered truth,
    over the frames the tracker kept; the bias is reported apart (a constant offset is harmless:
    the contact row calibrates it away)."""
    rows = []
    for run in runs:
        track = read_input(tracks_dir / f"{run}.csv", ("frame", "z_px", "quality"), "track")
        truth = read_input(
            truth_dir / "runs" / f"{run}.csv", ("frame", "marker_row_px"), "true track"
        )
        both = track.merge(truth[["frame", "marker_row_px"]], on="frame")
        kept = both[both["quality"] == "ok"]
        error = (kept["z_px"] - kept["marker_row_px"]).to_numpy()
        rows.append(
            {
                "run": run,
                "frames": len(both),
                "frames_kept": len(kept),
                "bias_px": float(error.mean()),
                "rms_px": float(np.sqrt(np.mean((error - error.mean()) ** 2))),
            }
        )
    return pd.DataFrame(rows)


def contact_errors(tracks_dir: Path, truth_dir: Path) -> pd.DataFrame:
    """Each run's contact row (from its own frames) against its true contact row (which differs
    by the bed's level from drop to drop), the still's marker row against the still's own
    truth, and the run's measured shift from its still against the true one (px). A summary
    from before the run's own contact (no ``still_contact_row_px``) is its still's."""
    summary = read_input(tracks_dir / "summary.csv", ("run", "contact_row_px"), "track summary")
    still_rows = summary.get("still_contact_row_px", summary["contact_row_px"])
    measured = summary[["run", "contact_row_px"]].assign(still_contact_row_px=still_rows)
    columns = ["run", "framing", "marker_row_at_impact_px"]
    truth = read_input(truth_dir / "runs.csv", tuple(columns), "true runs table")[columns]
    stills = read_input(truth_dir / "contact.csv", ("framing", "contact_row_px"), "true contacts")
    stills = stills.rename(columns={"contact_row_px": "still_row_px"})
    both = measured.merge(truth, on="run").dropna(subset=["contact_row_px"])
    both = both.merge(stills, on="framing")
    return pd.DataFrame(
        {
            "run": both["run"],
            "error_px": both["contact_row_px"] - both["marker_row_at_impact_px"],
            "still_error_px": both["still_contact_row_px"] - both["still_row_px"],
            "shift_error_px": (both["contact_row_px"] - both["still_contact_row_px"])
            - (both["marker_row_at_impact_px"] - both["still_row_px"]),
        }
    )


#: What ``stop_errors`` compares of the kinematics summary and of the true runs table.
STOP_COLUMNS = ("run", "stopped", "t_stop_s", "z_stop_cm", "v_i_m_s")
TRUE_STOP_COLUMNS = ("run", "outcome", "t_stop_s", "z_stop_cm", "v_impact_m_s")


def stop_errors(
    kin_summary: pd.DataFrame, truth_runs: pd.DataFrame, frame_rate_hz: float
) -> pd.DataFrame:
    """t_stop error (frames) and z_stop error (cm) of every run that stopped in the bed."""
    both = kin_summary.merge(truth_runs, on="run", suffixes=("", "_true"))
    both = both[(both["outcome"] == "stopped") & both["stopped"]]
    return pd.DataFrame(
        {
            "run": both["run"],
            "t_stop_error_frames": (both["t_stop_s"] - both["t_stop_s_true"]) * frame_rate_hz,
            "z_stop_error_cm": both["z_stop_cm"] - both["z_stop_cm_true"],
            "v_i_error_rel": both["v_i_m_s"] / both["v_impact_m_s"] - 1.0,
        }
    )


def drag_errors(recovered: pd.DataFrame, model: pd.DataFrame, from_cm: float) -> dict:
    """Largest relative error of int h dz beyond ``from_cm``, the coverage of the 2-sigma band,
    and the number of depth steps where the recovered int h dz decreases (a negative h, which the
    drag stage must not report)."""
    z = recovered["z_cm"].to_numpy()
    true = np.interp(z, model["z_cm"], model["int_h_kg"])
    keep = z >= from_cm
    decreasing = int(np.sum(np.diff(recovered["int_h_kg"].to_numpy()) < 0.0))
    if not keep.any():
        return {
            "decreasing_steps": decreasing,
            "from_cm": from_cm,
            "to_cm": float(z[-1]),
            "max_rel_error": float("nan"),
            "median_rel_error": float("nan"),
            "coverage_2_sigma": float("nan"),
            "banded_points": 0,
        }
    error = (recovered["int_h_kg"].to_numpy() - true)[keep]
    rel = error / true[keep]
    band = recovered["int_h_band_kg"].to_numpy()[keep]  # the drag stage's 2-sigma band
    banded = np.isfinite(band)  # a two-run group has no error estimate
    return {
        "decreasing_steps": decreasing,
        "from_cm": from_cm,
        "to_cm": float(z[-1]),
        "max_rel_error": float(np.max(np.abs(rel))),
        "median_rel_error": float(np.median(rel)),
        "coverage_2_sigma": (
            float(np.mean(np.abs(error[banded]) <= band[banded])) if banded.any() else float("nan")
        ),
        "banded_points": int(banded.sum()),
    }


def _pooled_coverage(drag: dict) -> float:
    """Fraction of every group's banded depths where the truth is inside the 2-sigma band."""
    points = sum(d["banded_points"] for d in drag.values())
    inside = sum(
        d["coverage_2_sigma"] * d["banded_points"] for d in drag.values() if d["banded_points"]
    )
    return inside / points if points else float("nan")


def _truncate(model: pd.DataFrame, like: pd.DataFrame) -> pd.DataFrame:
    """The true curve on the recovered curve's depths (so both cover the same range)."""
    z = like["z_cm"].to_numpy()
    return pd.DataFrame({"z_cm": z, "int_h_kg": np.interp(z, model["z_cm"], model["int_h_kg"])})


def tip_side_by_side(recovered: pd.DataFrame, true: pd.DataFrame, tip_slope: float) -> pd.DataFrame:
    """Tip terms h_tip(s) of the sharp cones, recovered (with error) beside the true model's."""
    both = recovered.merge(true[["slope", "h_tip_kg_m"]], on="slope", suffixes=("", "_true"))
    both = both[both["slope"] > tip_slope]
    return pd.DataFrame(
        {
            "slope": both["slope"],
            "h_tip_kg_m": both["h_tip_kg_m"],
            "h_tip_err_kg_m": both["h_tip_err_kg_m"],
            "h_tip_true_kg_m": both["h_tip_kg_m_true"],
            "rel_error": both["h_tip_kg_m"] / both["h_tip_kg_m_true"] - 1.0,
        }
    )


def collapse_side_by_side(
    drag_dir: Path, models_dir: Path, runs: pd.DataFrame, config: CollapseConfig
) -> tuple[dict, pd.DataFrame]:
    """(1 + s^2), w^2 and rho_g collapse numbers, recovered and true side by side, and the
    tip terms of the shape family."""
    out: dict = {}

    def family(keys: list[tuple[str, float, float]]) -> tuple[dict, dict]:
        found = {k: drag_dir / f"{group_label(*k)}.csv" for k in keys}
        rec = {
            k: read_input(p, CURVE_COLUMNS, "drag table") for k, p in found.items() if p.exists()
        }
        true = {
            k: _truncate(
                read_input(models_dir / f"{group_label(*k)}.csv", CURVE_COLUMNS, "model"), c
            )
            for k, c in rec.items()
        }
        return rec, true

    slopes = sorted(runs.loc[runs["target"] == config.shape_target, "slope"].unique())
    rec, true = family([(config.shape_target, s, config.shape_width_cm) for s in slopes])
    shape = {
        name: shape_collapse(
            {k[1]: c for k, c in curves.items()}, config.shape_width_cm, config.tip_slope
        )
        for name, curves in (("recovered", rec), ("true", true))
    }
    out["shape_1_plus_s2"] = {name: metrics for name, (metrics, _) in shape.items()}
    tips = tip_side_by_side(shape["recovered"][1], shape["true"][1], config.tip_slope)
    widths = sorted(runs.loc[runs["target"] == config.width_target, "width_cm"].unique())
    rec, true = family([(config.width_target, config.width_slope, w) for w in widths])
    lo = config.width_slope * max(widths) / 2.0
    out["width_w2"] = {
        name: scaled_spread(
            {k[2]: c for k, c in curves.items()}, {k[2]: k[2] ** 2 for k in curves}, lo
        )
        for name, curves in (("recovered", rec), ("true", true))
    }
    density = dict(zip(runs["target"], runs["grain_density_g_cm3"], strict=False))
    rec, true = family([(t, config.density_slope, config.density_width_cm) for t in density])
    out["density_rho"] = {
        name: scaled_spread(
            {k[0]: c for k, c in curves.items()}, {k[0]: density[k[0]] for k in curves}, 0.0
        )
        for name, curves in (("recovered", rec), ("true", true))
    }
    return out, tips


def validate(
    raw_dir: str | Path,
    tracks_dir: str | Path,
    truth_dir: str | Path,
    kin_dir: str | Path,
    drag_dir: str | Path,
    tip_path: str | Path,
    metrics_path: str | Path,
    config: CollapseConfig,
    from_cm: float = FROM_CM,
) -> dict:
    """Write the validation metrics (JSON) to ``metrics_path`` and the tip terms recovered beside
    the true ones (``tip_side_by_side``) to ``tip_path``; return the metrics."""
    raw_dir, truth_dir, drag_dir = Path(raw_dir), Path(truth_dir), Path(drag_dir)
    columns = ("target", "slope", "width_cm", "grain_density_g_cm3", "frame_rate_hz")
    runs = read_runs(raw_dir / "runs.csv", columns)
    truth = read_input(truth_dir / "runs.csv", TRUE_STOP_COLUMNS, "true runs table")
    stops = stop_errors(
        read_input(Path(kin_dir) / "summary.csv", STOP_COLUMNS, "kinematics summary"),
        truth,
        float(runs["frame_rate_hz"].iloc[0]),
    )
    groups = read_input(drag_dir / "summary.csv", ("group", "pairs_used"), "drag summary")
    drag = {
        g: drag_errors(
            read_input(drag_dir / f"{g}.csv", (*CURVE_COLUMNS, "int_h_band_kg"), "drag table"),
            read_input(truth_dir / "models" / f"{g}.csv", CURVE_COLUMNS, "model"),
            from_cm,
        )
        for g in groups.loc[groups["pairs_used"] > 0, "group"]
    }
    tracks = track_errors(Path(tracks_dir), truth_dir, runs["run"])
    contact = contact_errors(Path(tracks_dir), truth_dir)
    collapse, tips = collapse_side_by_side(drag_dir, truth_dir / "models", runs, config)
    metrics = {
        "tracking": {
            "runs": len(tracks),
            "rms_px_median": float(tracks["rms_px"].median()),
            "rms_px_max": float(tracks["rms_px"].max()),
            "abs_bias_px_max": float(tracks["bias_px"].abs().max()),
            "frames_kept_fraction": float(tracks["frames_kept"].sum() / tracks["frames"].sum()),
        },
        "contact": {
            "runs": len(contact),
            "error_px_rms": float(np.sqrt(np.mean(contact["error_px"] ** 2))),
            "error_px_max_abs": float(contact["error_px"].abs().max()),
            "still_error_px_max_abs": float(contact["still_error_px"].abs().max()),
            # The cross-check: how far each run's contact row moved from its still's, against
            # how far its bed truly lies from the still's.
            "shift_error_px_max_abs": float(contact["shift_error_px"].abs().max()),
        },
        "stops": {
            "runs": len(stops),
            # The runs the virtual bed's floor stopped: the text says how many, from the truth.
            "floor_runs": int((truth["outcome"] == "floor").sum()),
            "t_stop_max_abs_error_frames": float(stops["t_stop_error_frames"].abs().max()),
            "t_stop_mean_error_frames": float(stops["t_stop_error_frames"].mean()),
            "z_stop_mean_error_cm": float(stops["z_stop_error_cm"].mean()),
            "v_i_mean_error_rel": float(stops["v_i_error_rel"].mean()),
            "t_stop_within_1_frame": float((stops["t_stop_error_frames"].abs() <= 1).mean()),
            "z_stop_max_abs_error_cm": float(stops["z_stop_error_cm"].abs().max()),
            "v_i_max_abs_error_rel": float(stops["v_i_error_rel"].abs().max()),
        },
        "drag": drag,
        "drag_coverage_2_sigma_all_groups": _pooled_coverage(drag),
        "collapse": collapse,
        "tip": {
            "sharp_cones": len(tips),
            "max_abs_rel_error": float(tips["rel_error"].abs().max()) if len(tips) else np.nan,
            # In units of each term's own error: whether the largest miss is one the error
            # bars allow (the tip term is a small difference of two slopes).
            "max_abs_error_in_sigma": (
                float(
                    ((tips["h_tip_kg_m"] - tips["h_tip_true_kg_m"]) / tips["h_tip_err_kg_m"])
                    .abs()
                    .max()
                )
                if len(tips)
                else np.nan
            ),
        },
    }
    write_csv(tips, tip_path)
    write_metrics(metrics, metrics_path)
    return metrics
