"""Sub-pixel vertical position of a rigid marker in every frame of a high-speed video.

The method assumes only that the marker (our rod's painted band, a ball, the top of an
intruder) keeps its look while it moves mostly vertically:

1. In a reference frame, find the rows where the image has vertical structure (the marker's
   edges) and the columns that carry it; weight the columns by their contrast (a matched
   filter) so each frame becomes one row profile, reading only those columns.
2. Locate the marker's profile in every frame by normalised cross-correlation: an integer peak
   with a parabolic refinement. The correlation also says whether the marker is there at all.
3. Build a super-resolved template by stacking the frames' profiles at their estimated
   sub-pixel positions, then refine every position by Gauss-Newton least squares against it,
   with a free offset and gain per frame (flicker does not bias the position). Repeat once.

Frames where the match is poor, or where the marker leaves the region of interest, are flagged
in ``quality`` and their position is left empty, never filled in.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import fft as sp_fft

from granular_impact.analysis.config import TrackerConfig
from granular_impact.io import memory
from granular_impact.io.outputs import staged_directory, write_csv
from granular_impact.io.photron import Video
from granular_impact.io.runs import read_runs
from granular_impact.pipeline.workers import map_runs

#: Rows kept beyond the outermost marker edge in the template window: covers the optical blur.
EDGE_PAD_PX = 3
#: Column weights below this fraction of the strongest are dropped (and those columns not read).
MIN_WEIGHT = 0.15
#: Rows a region of interest needs at least: the marker's two edges and their padding.
MIN_ROI_ROWS = 2 * EDGE_PAD_PX + 2
#: Peak memory of tracking one video, per byte of its row profiles (frames x rows float64): the
#: profiles, their correlations with the template and the refinement's work arrays.
PEAK_PER_PROFILE_BYTE = 8
TRACK_COLUMNS = ["frame", "t_s", "z_px", "z_cm", "quality"]


class TrackingError(ValueError):
    """A video in which no marker can be tracked; the message names the file."""


@dataclass(frozen=True)
class Roi:
    """Rows and columns of the frame to analyse (half-open, in pixels)."""

    row_start: int
    row_stop: int
    col_start: int
    col_stop: int

    @classmethod
    def parse(cls, text: str) -> Roi:
        """``'r0:r1,c0:c1'`` as on the command line."""
        try:
            rows, cols = text.split(",")
            r0, r1 = (int(v) for v in rows.split(":"))
            c0, c1 = (int(v) for v in cols.split(":"))
        except ValueError:
            raise ValueError(f"--roi {text!r}: expected 'row0:row1,col0:col1'") from None
        return cls(r0, r1, c0, c1)

    def check(self, height: int, width: int, where: str) -> None:
        """Refuse a region outside the frame, or too short to hold the marker and its edges."""
        ok = 0 <= self.row_start < self.row_stop <= height and 0 <= self.col_start < self.col_stop
        if not ok or self.col_stop > width:
            raise TrackingError(
                f"{where}: region of interest {self} is outside the {height} x {width} frame"
            )
        if self.row_stop - self.row_start < MIN_ROI_ROWS:
            raise TrackingError(
                f"{where}: region of interest {self} has {self.row_stop - self.row_start} rows; "
                f"the marker and its edges need at least {MIN_ROI_ROWS}"
            )


@dataclass(frozen=True)
class Marker:
    """What the tracker locked onto, in region-of-interest coordinates."""

    window: tuple[int, int]  # rows of the marker in the reference frame
    col_start: int  # first column read
    weights: np.ndarray  # per column from col_start


def _auto_roi(video: Video) -> Roi:
    """The whole frame: the tracker itself finds where the marker is."""
    return Roi(0, video.header.height, 0, video.header.width)


def find_marker(frame: np.ndarray, where: str) -> Marker:
    """Rows with vertical structure and the contrast-weighted columns that carry it."""
    image = frame.astype(float)
    grad = np.diff(image, axis=0)
    energy = np.convolve((grad**2).sum(axis=1), np.ones(3) / 3.0, mode="same")
    floor = np.median(energy)
    peak = energy.max()
    if not peak > 4.0 * floor + 1e-12:
        raise TrackingError(
            f"{where}: no marker found (the reference frame has no vertical "
            f"structure above the noise)"
        )
    strong = np.flatnonzero(energy > floor + 0.25 * (peak - floor))
    top = max(int(strong[0]) - EDGE_PAD_PX, 0)
    bottom = min(int(strong[-1]) + 1 + EDGE_PAD_PX, image.shape[0])
    inside = grad[top : bottom - 1]
    noise = np.median(grad**2, axis=0) * inside.shape[0]
    contrast = np.sqrt(np.clip((inside**2).sum(axis=0) - noise, 0.0, None))
    reference = inside @ contrast
    signs = np.sign(inside.T @ reference)
    weights = contrast * np.where(signs == 0, 1.0, signs)
    keep = np.flatnonzero(np.abs(weights) >= MIN_WEIGHT * np.abs(weights).max())
    c0, c1 = int(keep[0]), int(keep[-1]) + 1
    w = weights[c0:c1]
    return Marker((top, bottom), c0, w / np.abs(w).sum())


def row_profiles(video: Video, roi: Roi, marker: Marker, chunk: int) -> np.ndarray:
    """(frames, rows) matched-filter profiles, reading only the marker's columns.

    The column range is widened to even bounds (zero weight) so that 12-bit packed pairs are
    unpacked whole, straight into floats, with no copy to select columns.
    """
    first = roi.col_start + marker.col_start
    start = first - first % 2
    stop = min(first + marker.weights.size + (first + marker.weights.size) % 2, roi.col_stop)
    weights = np.zeros(stop - start, dtype=np.float32)
    weights[first - start : first - start + marker.weights.size] = marker.weights
    rows = slice(roi.row_start, roi.row_stop)
    out = np.empty((len(video), roi.row_stop - roi.row_start))
    for at, block in video.iter_chunks(chunk, rows=rows, cols=slice(start, stop), dtype=np.float32):
        out[at : at + len(block)] = block @ weights
    return out


def _correlate(profiles: np.ndarray, template: np.ndarray) -> np.ndarray:
    """Cross-correlation (frames, shifts) of a zero-mean template along each profile (FFT)."""
    n = template.size
    t = (template - template.mean()).astype(np.float32)
    size = 1 << int(np.ceil(np.log2(profiles.shape[1] + n - 1)))
    spectrum = sp_fft.rfft(profiles.astype(np.float32), size, axis=1)
    spectrum *= np.conj(sp_fft.rfft(t, size))
    return sp_fft.irfft(spectrum, size, axis=1)[:, : profiles.shape[1] - n + 1]


def _match(profiles: np.ndarray, template: np.ndarray, best: np.ndarray) -> np.ndarray:
    """Normalised correlation of the template with each frame's window at offset ``best``."""
    windows = np.take_along_axis(profiles, best[:, None] + np.arange(template.size), axis=1)
    windows = windows - windows.mean(axis=1, keepdims=True)
    t = template - template.mean()
    norm = np.sqrt((windows * windows).sum(axis=1) * np.sum(t * t))
    return (windows @ t) / np.maximum(norm, 1e-300)


def coarse_positions(profiles: np.ndarray, window: tuple[int, int]) -> tuple[np.ndarray, ...]:
    """Shift of the reference window in each frame (px), its match, and an edge flag.

    The peak of the plain correlation (a zero-mean template ignores the background level) is
    refined by a parabola; the normalised correlation is computed at the peak only, to judge
    whether the marker is there at all.
    """
    top, bottom = window
    template = profiles[0, top:bottom]
    corr = _correlate(profiles, template)
    best = np.argmax(corr, axis=1)
    rows = np.arange(len(profiles))
    inner = (best > 0) & (best < corr.shape[1] - 1)
    peak = corr[rows, best]
    left = corr[rows, np.clip(best - 1, 0, None)]
    right = corr[rows, np.clip(best + 1, None, corr.shape[1] - 1)]
    curvature = left - 2.0 * peak + right
    concave = inner & (curvature < 0)
    offset = np.where(concave, 0.5 * (left - right) / np.where(concave, curvature, -1.0), 0.0)
    return best + offset - top, _match(profiles, template, best), ~inner


@dataclass(frozen=True)
class Template:
    """The marker's profile on a fine grid of positions relative to the reference frame."""

    start: float
    step: float
    values: np.ndarray
    slope: np.ndarray

    def __call__(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        x = np.clip((u - self.start) / self.step, 0.0, self.values.size - 1.000001)
        i = x.astype(np.intp)
        f = x - i
        value = self.values[i] * (1 - f) + self.values[i + 1] * f
        slope = self.slope[i] * (1 - f) + self.slope[i + 1] * f
        return value, slope

    @property
    def centre(self) -> float:
        """Centroid of the squared slope: the centre of a symmetric marker, edges weighted."""
        u = self.start + self.step * np.arange(self.values.size)
        w = self.slope**2
        return float(np.sum(u * w) / np.sum(w))


def _frame_rows(shift: np.ndarray, window: tuple[int, int], height: int) -> tuple[np.ndarray, ...]:
    """Integer rows around the marker in each frame, and whether they left the profile."""
    top, bottom = window
    rows = np.rint(shift)[:, None].astype(np.intp) + np.arange(top, bottom)[None, :]
    clipped = (rows[:, 0] < 0) | (rows[:, -1] >= height)
    return np.clip(rows, 0, height - 1), clipped


def build_template(
    profiles: np.ndarray,
    shift: np.ndarray,
    good: np.ndarray,
    window: tuple[int, int],
    step: float,
    cutoff: float,
) -> Template:
    """Stack good frames at their sub-pixel positions into a fine-grid mean profile.

    Frames are weighted so that every sub-pixel phase counts equally: a marker at rest gives
    thousands of frames at one phase, and letting them dominate their bins would lock the
    template (and so the positions) to the first estimate's bias at that phase. Each bin's mean
    sits at the weighted mean position of its samples rather than at the bin centre.
    """
    d = shift[good]
    phase_bins = int(round(1.0 / step))
    phase = np.floor(np.mod(d, 1.0) * phase_bins).astype(np.intp) % phase_bins
    weight = 1.0 / np.bincount(phase, minlength=phase_bins)[phase]
    rows, _ = _frame_rows(d, window, profiles.shape[1])
    u = (rows - d[:, None]).ravel()
    values = np.take_along_axis(profiles[good], rows, axis=1).ravel()
    w = np.repeat(weight, rows.shape[1])
    start = window[0] - 1.0
    bins = int(np.ceil((window[1] - window[0] + 2.0) / step)) + 1
    index = np.clip(np.rint((u - start) / step).astype(np.intp), 0, bins - 1)
    total = np.bincount(index, w, minlength=bins)
    filled = total > 0
    mean_u = np.bincount(index, w * u, minlength=bins)[filled] / total[filled]
    mean_v = np.bincount(index, w * values, minlength=bins)[filled] / total[filled]
    grid = start + step * np.arange(bins)
    regular = _band_limit(np.interp(grid, mean_u, mean_v), step, cutoff)
    return Template(start, step, regular, np.gradient(regular, step))


def _band_limit(values: np.ndarray, step: float, cutoff: float) -> np.ndarray:
    """Remove spatial frequencies above ``cutoff`` (cycles/px) from a fine-grid profile.

    A template learned from the frames themselves can absorb a periodic, one-pixel bias of the
    positions it was stacked with; that distortion lives near 1 cycle/px and above, where the
    optics leave no signal, so cutting it lets successive rounds shed the bias. The linear trend
    between the ends is taken out first so that the FFT sees no jump.
    """
    ramp = np.linspace(values[0], values[-1], values.size)
    spectrum = np.fft.rfft(values - ramp)
    spectrum[np.fft.rfftfreq(values.size, step) > cutoff] = 0.0
    return np.fft.irfft(spectrum, values.size) + ramp


def refine_positions(
    profiles: np.ndarray,
    shift: np.ndarray,
    template: Template,
    window: tuple[int, int],
    iterations: int = 4,
) -> tuple[np.ndarray, ...]:
    """Gauss-Newton fit of p(r) = a + b T(r - d) per frame (all frames at once).

    Returns the shift d, the gain b, the size of the last shift update and whether the frame's
    rows left the profile.
    """
    top, bottom = window
    inner = (top + 1, bottom - 1)  # stay inside the template grid while d moves sub-pixel
    rows, clipped = _frame_rows(shift, inner, profiles.shape[1])
    data = np.take_along_axis(profiles, rows, axis=1)
    d = shift.copy()
    offset = np.zeros_like(d)
    gain = np.ones_like(d)
    step = np.zeros_like(d)
    count = float(rows.shape[1])
    for _ in range(iterations):
        value, slope = template(rows - d[:, None])
        residual = data - offset[:, None] - gain[:, None] * value
        # Normal equations of the columns (1, T, -b T') written out: cheaper than einsum.
        bs = -gain[:, None] * slope
        s_t, s_s = value.sum(axis=1), bs.sum(axis=1)
        normal = np.empty((len(d), 3, 3))
        normal[:, 0, 0] = count
        normal[:, 0, 1] = normal[:, 1, 0] = s_t
        normal[:, 0, 2] = normal[:, 2, 0] = s_s
        normal[:, 1, 1] = (value * value).sum(axis=1)
        normal[:, 1, 2] = normal[:, 2, 1] = (value * bs).sum(axis=1)
        normal[:, 2, 2] = (bs * bs).sum(axis=1)
        rhs = np.stack(
            [residual.sum(axis=1), (value * residual).sum(axis=1), (bs * residual).sum(axis=1)],
            axis=1,
        )
        delta = np.linalg.solve(normal, rhs[..., None])[..., 0]
        offset += delta[:, 0]
        gain += delta[:, 1]
        step = np.clip(delta[:, 2], -0.5, 0.5)
        d += step
    return d, gain, np.abs(step), clipped


def track_video(
    path: str | Path,
    cm_per_px: float,
    roi: Roi | None = None,
    settings: TrackerConfig = TrackerConfig(),
) -> pd.DataFrame:
    """The sub-pixel vertical position of the marker in every frame of one video.

    Parameters
    ----------
    path
        The video's ``.cih`` or ``.cihx`` header.
    cm_per_px
        Image scale.
    roi
        Region to analyse; default the whole frame.
    settings
        The tracker's knobs (``tracking.method`` in params.yaml).

    Returns
    -------
    pandas.DataFrame
        ``frame, t_s, z_px, z_cm, quality``: t from the header's trigger frame, z downward in
        frame rows, quality ``ok``, ``lost`` (poor or wrong match) or ``edge`` (the marker left
        the region); flagged frames have no position.

    Raises
    ------
    TrackingError
        No marker can be found, or it matches in fewer than two frames.
    PhotronError
        The video cannot be read.
    """
    video = Video(path)
    header = video.header
    where = str(header.header_path)
    roi = roi or _auto_roi(video)
    roi.check(header.height, header.width, where)
    rows = roi.row_stop - roi.row_start
    memory.check(PEAK_PER_PROFILE_BYTE * 8 * len(video) * rows, f"{where}: tracking", TrackingError)
    reference = video.read(
        frames=slice(0, 1),
        rows=slice(roi.row_start, roi.row_stop),
        cols=slice(roi.col_start, roi.col_stop),
    )[0]
    marker = find_marker(reference, where)
    profiles = row_profiles(video, roi, marker, settings.chunk_frames)
    shift, match, at_edge = coarse_positions(profiles, marker.window)
    found = (match >= settings.lost_correlation) & ~at_edge
    if found.sum() < 2:
        raise TrackingError(f"{where}: the marker matches in fewer than two frames")
    d = shift
    for _ in range(settings.rounds):
        template = build_template(
            profiles,
            d,
            found,
            marker.window,
            settings.template_step_px,
            settings.cutoff_cycles_per_px,
        )
        d, gain, last_step, clipped = refine_positions(profiles, d, template, marker.window)
    quality = np.full(len(d), "ok", dtype=object)
    # A true match reproduces the template at about its own contrast; a noise peak does not.
    quality[(gain < 0.5) | (gain > 2.0) | (last_step > 0.05)] = "lost"
    quality[~found] = "lost"
    quality[clipped | at_edge] = "edge"
    z_px = np.where(quality == "ok", roi.row_start + template.centre + d, np.nan)
    frames = np.arange(len(d))
    return pd.DataFrame(
        {
            "frame": frames,
            "t_s": (frames - header.trigger_frame) / header.frame_rate,
            "z_px": z_px,
            "z_cm": z_px * cm_per_px,
            "quality": quality,
        }
    )


def _track_run(job: tuple[str, Path, float], settings: TrackerConfig, out_dir: Path) -> dict:
    """Track one run's video into ``out_dir/<run>.csv``; return its quality counts."""
    run_id, video, cm_per_px = job
    track = track_video(video, cm_per_px, settings=settings)
    write_csv(track, out_dir / f"{run_id}.csv")
    counts = track["quality"].value_counts()
    return {
        "run": run_id,
        "frames": len(track),
        **{q: int(counts.get(q, 0)) for q in ("ok", "lost", "edge")},
    }


def track_campaign(
    raw_dir: str | Path,
    tracks_dir: str | Path,
    settings: TrackerConfig,
    workers: int,
    scheduler_address: str | None = None,
) -> pd.DataFrame:
    """``track_video`` for every run of a raw folder, spread over workers.

    Parameters
    ----------
    raw_dir
        Folder with ``runs.csv`` (columns ``run, video, cm_per_px``) and the videos it lists.
    tracks_dir
        Output folder: ``<run>.csv`` per run and ``summary.csv``; it appears complete or not at
        all.
    settings
        The tracker's knobs.
    workers
        Local worker processes (1: in this process).
    scheduler_address
        A running Dask scheduler to use instead of local workers.

    Returns
    -------
    pandas.DataFrame
        One row per run: frames and the counts of ``ok``, ``lost`` and ``edge`` frames.
    """
    raw_dir = Path(raw_dir)
    runs = read_runs(raw_dir / "runs.csv", ("video", "cm_per_px"))
    jobs = [(r.run, raw_dir / r.video, float(r.cm_per_px)) for r in runs.itertuples()]
    for run_id, video, _ in jobs:
        if not video.exists():
            raise TrackingError(
                f"{raw_dir / 'runs.csv'}: run {run_id!r} lists {video}, which does not exist"
            )
    with staged_directory(tracks_dir, inputs=(raw_dir,)) as out:
        work = partial(_track_run, settings=settings, out_dir=out)
        rows = map_runs(
            work, jobs, workers=workers, desc="track", scheduler_address=scheduler_address
        )
        summary = pd.DataFrame(rows)
        write_csv(summary, out / "summary.csv")
    return summary
