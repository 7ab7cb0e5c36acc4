"""Virtual-camera scenes of a lab's hard cases, scored against their truth: a drop drifting
sideways (tilted release), a clean anti-aliased edge at every sub-pixel phase, a dim 8-bit
band."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy.special import ndtr

from granular_impact.analysis.tracking import TrackingError, lock_and_track
from granular_impact.io import photron
from tests.helpers import run_cli

BACKDROP, ROD, BAND = 1800.0, 700.0, 2000.0  # levels of a backlit 12-bit scene


def write_video(
    path: Path,
    layers: Callable[[int, np.ndarray, np.ndarray], np.ndarray],
    shape: tuple[int, int, int],
    noise: float,
    seed: int = 0,
) -> Path:
    """A 12-bit video of ``shape`` (frames, rows, cols): ``layers(k, rows, cols)`` (levels) of
    frame k with white noise of ``noise`` levels."""
    rng = np.random.default_rng(seed)
    frames, height, width = shape
    rows, cols = np.mgrid[0:height, 0:width].astype(float)
    video = np.stack(
        [layers(k, rows, cols) + rng.normal(0, noise, rows.shape) for k in range(frames)]
    )
    photron.write_video(
        path,
        [np.clip(np.rint(video), 0, 4095).astype(np.uint16)],
        color_bit=12,
        frame_rate=30000.0,
        shutter_s=2e-5,
    )
    return path


def rod_and_band(
    rows: np.ndarray, cols: np.ndarray, centre: tuple[float, float], tilt_deg: float
) -> np.ndarray:
    """A dark rod 14 px wide with a bright band 10 px tall centred at (row, col) ``centre``,
    both tilted by ``tilt_deg`` from vertical, edges blurred by the optics (1 px)."""
    tan = np.tan(np.radians(tilt_deg))
    cos, sin = 1.0 / np.hypot(1.0, tan), tan / np.hypot(1.0, tan)
    along = (rows - centre[0]) * cos + (cols - centre[1]) * sin
    across = (cols - centre[1]) * cos - (rows - centre[0]) * sin
    rod = ndtr(across + 7.0) - ndtr(across - 7.0)
    level = ROD + (BAND - ROD) * (ndtr(along + 5.0) - ndtr(along - 5.0))
    return BACKDROP - (BACKDROP - level) * rod


def ok_within(track: pd.DataFrame, truth: np.ndarray, tolerance: float) -> float:
    """Fraction of all frames flagged ok and within ``tolerance`` px of the truth."""
    ok = (track["quality"] == "ok").to_numpy()
    return float(np.mean(ok & (np.abs(track["z_px"].to_numpy() - truth) <= tolerance)))


FRAMES, SPEED = 300, 0.7  # px/frame down


@pytest.mark.parametrize(
    ("drift_px", "tilt_deg"),
    [(9.0, 0.0), (-11.0, 0.0), (0.0, 2.5)],
    ids=["sideways", "sideways-left", "tilted-release"],
)
def test_a_drop_drifting_sideways_is_followed(
    tmp_path: Path, drift_px: float, tilt_deg: float
) -> None:
    """A band drifting ``drift_px`` sideways over the record, or falling along a rod tilted by
    ``tilt_deg`` (2.5 degrees: 9 px over its 209 px): the columns follow it, and 95 % of the
    frames stay within 0.02 px of the truth (fixed columns kept 0-70 %)."""
    tan = np.tan(np.radians(tilt_deg))

    def layers(k, rows, cols):
        row = 30.0 + SPEED * k
        return rod_and_band(
            rows, cols, (row, 44.0 + drift_px * k / (FRAMES - 1) + tan * (row - 30.0)), tilt_deg
        )

    video = write_video(tmp_path / "drift.cih", layers, (FRAMES, 260, 96), noise=8.0)
    tracked = lock_and_track(video, 0.04)
    truth = 30.0 + SPEED * np.arange(FRAMES)
    assert ok_within(tracked.track, truth, 0.02) >= 0.95
    assert tracked.lateral[-1] == pytest.approx(drift_px + tan * SPEED * (FRAMES - 1), abs=0.1)


def test_a_clean_anti_aliased_edge_is_never_lost(tmp_path: Path) -> None:
    """One sharp edge (each pixel's coverage of it, no optical blur) moving 0.137 px/frame
    through every sub-pixel phase, white noise only: at most 1 % of the frames flagged (the
    residual baseline blind to the phase flagged 6 %, every frame with the edge mid-pixel)."""
    frames, speed = 900, 0.137

    def layers(k, rows, cols):
        across = ndtr(cols - 20.0) - ndtr(cols - 76.0)
        return 600.0 + 1500.0 * np.clip(rows + 0.5 - (40.0 + speed * k), 0.0, 1.0) * across

    tracked = lock_and_track(
        write_video(tmp_path / "edge.cih", layers, (frames, 220, 96), 6.0), 0.04
    )
    lost = (tracked.track["quality"] != "ok").mean()
    assert lost <= 0.01
    assert ok_within(tracked.track, 40.0 + speed * np.arange(frames), 0.02) >= 0.99 - lost


def _dim_video(path: Path, noise: float) -> Path:
    """An 8-bit video: a band 10 px tall and 14 wide, 30 levels above a background of 60,
    falling 133 px over 300 frames, with white noise of ``noise`` levels."""
    rng = np.random.default_rng(1)
    rows, cols = np.mgrid[0:200, 0:96].astype(float)
    across = ndtr(cols - 40.0) - ndtr(cols - 54.0)
    frames = []
    for k in range(FRAMES):
        centre = 30.0 + 133.0 * k / (FRAMES - 1)
        down = ndtr(rows - (centre - 5.0)) - ndtr(rows - (centre + 5.0))
        frames.append(60.0 + 30.0 * down * across + rng.normal(0.0, noise, rows.shape))
    video = np.clip(np.rint(np.stack(frames)), 0, 255).astype(np.uint8)
    photron.write_video(path, [video], color_bit=8, frame_rate=30000.0, shutter_s=2e-5)
    return path


def test_a_dim_8_bit_band_is_tracked(tmp_path: Path) -> None:
    """30 levels of contrast in noise of 2: no single pixel's change stands out, the mean over
    the band's width does (it was refused: "nothing in view moves")."""
    tracked = lock_and_track(_dim_video(tmp_path / "dim.cih", 2.0), 0.04)
    truth = 30.0 + 133.0 * np.arange(FRAMES) / (FRAMES - 1)
    error = tracked.track["z_px"].to_numpy() - truth
    assert (tracked.track["quality"] == "ok").mean() >= 0.95
    assert np.sqrt(np.nanmean(error**2)) < 0.1


def test_a_band_lost_in_noise_is_refused_with_its_signal_to_noise(tmp_path: Path) -> None:
    """In noise of 6 levels the band's change is refused, saying how far it stands out of the
    noise and what would help."""
    video = _dim_video(tmp_path / "noisy.cih", 6.0)
    with pytest.raises(
        TrackingError,
        match=r"noisy.cih: nothing in view moves above the noise .*\(the strongest "
        r"change is \d\.\d noise levels, 8 needed .*more contrast \(light, exposure\) or less "
        r"noise",
    ):
        lock_and_track(video, 0.04)


def test_camera_shake_is_measured_on_the_static_bed_and_taken_out(tmp_path: Path) -> None:
    """The whole picture (bed surface, a rim, the band) rings by up to 2.2 px after frame 150
    and settles before the end: z is corrected by the shake of the bed's edge, which the
    marker never crosses (it went into z: 161 of 300 frames within 0.02 px)."""
    frames = np.arange(FRAMES)
    after = np.clip(frames - 150.0, 0.0, None)
    shake = np.where(
        frames > 150, 2.5 * np.sin(2 * np.pi * after / 23.0) * np.exp(-after / 40.0), 0.0
    )

    def layers(k, rows, cols):
        r = rows - shake[k]
        rim = 600.0 * ndtr(r - 12.0) * (ndtr(cols - 66.0) - ndtr(cols - 90.0))
        falling = ndtr(r - 35.0 - 0.5 * k) - ndtr(r - 45.0 - 0.5 * k)
        return (
            600.0
            + 1200.0 * ndtr(r - 230.0)
            + rim
            + 800.0 * falling * (ndtr(cols - 40.0) - ndtr(cols - 54.0))
        )

    tracked = lock_and_track(
        write_video(tmp_path / "shake.cih", layers, (FRAMES, 260, 96), 6.0), 0.04
    )
    assert ok_within(tracked.track, 40.0 + 0.5 * frames, 0.02) >= 0.95
    assert np.abs(tracked.shake - shake).max() < 0.05


def test_a_band_half_above_the_frame_is_found_where_it_is_in_view(tmp_path: Path) -> None:
    """A band 10 px tall centred on the frame's top row in frame 0, falling 1 px/frame: its
    lower edge alone is not the marker (it was tracked as one, 5 px off in every frame). It is
    looked for again 1/8 into the record, found whole, and tracked from there; the frames with
    it cut by the top are flagged, never 5 px off."""

    def layers(k, rows, cols):
        down = ndtr(rows - (k - 5.0)) - ndtr(rows - (k + 5.0))
        return 600.0 + 800.0 * down * (ndtr(cols - 40.0) - ndtr(cols - 54.0))

    video = write_video(tmp_path / "late.cih", layers, (120, 200, 96), 4.0)
    tracked = lock_and_track(video, 0.04)
    assert tracked.lock.frame == 14 and str(tracked.lock).startswith("locked in frame 14 on")
    assert ok_within(tracked.track, np.arange(120.0), 0.02) >= 0.9
    ok = tracked.track["quality"] == "ok"
    assert (np.abs(tracked.track["z_px"][ok] - np.arange(120.0)[ok]) < 0.02).all()


def test_the_reference_frame_chosen_on_the_command_line(tmp_path: Path) -> None:
    """``--reference-frame`` locks where it is told, and the summary line says so; a frame
    outside the record is refused in one line, exit 2."""

    def layers(k, rows, cols):
        down = ndtr(rows - (k - 5.0)) - ndtr(rows - (k + 5.0))
        return 600.0 + 800.0 * down * (ndtr(cols - 20.0) - ndtr(cols - 34.0))

    video = write_video(tmp_path / "r.cih", layers, (60, 100, 56), 4.0)
    out = tmp_path / "r.csv"
    done = run_cli(
        "track", str(video), "--cm-per-px", "0.04", "--reference-frame", "30", "-o", str(out)
    )
    assert done.returncode == 0 and "; locked in frame 30 on rows 2" in done.stdout, done.stderr
    refused = run_cli(
        "track", str(video), "--cm-per-px", "0.04", "--reference-frame", "60", "-o", str(out)
    )
    assert refused.returncode == 2 and refused.stderr.count("\n") == 1, refused.stderr
    assert "r.cih: --reference-frame 60 is not one of its 60 frames" in refused.stderr
