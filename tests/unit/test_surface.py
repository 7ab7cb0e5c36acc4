"""Each run's impact from its own video: the bed surface in its opening frames, the still a
cross-check (``analysis.surface``), and the departure from free fall without a still."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import SmoothingConfig, TrackerConfig
from granular_impact.analysis.kinematics import track_kinematics
from granular_impact.analysis.surface import SurfaceError, surface_row
from granular_impact.experiment import scene, synthesis
from granular_impact.experiment.campaign import plan, runs_table
from granular_impact.stages.kinematics import kinematics_campaign
from granular_impact.stages.track import track_campaign
from tests.helpers import MASS, G, constant_drag_track, load_params, write_params
from tests.unit.test_marker_lock import QUIET

#: Bed level scatter (cm) of the scenes below: 0.5 px from drop to drop, five times the paper
#: campaign's, so that the still's row alone misses the run's contact by a frame or more.
SURFACE_CM = 0.02


def _film(
    tmp_path: Path, run_id: str, seed: int, campaign: str = "small"
) -> tuple[Path, Path, pd.Series]:
    """One run of a campaign and its still, beds levelled SURFACE_CM apart (std): the raw
    folder with its runs.csv, the truth folder and the run's true row."""
    path = write_params(
        tmp_path / "params.yaml",
        synthesize={"campaign": campaign, "seed": seed},
        scatter={"surface_cm": SURFACE_CM},
        scene=QUIET,
    )
    cfg = load_params(path)
    run = next(r for r in plan(cfg) if r.run_id == run_id)
    framings = synthesis.plan_framings(cfg, [synthesis.extent(run, cfg)], [run])
    raw, truth = tmp_path / "raw", tmp_path / "truth"
    row = synthesis.synthesize_run(run, cfg, framings, raw, truth)
    still = synthesis.synthesize_still(run, cfg, framings[run.framing], raw)
    pd.DataFrame([still]).to_csv(truth / "contact.csv", index=False)
    runs_table([run], cfg).to_csv(raw / "runs.csv", index=False)
    return raw, truth, pd.Series({**row, "still_row_px": still["contact_row_px"]})


def _impact_frames(tracks: Path, truth: Path, t_impact_s: float, run: str) -> float:
    """Impact time error (frames) against the truth: the true impact on the camera clock is
    where the truth's time after impact is zero."""
    track = pd.read_csv(tracks / f"{run}.csv", usecols=["t_s"])["t_s"]
    after = pd.read_csv(truth / "runs" / f"{run}.csv", usecols=["t_s"])["t_s"]
    return float((t_impact_s - np.median(track - after)) * 30000)


@pytest.mark.parametrize(
    ("run_id", "seed"),
    [("sand_s2.1_w3.8_h16_1", 1), ("sand_s0_w3.8_h16_1", 1)],
    ids=["cone", "flat"],
)
def test_the_impact_follows_the_runs_bed_not_the_still(
    tmp_path: Path, run_id: str, seed: int
) -> None:
    """A run whose bed lies a known fraction of a pixel from its still's: the contact row and
    the impact follow the run, where the still's row alone is off by the beds' difference; the
    summary reports that difference (``contact_shift_px``)."""
    raw, truth, true = _film(tmp_path, run_id, seed)
    tracks = tmp_path / "tracks"
    summary = track_campaign(raw, tracks, TrackerConfig(), workers=1).iloc[0]
    kin = kinematics_campaign(raw, tracks, tmp_path / "kin", SmoothingConfig(workers=1), G)
    shift = true["marker_row_at_impact_px"] - true["still_row_px"]
    error = summary["contact_row_px"] - true["marker_row_at_impact_px"]
    frames = _impact_frames(tracks, truth, float(kin["t_impact_s"].iloc[0]), run_id)
    print(f"beds {shift:+.3f} px apart: contact {error:+.4f} px, impact {frames:+.3f} frames")
    assert abs(shift) > 0.3
    assert abs(error) < 0.15
    assert abs(frames) < 1.0
    assert summary["contact_shift_px"] == pytest.approx(shift, abs=0.15)


def _timed_without_still(
    tmp_path: Path, run_id: str, seed: int, campaign: str = "small", drop: bool = False
) -> tuple[str, float, float]:
    """The run filmed with no still in runs.csv (its ``contact_video`` empty, or the column
    gone with ``drop``), tracked and timed: its contact source, its contact row's error (px)
    and its impact's (frames) against the truth."""
    raw, truth, true = _film(tmp_path, run_id, seed, campaign)
    runs = pd.read_csv(raw / "runs.csv")
    runs = runs.drop(columns="contact_video") if drop else runs.assign(contact_video="")
    runs.to_csv(raw / "runs.csv", index=False)
    tracks = tmp_path / "tracks"
    summary = track_campaign(raw, tracks, TrackerConfig(), workers=1).iloc[0]
    kin = kinematics_campaign(raw, tracks, tmp_path / "kin", SmoothingConfig(workers=1), G)
    error = summary["contact_row_px"] - true["marker_row_at_impact_px"]
    frames = _impact_frames(tracks, truth, float(kin["t_impact_s"].iloc[0]), run_id)
    print(f"{summary['contact_source']}: contact {error:+.4f} px, impact {frames:+.3f} frames")
    return summary["contact_source"], error, frames


def test_a_flat_drop_without_a_still_is_timed_from_its_face(tmp_path: Path) -> None:
    """No still in runs.csv: the flat face's bottom edge in the opening frames gives the band's
    height above contact, so the track stage still gives a contact row and the impact keeps to
    the truth (achieved: 0.10 px, 0.64 frames)."""
    source, error, frames = _timed_without_still(tmp_path, "sand_s0_w3.8_h16_1", 1, drop=True)
    assert source == "face+surface"
    assert abs(error) < 0.15
    assert abs(frames) < 1.0


@pytest.mark.parametrize(
    ("run_id", "seed", "campaign"),
    [
        ("sand_s2.1_w3.8_h16_1", 2, "small"),
        ("sand_s1_w3.8_h90_1", 1, "small"),
        ("sand_s0.2_w3.8_h16_1", 1, "paper"),
    ],
    ids=["sharp", "s1", "blunt"],
)
def test_a_cone_without_a_still_is_timed_from_its_tip(
    tmp_path: Path, run_id: str, seed: int, campaign: str
) -> None:
    """No still in runs.csv: the apex of the cone's silhouette in the opening frames gives the
    band's height above contact, as the face does for a flat intruder (achieved: 0.007,
    0.033 and 0.105 px, impacts within 0.8 frames; before, no contact, and the departure from
    free fall, which a cone leaves like tau^4, put such impacts 7 to 53 frames off)."""
    source, error, frames = _timed_without_still(tmp_path, run_id, seed, campaign)
    assert source == "tip+surface"
    assert abs(error) < 0.15
    assert abs(frames) < 1.0


def test_a_still_reads_one_surface_whichever_run_it_is_held_against() -> None:
    """A textured bed read near rows 0.9 px apart (two runs' beds rounding to neighbouring
    rows): one surface, within the texture's scatter of the truth (the levels read from rows
    counted from the rounded row put the same bed up to 0.1 px apart)."""
    params = load_params()
    framing = scene.Framing(120, 64, 20.0, 60.0, 0.1)
    rng = np.random.default_rng(3)
    spreads, errors = [], []
    for true in 80.0 + rng.uniform(0.0, 1.0, 12):
        backdrop = scene.build_backdrop(framing, params.camera, params.scene, true, 0.75, rng)
        image = backdrop.static.astype(float) * 3000.0
        reads = [surface_row(image, near=true + shift) for shift in (-0.45, 0.45)]
        spreads.append(abs(reads[1] - reads[0]))
        errors.append(reads[0] - true)
    print(f"spread {max(spreads):.4f} px, error rms {np.sqrt(np.mean(np.square(errors))):.3f} px")
    assert max(spreads) < 0.01
    assert np.sqrt(np.mean(np.square(errors))) < 0.08


def test_an_exact_flat_drop_without_a_still_keeps_its_impact() -> None:
    """A 1 m/s flat drop with 10 ms of free fall in view and the tracker's noise (0.007 px),
    16 draws, no contact row: the impact from the departure from free fall (achieved: within
    2.2 frames; the opening frames' fit alone put 4 of them 30-170 frames early)."""
    rng = np.random.default_rng(26)
    t_i = 0.007
    t, z, _ = constant_drag_track(1.0, t_i)
    errors = []
    for _ in range(16):
        noisy = z + 0.007 * 4e-4 * rng.standard_normal(t.size)
        summary = track_kinematics(
            t, noisy, np.zeros(t.size, dtype=bool), MASS, 0.0, SmoothingConfig(), G, None, "n"
        )[1]
        errors.append((summary["t_impact_s"] - t_i) * 30000)
    print("impact errors (frames):", np.round(errors, 2))
    assert np.max(np.abs(errors)) < 3.0


def test_a_view_without_a_bed_has_no_surface() -> None:
    """Background with a dark bar across it and background again below: no bed fills the
    bottom of the view, so no surface is guessed from the bar's edge."""
    image = np.full((40, 64), 3000.0)
    image[20:24] = 400.0
    with pytest.raises(SurfaceError, match="no bed"):
        surface_row(image)
