"""Sub-pixel vertical position of a rigid marker in every frame of a high-speed video.

The method assumes only that the marker (our rod's painted band, a ball, the top of an
intruder) keeps its look while it moves mostly vertically:

1. In a reference frame, find the rows where the image has vertical structure (the marker's
   edges) and the columns that carry it; weight the columns by their contrast (a matched
   filter) so each frame becomes one row profile, reading only those columns; a marker that
   drifts sideways is followed, its columns moved with it frame by frame.
2. Locate the marker's profile in every frame by normalised cross-correlation: an integer peak
   with a parabolic refinement. The correlation also says whether the marker is there at all.
3. Build a super-resolved template by stacking the frames' profiles at their estimated
   sub-pixel positions, then refine every position by Gauss-Newton least squares against it,
   with a free offset and gain per frame (flicker does not bias the position). Repeat once.
4. Where the camera shakes (by more than SHAKE_MIN_PX), take out of every position the shift
   of a static edge the marker never crosses (a bed surface, a rim).

Frames where the match is poor, or where the marker leaves the region of interest, are flagged
in ``quality`` and their position is left empty, never filled in.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from numpy.lib.stride_tricks import as_strided
from scipy import fft as sp_fft
from scipy import interpolate, ndimage

from granular_impact.analysis.config import TrackerConfig
from granular_impact.analysis.continuity import resume_offset, runs
from granular_impact.io import memory
from granular_impact.io.photron import Video

#: Rows kept beyond the outermost marker edge in the template window: covers the optical blur.
EDGE_PAD_PX = 3
#: Column weights below this fraction of the strongest are dropped (and those columns not read).
MIN_WEIGHT = 0.15
#: A structure is moving if its edges fade from their first place by this many noise levels.
MOTION_SNR = 8.0
#: ... and by at least this fraction of the strongest moving edge (noise blobs stay out).
MOTION_FRACTION = 0.25
#: Columns a dim marker's moving edges are averaged over when no pixel stands out (an 8-bit band
#: 30 levels above its background does not): a band or rod is wider than this.
DIM_COLUMNS = 15
#: Moving edges closer than this (px) belong to one marker: the two edges of a band, a ball.
MERGE_GAP_PX = 12
#: Window variance floor, as a fraction of the template's, in the normalised correlation.
FLAT_FRACTION = 0.01
#: A pixel this many noise levels off its 3 x 3 median at both ends of the record is defective.
DEFECT_SNR = 8.0
#: Frames in the median that stands for the end of the record.
LAST_FRAMES = 9
#: Rows a region of interest needs at least: the marker's two edges and their padding.
MIN_ROI_ROWS = 2 * EDGE_PAD_PX + 2
#: Peak memory of tracking one video, per byte of its row profiles (frames x rows float64): the
#: profiles, their plain and normalised correlations with the template, the path's running
#: totals and the refinement's work arrays.
PEAK_PER_PROFILE_BYTE = 12
TRACK_COLUMNS = ["frame", "t_s", "z_px", "z_cm", "quality", "match", "residual"]
#: A track whose positions span less than this (px) has locked onto something static.
STATIC_PX = 0.5
#: Running percentile (the median) of the residuals over this many frames: a clean frame's.
CLEAN_PERCENTILE = 50
CLEAN_WINDOW = 301
#: Sub-pixel phases given their own residual baseline, and the clean frames one needs for it.
PHASE_BINS = 16
MIN_PHASE_FRAMES = 15
#: Without a region, a second structure moving in other columns with at least this fraction of
#: the lock's score, and passing as a marker does (found again far away at a good match: see
#: SHIFTED_PX), leaves the choice to the user: either may be the marker. Grains stirred beside
#: a crater change rather than pass (the paper's sand drops: match 0.74 at 4 px).
RIVAL_FRACTION = 0.5
#: A structure found again in the last frames within this many px of its first place, at this
#: match or better, has shifted (a bed surface rising or settling), not passed: a falling marker
#: moves tens of px over a record (the real ball 32, the virtual bands 116 and more).
SHIFTED_PX = 8
SHIFTED_MATCH = 0.9
#: Columns read beyond the marker's on each side to follow it sideways (a release a few degrees
#: off vertical drifts 6-11 px over a record), and the grid of its column signature's fit.
FOLLOW_PX = 24
LATERAL_STEP_PX = 1.0 / 16.0
#: A marker drifting less than this (px) sideways over the record is read in fixed columns:
#: with 3 degree tilted edges that moves the row by under 0.005 px.
FOLLOW_MIN_PX = 0.1
#: Frames sampled over the record to tell whether the marker drifts sideways.
DRIFT_SAMPLES = 9
#: Camera shake below this (px) is left in z; above it z is corrected by the shake of the
#: strongest static edge (found again SHAKE_PAD_PX or less from its place, clear of the
#: marker's path by as much) across at least MIN_STATIC_COLUMNS columns.
SHAKE_MIN_PX = 0.25
SHAKE_PAD_PX = 6
MIN_STATIC_COLUMNS = 8
#: A static edge's fit misfit above this fraction of its contrast (and far above the frames
#: around it) means something hides it: that frame's shake is unknown, the frame lost.
HIDDEN_FRACTION = 0.02
#: Frames (fractions of the record) the marker is looked for in, in turn, while it is not all
#: in view: a marker entering the frame late, or half above its top at first.
REFERENCE_TRIES = (0.0, 0.125, 0.25, 0.375)
#: Candidates a refusal lists at most, and the rows and columns kept around each in its --roi.
LISTED = 4
ROI_PAD_PX = 8


class TrackingError(ValueError):
    """A video in which no marker can be tracked; the message names the file."""


class NotInViewError(TrackingError):
    """The marker is cut by the frame's edge in the frame it was looked for in."""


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
    defects: tuple[np.ndarray, np.ndarray] = (np.empty(0, np.intp), np.empty(0, np.intp))


@dataclass(frozen=True)
class Candidate:
    """A structure whose edges leave their place in the first frame, in frame coordinates."""

    rows: tuple[int, int]  # half-open, of its moving edges
    cols: tuple[int, int]  # half-open
    score: float  # its strongest moving edge, in noise levels
    travel_px: float  # where its first-frame look is found in the last frames, minus its place
    match: float  # the normalised correlation there

    def __str__(self) -> str:
        (r0, r1), (c0, c1) = self.rows, self.cols
        return (
            f"rows {r0}-{r1 - 1}, columns {c0}-{c1 - 1} (score {self.score:.0f}, at the end "
            f"{self.travel_px:+.0f} px at match {self.match:.2f})"
        )

    def overlaps(self, other: Candidate, axis: int) -> bool:
        """Whether the two share a row (axis 0) or a column (axis 1)."""
        (a0, a1), (b0, b1) = (self.rows, other.rows) if axis == 0 else (self.cols, other.cols)
        return a0 < b1 and b0 < a1


@dataclass(frozen=True)
class Lock:
    """What the tracker locked onto, and the strongest other moving structure in the region."""

    chosen: Candidate
    runner_up: Candidate | None
    frame: int = 0  # the reference frame it locked in

    def __str__(self) -> str:
        at = f" in frame {self.frame}" if self.frame else ""
        if self.runner_up is None:
            return f"locked{at} on {self.chosen}, no runner-up"
        ratio = self.runner_up.score / max(self.chosen.score, 1e-12)
        return f"locked{at} on {self.chosen}; runner-up {self.runner_up}, {ratio:.2f} of its score"


def defective_pixels(first: np.ndarray, last: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of pixels that stick out above (hot) or below (dead) all eight of their
    neighbours at both ends of the record: a marker passing over them would take them for a
    change of its own look. An edge's corner pixel lies between its neighbours and is kept."""
    ring = np.ones((3, 3), dtype=bool)
    ring[1, 1] = False
    spikes = []
    for image in (first, last):
        image = image.astype(float)
        deviation = image - ndimage.median_filter(image, size=3, mode="nearest")
        # Never below one level: a clipped (saturated) region has no noise to measure.
        noise = max(1.4826 * float(np.median(np.abs(deviation))), 1.0)
        # "mirror" leaves the pixel itself out of its neighbours at the frame's border too.
        above = image - ndimage.maximum_filter(image, footprint=ring, mode="mirror")
        below = ndimage.minimum_filter(image, footprint=ring, mode="mirror") - image
        spikes.append(np.maximum(above, below) > DEFECT_SNR * noise)
    return np.nonzero(spikes[0] & spikes[1])


def _auto_roi(video: Video) -> Roi:
    """The whole frame: the tracker itself finds where the marker is."""
    return Roi(0, video.header.height, 0, video.header.width)


def _vertical_gradient(image: np.ndarray) -> np.ndarray:
    return np.diff(image.astype(float), axis=0)


def moving_structure(
    first: np.ndarray, last: np.ndarray, columns: int = 3
) -> tuple[np.ndarray, float]:
    """Vertical structure of the first frame that is gone from the same place at the end.

    ``last`` (a median of the last frames, so that passing ejecta vanish) is matched to the first
    frame's overall brightness first: flickering lights change the gain of the whole picture.
    What stays in place (a bed surface, a container rim, a ruler, text, fixed-pattern noise,
    vignetting) cancels; a moving marker leaves its edges at their first position. Returns the
    map (rows - 1, cols), averaged over ``columns``, and its noise level.
    """
    gain = np.median(first) / max(float(np.median(last)), 1e-12)
    g_first = np.abs(_vertical_gradient(first))
    g_last = np.abs(_vertical_gradient(last * gain))
    difference = g_first - g_last
    noise = 1.4826 * float(np.median(np.abs(difference - np.median(difference))))
    span = float(np.percentile(first, 99) - np.percentile(first, 1))
    smooth = ndimage.uniform_filter1d(np.clip(difference, 0.0, None), columns, axis=1)
    # The mean over more columns than 3 has proportionally less noise: the same false alarms.
    return smooth, max(noise, 1e-3 * span, 1e-12) * np.sqrt(3.0 / columns)


def _clusters(mask: np.ndarray, gap: int) -> list[tuple[int, int]]:
    """Half-open runs of True in ``mask``, merging runs separated by at most ``gap`` False."""
    on = np.flatnonzero(mask)
    if on.size == 0:
        return []
    breaks = np.flatnonzero(np.diff(on) > gap + 1)
    starts = np.r_[on[0], on[breaks + 1]]
    stops = np.r_[on[breaks], on[-1]] + 1
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def moving_edges(moved: np.ndarray, noise: float) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """Pixels of the ``moved`` map (``moving_structure``) on a moving edge, and the row spans
    (half-open, topmost first) of the structures they form; none where nothing stands out."""
    peak = float(moved.max())
    if not peak > MOTION_SNR * noise:
        return np.zeros(moved.shape, dtype=bool), []
    strong = moved > max(MOTION_SNR * noise, MOTION_FRACTION * peak)
    # A moving edge blurred by the optics covers a few pixels; a lone one is a defect or noise.
    found = [
        (a, b) for a, b in _clusters(strong.any(axis=1), MERGE_GAP_PX) if strong[a:b].sum() >= 4
    ]
    return strong, found


def locate_moving(moved: np.ndarray, noise: float, where: str) -> tuple[int, int, np.ndarray]:
    """Rows (half-open) and columns (bool mask) of the topmost structure of the ``moved`` map
    (``moving_structure``).

    The topmost, because whatever enters the bed from above (a rod's band, a ball, an
    intruder's top) keeps its highest part in view longest. Moving edges at those rows in
    disjoint columns belong to two objects, and which one is meant cannot be told.
    """
    strong, found = moving_edges(moved, noise)
    if not found:
        raise TrackingError(
            f"{where}: nothing in view moves above the noise between the first and the last "
            f"frames (the strongest change is {moved.max() / noise:.1f} noise levels, "
            f"{MOTION_SNR:g} needed over 4 pixels or more, averaged over up to {DIM_COLUMNS} "
            f"columns); a marker there needs more contrast (light, exposure) or less noise, "
            f"or its region given with --roi"
        )
    top, bottom = found[0]
    columns = ndimage.binary_dilation(strong[top:bottom].any(axis=0), iterations=2)
    objects = _clusters(columns, 0)
    if len(objects) > 1:
        spans = ", ".join(f"columns {a}-{b - 1}" for a, b in objects)
        raise TrackingError(
            f"{where}: {len(objects)} objects move in separate columns ({spans}); "
            f"give the marker's region with --roi"
        )
    return top, bottom, columns


def found_again(
    first: np.ndarray, last: np.ndarray, rows: tuple[int, int], cols: tuple[int, int]
) -> tuple[float, float]:
    """Shift (px, down positive) and normalised match of the best place of the first frame's
    structure at ``rows`` (of the gradient, padded by the optics) in the last frames, along
    the mean profile of its columns."""
    top, bottom = max(rows[0] - EDGE_PAD_PX, 0), min(rows[1] + EDGE_PAD_PX + 1, first.shape[0])
    template = first[top:bottom, cols[0] : cols[1]].mean(axis=1)
    profile = last[:, cols[0] : cols[1]].mean(axis=1)[None, :]
    _, ncc = _normalised(profile, template)
    best = int(np.argmax(ncc[0]))
    return float(best - top), float(ncc[0, best])


def _candidate(
    first: np.ndarray,
    last: np.ndarray,
    moved: np.ndarray,
    noise: float,
    rows: tuple[int, int],
    columns: np.ndarray,
) -> Candidate:
    """The structure at ``rows`` and the span of ``columns`` (a mask), in region coordinates."""
    on = np.flatnonzero(columns)
    cols = (int(on[0]), int(on[-1]) + 1)
    score = float(moved[rows[0] : rows[1], cols[0] : cols[1]].max()) / noise
    return Candidate(rows, cols, score, *found_again(first, last, rows, cols))


def moving_candidates(
    first: np.ndarray, last: np.ndarray, moved: np.ndarray, noise: float
) -> list[Candidate]:
    """Every structure of the ``moved`` map above MOTION_SNR noise levels, in region
    coordinates, strongest first.

    Rows closer than MERGE_GAP_PX form one structure, whatever their columns: an edge that
    changed its contrast along a surface (a bed under an intruder's shadow) breaks into pieces
    across the frame, which are one surface, not several objects.
    """
    mask = moved > MOTION_SNR * noise
    found = [
        _candidate(first, last, moved, noise, (a, b), mask[a:b].any(axis=0))
        for a, b in _clusters(mask.any(axis=1), MERGE_GAP_PX)
        if mask[a:b].sum() >= 4
    ]
    return sorted(found, key=lambda c: -c.score)


def locate_strongest(frame: np.ndarray, where: str) -> tuple[int, int, np.ndarray]:
    """Rows and columns of the strongest vertical structure: for a region the user chose."""
    grad = _vertical_gradient(frame)
    energy = np.convolve((grad**2).sum(axis=1), np.ones(3) / 3.0, mode="same")
    floor = np.median(energy)
    peak = energy.max()
    if not peak > 4.0 * floor + 1e-12:
        raise TrackingError(
            f"{where}: no marker found (the region has no vertical structure above the noise)"
        )
    strong = np.flatnonzero(energy > floor + 0.25 * (peak - floor))
    return int(strong[0]), int(strong[-1]) + 1, np.ones(frame.shape[1], dtype=bool)


def marker_from(
    frame: np.ndarray,
    rows: tuple[int, int],
    columns: np.ndarray,
    defects: tuple[np.ndarray, np.ndarray],
) -> Marker:
    """The template window around ``rows`` and contrast-weighted columns within ``columns``."""
    image = frame.astype(float)
    grad = _vertical_gradient(image)
    top = max(rows[0] - EDGE_PAD_PX, 0)
    bottom = min(rows[1] + EDGE_PAD_PX, image.shape[0])
    inside = grad[top : bottom - 1]
    noise = np.median(grad**2, axis=0) * inside.shape[0]
    contrast = np.sqrt(np.clip((inside**2).sum(axis=0) - noise, 0.0, None)) * columns
    reference = inside @ contrast
    signs = np.sign(inside.T @ reference)
    weights = contrast * np.where(signs == 0, 1.0, signs)
    keep = np.flatnonzero(np.abs(weights) >= MIN_WEIGHT * np.abs(weights).max())
    c0, c1 = int(keep[0]), int(keep[-1]) + 1
    w = weights[c0:c1]
    return Marker((top, bottom), c0, w / np.abs(w).sum(), defects)


def _patched(image: np.ndarray, defects: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """A copy of ``image`` with its defective pixels patched (``patch_defects``)."""
    out = image.astype(float, copy=True)
    patch_defects(out, *defects)
    return out


def patch_defects(images: np.ndarray, rows: np.ndarray, cols: np.ndarray) -> None:
    """Replace the pixels (``rows``, ``cols``) of ``images`` (..., rows, columns) in place by the
    interpolation of their eight neighbours that is exact for a product of a row profile and a
    column profile: the row neighbours' mean plus the column's own departure from its row
    neighbours, taken from the rows above and below.

    A band crossing a rod is such a product: the band's level along the rows, the rod's blurred
    edges across the columns. The row neighbours' mean alone, exact only where the columns are
    straight, gave a hot pixel on the rod's flank the rod's occupancy of the next columns: as the
    band's edges passed it, the paper campaign's s = 1 cone read 0.02 px off, 40 m/s^2 in z''.
    This one is off by the product of both profiles' curvatures. Neighbours beyond the image's
    border are mirrored back into it.
    """
    if rows.size == 0:
        return
    height, width = images.shape[-2:]
    up, down = _neighbours(rows, height)
    left, right = _neighbours(cols, width)
    across = 0.5 * (images[..., rows, left] + images[..., rows, right])
    along = 0.5 * (images[..., up, cols] + images[..., down, cols])
    corners = 0.25 * (
        images[..., up, left]
        + images[..., up, right]
        + images[..., down, left]
        + images[..., down, right]
    )
    images[..., rows, cols] = across + along - corners


def _neighbours(index: np.ndarray, size: int) -> tuple[np.ndarray, np.ndarray]:
    """The indices before and after ``index`` along an axis of ``size``, mirrored at its ends."""
    before, after = index - 1, index + 1
    before = np.where(before < 0, after, before)
    after = np.where(after >= size, before, after)
    return np.clip(before, 0, size - 1), np.clip(after, 0, size - 1)


def _read_span(roi: Roi, marker: Marker, margin: int) -> tuple[int, int]:
    """Frame columns (half-open) holding the marker's and ``margin`` more on each side, widened
    to even bounds so that 12-bit packed pairs are unpacked whole, straight into floats."""
    first = roi.col_start + marker.col_start
    start = max(first - margin, roi.col_start)
    start -= start % 2
    stop = min(first + marker.weights.size + margin, roi.col_stop)
    return start, min(stop + stop % 2, roi.col_stop)


def _blocks(
    video: Video,
    roi: Roi,
    marker: Marker,
    span: tuple[int, int],
    chunk: int,
    frames: np.ndarray | None = None,
) -> Iterator[tuple[int, np.ndarray]]:
    """(index of its first frame, float32 block of frames x region rows x ``span`` columns),
    defects patched: every frame in chunks, or one by one the ``frames`` given."""
    start, stop = span
    bad_rows, bad_cols = marker.defects
    bad_cols = bad_cols + roi.col_start - start
    inside = (bad_cols >= 0) & (bad_cols < stop - start)
    bad_rows, bad_cols = bad_rows[inside], bad_cols[inside]
    rows, cols = slice(roi.row_start, roi.row_stop), slice(start, stop)
    if frames is None:
        blocks = video.iter_chunks(chunk, rows=rows, cols=cols, dtype=np.float32)
    else:
        blocks = (
            (i, video.read(slice(k, k + 1), rows, cols, np.float32)) for i, k in enumerate(frames)
        )
    for at, block in blocks:
        patch_defects(block, bad_rows, bad_cols)
        yield at, block


def _shifted_weights(
    roi: Roi, marker: Marker, span: tuple[int, int], lateral: np.ndarray
) -> np.ndarray:
    """(frames, span columns) the marker's column weights moved ``lateral`` px sideways."""
    first = roi.col_start + marker.col_start - span[0]
    cols = np.arange(span[1] - span[0], dtype=float)
    own = first + np.arange(marker.weights.size, dtype=float)
    out = np.empty((lateral.size, cols.size), dtype=np.float32)
    for k, dx in enumerate(lateral):
        out[k] = np.interp(cols - dx, own, marker.weights, left=0.0, right=0.0)
    return out


def row_profiles(
    video: Video, roi: Roi, marker: Marker, chunk: int, lateral: np.ndarray | None = None
) -> np.ndarray:
    """(frames, rows) matched-filter profiles, reading only the marker's columns, moved
    ``lateral`` px sideways in each frame (``lateral_positions``) when given."""
    margin = 0 if lateral is None else int(np.ceil(np.abs(lateral).max())) + 1
    span = _read_span(roi, marker, margin)
    fixed = _shifted_weights(roi, marker, span, np.zeros(1))[0]
    out = np.empty((len(video), roi.row_stop - roi.row_start))
    for at, block in _blocks(video, roi, marker, span, chunk):
        if lateral is None:
            out[at : at + len(block)] = block @ fixed
        else:
            weights = _shifted_weights(roi, marker, span, lateral[at : at + len(block)])
            out[at : at + len(block)] = np.matmul(block, weights[:, :, None])[..., 0]
    return out


def lateral_positions(
    video: Video,
    roi: Roi,
    marker: Marker,
    shift: np.ndarray,
    chunk: int,
    frames: np.ndarray | None = None,
) -> np.ndarray:
    """Sideways shift (px, right positive) of the marker from its first-frame columns in each
    frame (every one, or the ``frames`` given, the first of them frame 0), from its column
    signature at its rows in that frame (``shift``, from the fixed-column profiles).

    A release a little off vertical moves the marker sideways by several px over a record; in
    fixed columns its look then changes, and with it (through tilted edges, or the columns it
    leaves) the measured row.
    """
    span = _read_span(roi, marker, FOLLOW_PX)
    inner = roi.col_start + marker.col_start - span[0]
    window = (
        max(inner - EDGE_PAD_PX, 0),
        min(inner + marker.weights.size + EDGE_PAD_PX, span[1] - span[0]),
    )
    top, bottom = marker.window
    offsets = np.arange(top, bottom)
    out = np.zeros(len(shift))
    reference: np.ndarray | None = None
    for at, block in _blocks(video, roi, marker, span, chunk, frames):
        rows = np.rint(shift[at : at + len(block)])[:, None].astype(np.intp) + offsets
        rows = np.clip(rows, 0, block.shape[1] - 1)
        if reference is None:
            look = block[0, top:bottom] @ _shifted_weights(roi, marker, span, np.zeros(1))[0]
            reference = _column_signatures(block[:1], rows[:1], look)[0].astype(float)
        signature = _column_signatures(block, rows, look).astype(float)
        out[at : at + len(block)] = _fit_shift(signature, reference, window)[0]
    return np.clip(out, -FOLLOW_PX, FOLLOW_PX)


def _column_signatures(block: np.ndarray, rows: np.ndarray, look: np.ndarray) -> np.ndarray:
    """(frames, columns): each column's projection onto the marker's zero-mean row profile
    ``look``, over each frame's marker ``rows`` (frames, window): how much marker it holds."""
    window = np.take_along_axis(block, rows[:, :, None], axis=1)
    return np.einsum("nwc,w->nc", window, (look - look.mean()).astype(np.float32))


def _fit_shift(
    signature: np.ndarray, reference: np.ndarray, window: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """Shift of each frame's ``signature`` (frames, samples) against the first frame's
    ``reference`` over its samples ``window``: the best whole shift of their normalised
    correlation, refined by least squares against a cubic interpolant; and the fit's RMS
    residual."""
    cols = np.arange(reference.size, dtype=float)
    grid = np.arange(0.0, reference.size - 1 + 1e-9, LATERAL_STEP_PX)
    values = interpolate.CubicSpline(cols, reference)(grid)
    template = Template(0.0, LATERAL_STEP_PX, values, np.gradient(values, LATERAL_STEP_PX))
    _, ncc = _normalised(signature, reference[window[0] : window[1]])
    coarse = (np.argmax(ncc, axis=1) - window[0]).astype(float)
    d, _, _, rms, _ = refine_positions(signature, coarse, template, window)
    return d, rms


def _correlate(profiles: np.ndarray, template: np.ndarray) -> np.ndarray:
    """Cross-correlation (frames, shifts) of a zero-mean template along each profile (FFT)."""
    n = template.size
    t = (template - template.mean()).astype(np.float32)
    size = 1 << int(np.ceil(np.log2(profiles.shape[1] + n - 1)))
    spectrum = sp_fft.rfft(profiles.astype(np.float32), size, axis=1)
    spectrum *= np.conj(sp_fft.rfft(t, size))
    return sp_fft.irfft(spectrum, size, axis=1)[:, : profiles.shape[1] - n + 1]


def _normalised(profiles: np.ndarray, template: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Plain and normalised correlation (frames, shifts) of the template along each profile."""
    corr = _correlate(profiles, template)
    n = template.size
    frames, length = profiles.shape
    # Running sums of the values and their squares, after a zero: window sums by differences.
    # In place throughout: these arrays are as large as the video's profiles.
    first, second = np.zeros((2, frames, length + 1), dtype=profiles.dtype)
    np.cumsum(profiles, axis=1, out=first[:, 1:])
    np.multiply(profiles, profiles, out=second[:, 1:])
    np.cumsum(second[:, 1:], axis=1, out=second[:, 1:])
    total = first[:, n:] - first[:, :-n]
    variance = second[:, n:] - second[:, :-n]
    total *= total
    total /= n
    variance -= total
    t = template - template.mean()
    energy = float(t @ t)
    # A window far flatter than the marker (a saturated background) cannot match it.
    np.maximum(variance, FLAT_FRACTION * energy, out=variance)
    variance *= energy
    norm = np.sqrt(variance, out=variance)
    return corr, corr / np.maximum(norm, 1e-300, out=norm)


def continuous_path(score: np.ndarray, start: int, max_step: int) -> np.ndarray:
    """The shift in every frame that maximises the summed score, moving at most ``max_step``
    per frame from ``start`` in the first frame (dynamic programming).

    A static edge that resembles the marker (a bed surface, a rim) may match as well as the
    marker in any one frame; it cannot capture a path that must stay continuous from where the
    marker was found.
    """
    frames, shifts = score.shape
    # Each row padded by max_step unreachable shifts on both sides, so that the reach of every
    # shift is one strided window of the previous row: one reduction per frame, no copies.
    padded = np.full((frames, shifts + 2 * max_step), -np.inf)
    total = padded[:, max_step : max_step + shifts]
    total[0, start] = score[0, start]
    row, item = padded.strides
    window = (frames, 2 * max_step + 1, shifts)
    reach = as_strided(padded, window, (row, item, item), writeable=False)
    for i in range(1, frames):
        np.maximum.reduce(reach[i - 1], axis=0, out=total[i])
        total[i] += score[i]
    path = np.empty(frames, dtype=np.intp)
    path[-1] = int(np.argmax(total[-1]))
    for i in range(frames - 1, 0, -1):
        low = max(int(path[i]) - max_step, 0)
        path[i - 1] = low + int(np.argmax(total[i - 1, low : path[i] + max_step + 1]))
    return path


def coarse_positions(
    profiles: np.ndarray, window: tuple[int, int], max_step: int, reference: int = 0
) -> tuple[np.ndarray, ...]:
    """Shift of the ``reference`` frame's window in each frame (px), its match, and an edge
    flag.

    The frames' best shifts form one continuous path of normalised correlation through the
    window in the reference frame, forward and backward from it; on it, the peak of the plain
    correlation (a zero-mean template ignores the background level) is refined by a parabola.
    """
    top, bottom = window
    template = profiles[reference, top:bottom]
    corr, ncc = _normalised(profiles, template)
    before = continuous_path(ncc[reference::-1], top, max_step)[::-1]
    best = np.concatenate([before[:-1], continuous_path(ncc[reference:], top, max_step)])
    rows = np.arange(len(profiles))
    inner = (best > 0) & (best < corr.shape[1] - 1)
    peak = corr[rows, best]
    left = corr[rows, np.clip(best - 1, 0, None)]
    right = corr[rows, np.clip(best + 1, None, corr.shape[1] - 1)]
    curvature = left - 2.0 * peak + right
    concave = inner & (curvature < 0)
    offset = np.where(concave, 0.5 * (left - right) / np.where(concave, curvature, -1.0), 0.0)
    return best + offset - top, ncc[rows, best], ~inner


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

    Returns the shift d, the gain b, the size of the last shift update, the RMS residual of
    the fit and whether the frame's rows left the profile.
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
        # A frame without the marker drives its gain, and so one column, to zero: a ridge 1e-12
        # of the trace keeps the system solvable and moves nothing measurable elsewhere.
        ridge = 1e-12 * np.trace(normal, axis1=1, axis2=2)
        normal += ridge[:, None, None] * np.eye(3)
        delta = np.linalg.solve(normal, rhs[..., None])[..., 0]
        offset += delta[:, 0]
        gain += delta[:, 1]
        step = np.clip(delta[:, 2], -0.5, 0.5)
        d += step
    rms = np.sqrt(np.mean(residual * residual, axis=1))
    return d, gain, np.abs(step), rms, clipped


@dataclass(frozen=True)
class Tracked:
    """A video's track and what the tracker locked onto: enough to draw or reuse the lock."""

    track: pd.DataFrame
    frame_shape: tuple[int, int]  # (height, width) of the video's frames
    roi: Roi
    marker: Marker
    template: Template
    lock: Lock
    spliced: int  # ok frames flagged lost for resuming away from the motion (``continuing``)
    lateral: np.ndarray  # px per frame the columns moved sideways with the marker (``following``)
    shake: np.ndarray  # px per frame taken out of z: the camera's shake (``_shake``)

    @property
    def travel_px(self) -> float:
        """Span of the tracked positions (px): what moved."""
        z = self.track["z_px"].to_numpy()
        return float(np.ptp(z[np.isfinite(z)])) if np.isfinite(z).any() else 0.0

    @property
    def drift_px(self) -> float:
        """The largest sideways move of the columns with the marker (px, right positive)."""
        return float(self.lateral[np.argmax(np.abs(self.lateral))])

    @property
    def shake_px(self) -> float:
        """The camera's largest shake taken out of z (px): 0 where none was."""
        return float(np.abs(self.shake).max(initial=0.0))

    @property
    def window(self) -> tuple[int, int]:
        """Rows of the marker's template in the reference frame (``lock.frame``), in frame
        coordinates."""
        top, bottom = self.marker.window
        return self.roi.row_start + top, self.roi.row_start + bottom

    @property
    def columns(self) -> tuple[int, int]:
        """Columns the profiles are read from in the first frame, in frame coordinates; in
        later frames they are moved by ``lateral``."""
        first = self.roi.col_start + self.marker.col_start
        return first, first + self.marker.weights.size


def _ends(video: Video, roi: Roi, reference: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """The ``reference`` frame (default the first) and the median of the last frames, inside
    the region of interest."""
    n = len(video)
    count = max(1, min(LAST_FRAMES, n // 3))
    rows = slice(roi.row_start, roi.row_stop)
    cols = slice(roi.col_start, roi.col_stop)
    first = video.read(frames=slice(reference, reference + 1), rows=rows, cols=cols)[0]
    first = first.astype(float)
    last = np.median(video.read(frames=slice(n - count, n), rows=rows, cols=cols), axis=0)
    return first, last


def _shifted(offset: Candidate, roi: Roi) -> Candidate:
    """A candidate of region coordinates in frame coordinates."""
    rows = (offset.rows[0] + roi.row_start, offset.rows[1] + roi.row_start)
    cols = (offset.cols[0] + roi.col_start, offset.cols[1] + roi.col_start)
    return Candidate(rows, cols, offset.score, offset.travel_px, offset.match)


def lock_marker(
    video: Video, roi: Roi, chosen: bool, where: str, reference: int | None = None
) -> tuple[Marker, Lock]:
    """The moving marker in the region and where it locked, in the ``reference`` frame; by
    default the first of the REFERENCE_TRIES frames (fractions of the record) in which it is
    in view, the others tried only while it is not (``NotInViewError``), the refusal naming them."""
    if reference is not None:
        return lock_in_frame(video, roi, chosen, where, reference)
    tries = sorted({int(f * (len(video) - 1)) for f in REFERENCE_TRIES})
    try:
        return lock_in_frame(video, roi, chosen, where, tries[0])
    except NotInViewError as err:
        refusal = err
    for frame in tries[1:]:
        try:
            return lock_in_frame(video, roi, chosen, where, frame)
        except TrackingError:
            continue
    searched = ", ".join(map(str, tries))
    raise TrackingError(
        f"{refusal}; frames {searched} searched, none with a marker all in view "
        f"(--reference-frame picks one)"
    )


def lock_in_frame(
    video: Video, roi: Roi, chosen: bool, where: str, reference: int
) -> tuple[Marker, Lock]:
    """The moving marker in the region, and where it locked, as it is in frame ``reference``;
    in a region the user chose where nothing moves (a still) or several things do, its
    strongest vertical structure. Without a chosen region an ambiguous choice is refused
    (``check_unambiguous``)."""
    first, last = _ends(video, roi, reference)
    defects = defective_pixels(first, last)
    first, last = _patched(first, defects), _patched(last, defects)
    moved, noise = moving_structure(first, last)
    if not moving_edges(moved, noise)[1]:
        # A dim marker: its edges stand out of the noise only averaged over its width.
        moved, noise = moving_structure(first, last, DIM_COLUMNS)
    try:
        rows = locate_moving(moved, noise, where)
    except TrackingError:
        if not chosen:
            raise
        rows = locate_strongest(first, where)
    lock = _candidate(first, last, moved, noise, rows[:2], rows[2])
    others = [
        c for c in moving_candidates(first, last, moved, noise) if not c.overlaps(lock, axis=0)
    ]
    if not chosen:
        check_unambiguous(lock, others, (first, last), where)
    runner_up = _shifted(others[0], roi) if others else None
    marker = marker_from(first, rows[:2], rows[2], defects)
    return marker, Lock(_shifted(lock, roi), runner_up, reference)


def passes(candidate: Candidate) -> bool:
    """Whether a structure moved as a marker does: found again in the last frames, at
    SHIFTED_MATCH or better, SHIFTED_PX or more from its first place."""
    return candidate.match >= SHIFTED_MATCH and abs(candidate.travel_px) >= SHIFTED_PX


def check_unambiguous(
    lock: Candidate, others: list[Candidate], ends: tuple[np.ndarray, np.ndarray], where: str
) -> None:
    """Refuse an automatic lock (in whole-frame coordinates) that may be on the wrong structure:
    one cut by the frame's edge (not fully in view), one that shifted by a few px (a surface
    rising or settling), or one with a rival: a structure moving in other columns with
    RIVAL_FRACTION of its score or more that ``passes``. The message lists the candidates and a
    --roi that picks each."""
    width = ends[0].shape[1]
    rivals = [
        c
        for c in others
        if not c.overlaps(lock, axis=1) and c.score >= RIVAL_FRACTION * lock.score and passes(c)
    ]
    cut = lock.cols[0] == 0 or lock.cols[1] == width or reaches_top(lock, *ends)
    if cut:
        reason = f"the topmost moving structure ({lock}) is cut by the frame's edge (not in view)"
    elif abs(lock.travel_px) < SHIFTED_PX and lock.match >= SHIFTED_MATCH:
        reason = (
            f"the topmost moving structure ({lock}) only shifted: a surface rising or settling, "
            f"not a marker passing"
        )
    elif rivals:
        reason = f"{len(rivals) + 1} structures move in separate columns"
    else:
        return
    listed = sorted([lock, *(rivals or others)], key=lambda c: -c.score)[:LISTED]
    choices = "; ".join(f"{c}: {suggest_roi(c, listed, others + [lock], ends)}" for c in listed)
    raise (NotInViewError if cut else TrackingError)(f"{where}: {reason}; candidates: {choices}")


def reaches_top(lock: Candidate, first: np.ndarray, last: np.ndarray) -> bool:
    """Whether what moved at ``lock`` (region coordinates) extends to the frame's top: its
    edges within the optics' blur of it, or every row above them changed between the reference
    frame and the end (a band whose upper edge is above the frame: its visible half did)."""
    if lock.rows[0] <= EDGE_PAD_PX:
        return True
    above = slice(0, lock.rows[0] - EDGE_PAD_PX)
    beside = np.ones(first.shape[1], dtype=bool)
    beside[slice(*lock.cols)] = False
    # Flicker scales the whole picture; the columns beside show by how much. (The whole
    # frame's median would not: a large bright marker moving away changes it.)
    gain = 1.0
    if beside.any():
        gain = np.median(first[above, beside]) / max(float(np.median(last[above, beside])), 1e-12)
    change = (first - last * gain)[above, slice(*lock.cols)]
    # The change's noise, from the rows' spread along the columns (the marker is one level).
    noise = 1.4826 * float(np.median(np.abs(change - np.median(change, axis=1)[:, None])))
    level = np.abs(change.mean(axis=1))
    # Every row from the top down to the edges: the marker's own part, not something passing.
    return bool(level.min() > MOTION_SNR * noise / np.sqrt(change.shape[1]))


def suggest_roi(
    candidate: Candidate,
    listed: list[Candidate],
    everything: list[Candidate],
    ends: tuple[np.ndarray, np.ndarray],
) -> str:
    """A --roi that locks onto ``candidate`` and on none of the other ``listed`` ones: its
    columns (padded, short of the listed structures beside it), its rows to the frame's bottom,
    or else to the next structure below it. Checked by locking in that region as the tracker
    would; ``'no --roi isolates it'`` when neither does."""
    height, width = ends[0].shape
    c0, c1 = max(candidate.cols[0] - ROI_PAD_PX, 0), min(candidate.cols[1] + ROI_PAD_PX, width)
    r0 = max(candidate.rows[0] - ROI_PAD_PX, 0)
    for other in listed:
        if not other.overlaps(candidate, axis=1):
            if other.cols[1] <= candidate.cols[0]:
                c0 = max(c0, other.cols[1])
            else:
                c1 = min(c1, other.cols[0])
        elif other.rows[1] <= candidate.rows[0]:
            r0 = max(r0, other.rows[1] + 1)
    below = [
        c.rows[0]
        for c in everything
        if c.rows[0] >= candidate.rows[1] and c.overlaps(candidate, axis=1)
    ]
    for r1 in (height, *sorted(below)[:1]):
        roi = Roi(r0, r1, c0, c1)
        if r1 - r0 >= MIN_ROI_ROWS and _locks_on(roi, candidate, ends):
            return f"--roi {r0}:{r1},{c0}:{c1}"
    return "no --roi isolates it"


def _locks_on(roi: Roi, candidate: Candidate, ends: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether the tracker, given ``roi``, locks onto ``candidate`` (whole-frame coordinates)."""
    first, last = (e[roi.row_start : roi.row_stop, roi.col_start : roi.col_stop] for e in ends)
    try:
        top, bottom, _ = locate_moving(*moving_structure(first, last), "")
    except TrackingError:
        return False
    return top + roi.row_start < candidate.rows[1] and candidate.rows[0] < bottom + roi.row_start


def _flag_crossings(rms: np.ndarray, good: np.ndarray, ratio: float, d: np.ndarray) -> np.ndarray:
    """Frames whose fit residual is far above that of the frames around them at the same
    sub-pixel phase of their shift ``d``: something (a thrown-up grain) crossed the marker.

    A clean frame's residual is the noise plus the template's misfit, and the misfit depends on
    the phase: a sharp edge (pixel-wide, as anti-aliasing draws it) has detail above the
    template's band limit, so a frame with the edge mid-pixel fits it 3 times worse than one
    with the edge on a pixel boundary. Each phase (PHASE_BINS of them) has its own baseline:
    the running median of its frames' residuals over about CLEAN_WINDOW frames, which also
    follows the fixed pattern of the pixels under the marker as it moves. A crossing lasts a
    few tens of frames, far fewer than half the window; motion blur or clipping change the
    residual by less than the ratio, and slowly.
    """
    level = np.where(good, rms, np.nan)
    baseline = _running_median(level, CLEAN_WINDOW)
    phase = np.floor(np.mod(d, 1.0) * PHASE_BINS).astype(np.intp) % PHASE_BINS
    for b in range(PHASE_BINS):
        members = phase == b
        if np.count_nonzero(good & members) >= MIN_PHASE_FRAMES:
            window = CLEAN_WINDOW * np.count_nonzero(members) / rms.size
            baseline[members] = _running_median(level[members], int(window))
    return rms > ratio * baseline


def _running_median(level: np.ndarray, window: int) -> np.ndarray:
    """Running median of ``level`` over an odd window of at most ``window`` values, its gaps
    (NaN) filled from their neighbours first."""
    filled = pd.Series(level).interpolate(limit_direction="both").to_numpy()
    size = max(1, min(window, level.size) // 2 * 2 + 1)
    return ndimage.percentile_filter(filled, CLEAN_PERCENTILE, size=size, mode="nearest")


def continuing(d: np.ndarray, ok: np.ndarray, tolerance: float) -> np.ndarray:
    """``ok`` without the stretches of frames that resume after a gap more than ``tolerance``
    px from where the motion on both sides leads (``continuity.resume_offset``): the path
    crossed the gap onto another feature, and those frames stay lost. Each stretch is judged
    against the last frames kept before it."""
    frames = np.arange(d.size, dtype=float)
    keep = ok.copy()
    for start, stop in runs(ok)[1:]:
        before = np.flatnonzero(keep[:start])
        offset = resume_offset(frames, d, before, np.arange(start, stop)) if before.size else 0.0
        if abs(offset) > tolerance:
            keep[start:stop] = False
    return keep


def following(
    video: Video, roi: Roi, marker: Marker, shift: np.ndarray, found: np.ndarray, chunk: int
) -> np.ndarray:
    """How far (px) the marker's columns must move sideways in each frame to follow it: zeros
    when, in DRIFT_SAMPLES frames found over the record, it drifts less than FOLLOW_MIN_PX.
    Frames not ``found`` take their neighbours' value."""
    frames = np.flatnonzero(found)
    if frames.size < 2 or frames[0] != 0:
        return np.zeros(len(video))
    sample = frames[np.unique(np.linspace(0, frames.size - 1, DRIFT_SAMPLES).round().astype(int))]
    drift = lateral_positions(video, roi, marker, shift[sample], chunk, sample)
    if np.abs(drift).max() < FOLLOW_MIN_PX:
        return np.zeros(len(video))
    measured = lateral_positions(video, roi, marker, shift, chunk)
    return np.interp(np.arange(len(video)), frames, measured[frames])


def static_edge(
    first: np.ndarray, last: np.ndarray, path: tuple[int, int]
) -> tuple[tuple[int, int], tuple[int, int]] | None:
    """Rows and columns (half-open, region coordinates) of the strongest horizontal edge that
    is the same in the first frame and at the end, outside the rows ``path`` the marker's
    window swept (a bed surface, a container rim, a ruler): what shows the camera shaking.
    None when there is none above the noise."""
    gain = np.median(first) / max(float(np.median(last)), 1e-12)
    g_first = np.abs(_vertical_gradient(first))
    g_last = np.abs(_vertical_gradient(last * gain))
    _, noise = moving_structure(first, last)
    # Strong at both ends and unchanged: not an edge that moved, nor one a crater reshaped.
    steady = np.minimum(g_first, g_last) - np.abs(g_first - g_last)
    steady[max(path[0] - SHAKE_PAD_PX, 0) : path[1] + SHAKE_PAD_PX] = 0.0
    steady[: SHAKE_PAD_PX + EDGE_PAD_PX] = steady[-(SHAKE_PAD_PX + EDGE_PAD_PX + 2) :] = 0.0
    columns = steady > MOTION_SNR * noise
    row = int(np.argmax(columns.sum(axis=1)))
    if columns[row].sum() < MIN_STATIC_COLUMNS:
        return None
    on = np.flatnonzero(columns[row])
    return (row - EDGE_PAD_PX, row + EDGE_PAD_PX + 2), (int(on[0]), int(on[-1]) + 1)


def measure_shake(
    video: Video, roi: Roi, edge: tuple[tuple[int, int], tuple[int, int]], chunk: int
) -> tuple[np.ndarray, np.ndarray, float]:
    """Vertical shift (px, down positive) of the static ``edge`` (``static_edge``) in each
    frame from its place in the first frames, the RMS residual of each frame's fit, and the
    edge's contrast (levels)."""
    (top, bottom), (c0, c1) = edge
    rows = slice(roi.row_start + top - SHAKE_PAD_PX, roi.row_start + bottom + SHAKE_PAD_PX)
    cols = slice(roi.col_start + c0, roi.col_start + c1)
    profiles = np.concatenate(
        [
            b.mean(axis=2)
            for _, b in video.iter_chunks(chunk, rows=rows, cols=cols, dtype=np.float32)
        ]
    ).astype(float)
    window = (SHAKE_PAD_PX, SHAKE_PAD_PX + bottom - top)
    # The camera rings after the impact: the first frames are still, and their mean is quieter.
    reference = profiles[:LAST_FRAMES].mean(axis=0)
    return *_fit_shift(profiles, reference, window), float(np.ptp(reference[slice(*window)]))


def _shake(
    video: Video,
    roi: Roi,
    marker: Marker,
    d: np.ndarray,
    found: np.ndarray,
    settings: TrackerConfig,
) -> tuple[np.ndarray, np.ndarray]:
    """The camera's shake in each frame, measured on a static edge, and the frames whose edge
    is hidden (ejecta over it): zeros and none when no static edge is in view or the shake
    stays below SHAKE_MIN_PX (its correction would add the edge's own noise for nothing). The
    marker's path is where it was ``found`` at shifts ``d``."""
    none = np.zeros(d.size), np.zeros(d.size, dtype=bool)
    path = (
        marker.window[0] + int(np.floor(d[found].min())),
        marker.window[1] + int(np.ceil(d[found].max())),
    )
    edge = static_edge(*_ends(video, roi), path)
    if edge is None:
        return none
    shake, rms, contrast = measure_shake(video, roi, edge, settings.chunk_frames)
    # Interpolating the edge misfits it by tenths of a percent at some sub-pixel phases; ejecta
    # in front of it by far more than HIDDEN_FRACTION of its contrast.
    crossed = _flag_crossings(rms, np.ones(d.size, dtype=bool), settings.max_residual_ratio, shake)
    hidden = crossed & (rms > HIDDEN_FRACTION * contrast)
    if np.abs(shake[~hidden]).max(initial=0.0) < SHAKE_MIN_PX:
        return none
    return np.where(hidden, 0.0, shake), hidden


def lock_and_track(
    path: str | Path,
    cm_per_px: float,
    roi: Roi | None = None,
    settings: TrackerConfig = TrackerConfig(),
    reference: int | None = None,
) -> Tracked:
    """``track_video``, also returning the region, the locked marker and its template; the
    marker is looked for in frame ``reference`` (default: ``lock_marker``'s search)."""
    video = Video(path)
    header = video.header
    where = str(header.header_path)
    chosen = roi is not None
    roi = roi or _auto_roi(video)
    roi.check(header.height, header.width, where)
    rows = roi.row_stop - roi.row_start
    memory.check(PEAK_PER_PROFILE_BYTE * 8 * len(video) * rows, f"{where}: tracking", TrackingError)
    if reference is not None and not 0 <= reference < len(video):
        raise TrackingError(
            f"{where}: --reference-frame {reference} is not one of its {len(video)} frames"
        )
    marker, lock = lock_marker(video, roi, chosen, where, reference)
    profiles = row_profiles(video, roi, marker, settings.chunk_frames)
    window, step = marker.window, settings.max_step_px
    shift, match, at_edge = coarse_positions(profiles, window, step, lock.frame)
    found = (match >= settings.lost_correlation) & ~at_edge
    # Following sideways measures from frame 0's columns: only for a lock made there.
    lateral = np.zeros(len(video))
    if lock.frame == 0:
        lateral = following(video, roi, marker, shift, found, settings.chunk_frames)
    if lateral.any():
        profiles = row_profiles(video, roi, marker, settings.chunk_frames, lateral)
        shift, match, at_edge = coarse_positions(profiles, window, step)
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
        d, gain, last_step, rms, clipped = refine_positions(profiles, d, template, marker.window)
    shake, hidden = _shake(video, roi, marker, d, found, settings)
    quality = np.full(len(d), "ok", dtype=object)
    # A true match reproduces the template at about its own contrast; a noise peak does not.
    quality[(gain < 0.5) | (gain > 2.0) | (last_step > 0.05)] = "lost"
    quality[~found | _flag_crossings(rms, found, settings.max_residual_ratio, d)] = "lost"
    # A shaken frame whose static edge is hidden cannot be put back in place.
    quality[hidden] = "lost"
    quality[clipped | at_edge] = "edge"
    d = d - shake
    ok = quality == "ok"
    spliced = ok & ~continuing(d, ok, settings.resume_tolerance_px)
    quality[spliced] = "lost"
    moved = d[quality == "ok"]
    # In a region the user chose, a marker at rest is an answer; found on its own, it means
    # the lock is on something static.
    if not chosen and (moved.size == 0 or np.ptp(moved) < STATIC_PX):
        raise TrackingError(
            f"{where}: the tracked structure does not move (less than {STATIC_PX} px over the "
            f"record); give the marker's region with --roi"
        )
    z_px = np.where(quality == "ok", roi.row_start + template.centre + d, np.nan)
    frames = np.arange(len(d))
    t_s = (frames - header.trigger_frame) / header.frame_rate
    columns = (frames, t_s, z_px, z_px * cm_per_px, quality, match, rms)
    track = pd.DataFrame(dict(zip(TRACK_COLUMNS, columns, strict=True)))
    frame_shape = (header.height, header.width)
    spliced_count = int(spliced.sum())
    return Tracked(track, frame_shape, roi, marker, template, lock, spliced_count, lateral, shake)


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
        Region to analyse; default the whole frame. The marker is what moves in it; in a chosen
        region where nothing moves, its strongest vertical structure.
    settings
        The tracker's knobs (``tracking.method`` in params.yaml).

    Returns
    -------
    pandas.DataFrame
        ``frame, t_s, z_px, z_cm, quality, match, residual``: t from the header's trigger frame,
        z downward in frame rows, quality ``ok``, ``lost`` (poor or wrong match, or something
        crossing the marker) or ``edge`` (the marker left the region); flagged frames have no
        position. ``match`` is the normalised correlation with the first frame's marker and
        ``residual`` the RMS misfit of the template (levels).

    Raises
    ------
    TrackingError
        Nothing moves, two objects move, or the marker matches in fewer than two frames.
    PhotronError
        The video cannot be read.
    """
    return lock_and_track(path, cm_per_px, roi, settings).track


def measure_still(path: str | Path, tracked: Tracked, settings: TrackerConfig) -> float:
    """Row of a run's marker in a still recording taken with the same camera framing.

    A lab records the intruder resting with its tip on the bed surface: that still calibrates
    z = 0. Nothing moves in it, so the marker is found with the run's own lock: its columns and
    its super-resolved template, matched along the still's mean profile, then refined by the
    same least squares as the run's frames.
    """
    video = Video(path)
    where = str(video.header.header_path)
    roi, marker = tracked.roi, tracked.marker
    if (video.header.height, video.header.width) != tracked.frame_shape:
        raise TrackingError(
            f"{where}: frames of {video.header.height} x {video.header.width} px, not the "
            f"run's {tracked.frame_shape[0]} x {tracked.frame_shape[1]}: a different framing"
        )
    rows = roi.row_stop - roi.row_start
    memory.check(8 * len(video) * rows, f"{where}: reading the still", TrackingError)
    profile = row_profiles(video, roi, marker, settings.chunk_frames).mean(axis=0)[None, :]
    top, bottom = marker.window
    template, _ = tracked.template(np.arange(top, bottom, dtype=float))
    _, ncc = _normalised(profile, template)
    best = int(np.argmax(ncc[0]))
    if ncc[0, best] < settings.lost_correlation:
        raise TrackingError(
            f"{where}: the run's marker is not found in this still (best match {ncc[0, best]:.2f})"
        )
    d, _, _, _, clipped = refine_positions(
        profile, np.array([best - top], dtype=float), tracked.template, marker.window
    )
    if clipped[0]:
        raise TrackingError(f"{where}: the marker is at the edge of the still's region")
    return float(roi.row_start + tracked.template.centre + d[0])
