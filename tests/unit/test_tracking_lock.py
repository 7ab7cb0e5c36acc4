"""The tracker says where it locked, refuses an automatic choice it cannot tell, and never
splices: scenes built for the test with known truth (bright bands on a dark backdrop, a bed
surface, a gap), and kinematics refusing a bridged splice."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.special import ndtr

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.kinematics import KinematicsError, kinematics
from granular_impact.analysis.tracking import Roi, TrackingError, lock_and_track
from granular_impact.io import photron
from tests.helpers import MASS, G, constant_drag_track, run_cli, write_track

HEIGHT, WIDTH, FRAMES = 200, 96, 60
BACKGROUND, NOISE = 600.0, 4.0


def band(
    rows: np.ndarray, cols: np.ndarray, centre: float, span: tuple, height: float
) -> np.ndarray:
    """Coverage of a band ``height`` px tall centred on row ``centre`` in columns ``span``,
    its edges blurred by the optics (1 px)."""
    down = ndtr((rows - (centre - height / 2)) / 1.0) - ndtr((rows - (centre + height / 2)) / 1.0)
    across = ndtr((cols - span[0]) / 1.0) - ndtr((cols - span[1]) / 1.0)
    return down * across


def write_scene(path: Path, layers, seed: int = 0) -> Path:
    """A 12-bit video of FRAMES frames: the backdrop plus, per frame k, ``layers(k, rows,
    cols)`` (levels above it), with white noise."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:HEIGHT, 0:WIDTH].astype(float)
    frames = [
        BACKGROUND + layers(k, rows, cols) + rng.normal(0, NOISE, rows.shape) for k in range(FRAMES)
    ]
    video = np.clip(np.rint(np.stack(frames)), 0, 4095).astype(np.uint16)
    photron.write_video(path, [video], color_bit=12, frame_rate=30000.0, shutter_s=2e-5)
    return path


def suggested_rois(message: str) -> list[Roi]:
    return [Roi.parse(text) for text in re.findall(r"--roi (\d+:\d+,\d+:\d+)", message)]


def _velocity(track: pd.DataFrame) -> float:
    ok = track["quality"] == "ok"
    return float(np.polyfit(track["frame"][ok], track["z_px"][ok], 1)[0])


def test_two_moving_bands_are_refused_and_each_roi_picks_one(tmp_path: Path) -> None:
    """Band A (columns 10-20) falls 2 px/frame from row 20, band B (columns 60-70) 1.5 px/frame
    from row 60: no rows in common, so the old rule (two objects at the topmost rows) missed it."""
    speeds = {(10, 20): (20.0, 2.0), (60, 70): (60.0, 1.5)}

    def layers(k, rows, cols):
        return sum(800 * band(rows, cols, r0 + v * k, span, 10) for span, (r0, v) in speeds.items())

    video = write_scene(tmp_path / "two.cih", layers)
    with pytest.raises(TrackingError) as refused:
        lock_and_track(video, 0.04)
    message = str(refused.value)
    print(message)
    assert "two.cih: 2 structures move in separate columns; candidates: rows 1" in message
    rois = suggested_rois(message)
    assert len(rois) == 2 and "\n" not in message
    for roi in rois:
        tracked = lock_and_track(video, 0.04, roi=roi)
        columns = next(span for span in speeds if roi.col_start <= span[0] < roi.col_stop)
        assert (tracked.track["quality"] == "ok").all()
        assert _velocity(tracked.track) == pytest.approx(speeds[columns][1], abs=0.01)
        top, bottom = tracked.lock.chosen.rows
        assert top <= speeds[columns][0] - 5 and speeds[columns][0] + 5 <= bottom


def test_grains_stirred_beside_the_band_are_no_rival(tmp_path: Path) -> None:
    """A patch in other columns that flickers to a new texture (grains stirred beside a crater,
    as in the paper's sand drops) changes rather than passes: the band is locked as before, the
    patch reported as the runner-up, nothing refused."""
    rng = np.random.default_rng(3)
    textures = 400.0 * rng.random((FRAMES, 6, 12))

    def layers(k, rows, cols):
        patch = np.zeros_like(rows)
        patch[150:156, 60:72] = textures[k // 20]  # a new look every 20 frames
        return 800 * band(rows, cols, 20.0 + 2.0 * k, (10, 20), 10) + patch

    tracked = lock_and_track(write_scene(tmp_path / "stirred.cih", layers), 0.04)
    assert (tracked.track["quality"] == "ok").all()
    assert _velocity(tracked.track) == pytest.approx(2.0, abs=0.01)
    assert tracked.lock.runner_up is not None and tracked.lock.runner_up.cols[0] >= 58


def test_one_band_is_tracked_and_its_lock_stated(tmp_path: Path) -> None:
    def layers(k, rows, cols):
        return 800 * band(rows, cols, 30.0 + 1.7 * k, (40, 50), 10)

    tracked = lock_and_track(write_scene(tmp_path / "one.cih", layers), 0.04)
    assert (tracked.track["quality"] == "ok").all() and tracked.spliced == 0
    assert tracked.travel_px == pytest.approx(1.7 * (FRAMES - 1), abs=0.05)
    chosen = tracked.lock.chosen
    assert (
        chosen.rows[0] <= 25 < 35 <= chosen.rows[1] and chosen.cols[0] <= 40 < 50 <= chosen.cols[1]
    )
    assert chosen.travel_px == pytest.approx(1.7 * (FRAMES - 5), abs=2)
    assert tracked.lock.runner_up is None and str(tracked.lock).endswith("no runner-up")


def test_a_cone_entering_from_the_top_is_refused(tmp_path: Path) -> None:
    """A bright cone, tip down at row 30 in the first frame, whose sides cross the frame's top
    row: its look there is not all of it."""

    def layers(k, rows, cols):
        half_width = np.clip((30.0 + 2.0 * k - rows) / 2.0, 0.0, None)
        return 800 * ndtr((half_width - np.abs(cols - 45.0)) / 1.0)

    with pytest.raises(
        TrackingError,
        match=r"cone.cih: the topmost moving structure \(rows 0-.* is cut by the frame's edge",
    ):
        lock_and_track(write_scene(tmp_path / "cone.cih", layers), 0.04)


def test_a_rising_bed_surface_is_refused_and_the_band_offered(tmp_path: Path) -> None:
    """A bright bed below row 150 whose surface rises by 3 px in columns 30-62 (heaved up by
    an intruder) outshines a faint band falling above it, which its moving edges leave out: the
    topmost strong structure is the surface. Its look is found again 3 px up: refused, with the
    band and a --roi that tracks it."""

    def layers(k, rows, cols):
        rise = 3.0 * k / (FRAMES - 1) * ((cols >= 30) & (cols < 62))
        bed = 2500 * ndtr((rows - (150.0 - rise)) / 1.0)
        return bed + 250 * band(rows, cols, 40.0 + 1.5 * k, (42, 50), 10)

    video = write_scene(tmp_path / "bed.cih", layers)
    with pytest.raises(TrackingError) as refused:
        lock_and_track(video, 0.04)
    message = str(refused.value)
    print(message)
    assert re.search(
        r"bed.cih: the topmost moving structure \(rows 14[6-9]-.* only shifted", message
    )
    (roi,) = [r for r in suggested_rois(message) if r.row_start < 40]
    track = lock_and_track(video, 0.04, roi=roi).track
    assert (track["quality"] == "ok").all()
    assert _velocity(track) == pytest.approx(1.5, abs=0.01)


def _gap_scene(tmp_path: Path, jump_px: float) -> Path:
    """A band falling 1 px/frame, hidden in frames 25-34, seen after the gap ``jump_px`` below
    where it would be (0: the same band, continuing)."""

    def layers(k, rows, cols):
        if 25 <= k < 35:
            return np.zeros_like(rows)
        return 800 * band(rows, cols, 30.0 + k + (jump_px if k >= 35 else 0.0), (40, 50), 10)

    return write_scene(tmp_path / f"gap{jump_px:g}.cih", layers)


def test_a_gap_that_continues_the_motion_is_kept(tmp_path: Path) -> None:
    tracked = lock_and_track(_gap_scene(tmp_path, 0.0), 0.04)
    quality = tracked.track["quality"].to_numpy()
    assert (quality[:25] == "ok").all() and (quality[35:] == "ok").all() and tracked.spliced == 0
    assert (quality[25:35] == "lost").all()


def test_a_splice_after_a_gap_stays_lost(tmp_path: Path) -> None:
    """After the gap the path can reach a band 30 px lower (the tip, then the band): it matches
    as well as the marker did, but does not continue its motion."""
    tracked = lock_and_track(_gap_scene(tmp_path, 30.0), 0.04)
    track = tracked.track
    assert (track["quality"][:25] == "ok").all()
    assert (track["quality"][25:] == "lost").all() and track["z_px"][25:].isna().all()
    assert tracked.spliced == FRAMES - 35


def _spliced_track(tmp_path: Path, jump_cm: float) -> Path:
    """An exact 3 m/s drop whose frames 1500-1527 are lost; after them z is ``jump_cm`` off."""
    t, z, _ = constant_drag_track(3.0, 0.0)
    quality = np.full(t.size, "ok", dtype=object)
    quality[1500:1528] = "lost"
    z = np.where(np.arange(t.size) >= 1528, z + jump_cm / 100, z)
    z = np.where(quality == "ok", z, np.nan)
    return write_track(tmp_path / "spliced.csv", t, z, quality)


def test_kinematics_refuses_a_bridged_splice(tmp_path: Path) -> None:
    path = _spliced_track(tmp_path, -8.84)  # -221 px at 0.04 cm/px
    with pytest.raises(
        KinematicsError,
        match=r"spliced.csv: after the lost frames 1500-1527 the track resumes -8.84 cm from "
        r"where its motion leads \(allowed: smoothing.resume_tolerance_cm = 0.12\)",
    ):
        kinematics(path, MASS, 0.0, SmoothingConfig(), G)
    done = run_cli("kinematics", path, "--mass-kg", MASS, "-o", tmp_path / "kin.csv")
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert "lost frames 1500-1527" in done.stderr and not (tmp_path / "kin.csv").exists()


def test_kinematics_bridges_a_gap_that_continues_the_motion(tmp_path: Path) -> None:
    _, summary = kinematics(_spliced_track(tmp_path, 0.0), MASS, 0.0, SmoothingConfig(), G)
    assert summary["v_i_m_s"] == pytest.approx(3.0, rel=1e-4)
