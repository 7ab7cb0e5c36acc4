"""Where each run touches the bed, from its own frames: the bed surface and the intruder's face
or tip.

A contact still calibrates the marker's row with the tip on the bed, but the bed is levelled
anew for every drop: its surface moves by a fraction of a pixel from drop to drop, and at 1 m/s
a tenth of a pixel is a frame of the impact time. So each run's contact row is measured from
the run's opening frames, where the intruder is still well above the bed:

- the bed surface: the lowest edge of the view, from the bright background above to the bed
  below, located where the column-averaged profile crosses halfway between the two levels;
- the band's height above the contact point, from the run's frames: a flat face's bottom edge
  or a cone's tip (the apex of its silhouette) against the marker's row; where they show
  neither, from the still (its marker row against its own surface). A still's surface is read
  beside the resting intruder, in the few columns a wide cone leaves backlit: there its grains
  alone put the paper campaign's s = 0.2 still 0.19 px off, the same for every run filmed in
  that framing, where each run's own tip is read to 0.04 px (std).

Rows grow downward like z; a row is the centre of a pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.stats import trim_mean

from granular_impact.analysis.config import TrackerConfig
from granular_impact.analysis.tracking import Tracked, measure_still
from granular_impact.io.photron import Video

#: Rows of a step: an edge is a change of level over this many rows (covers the optics' blur).
STEP_ROWS = 4
#: A step counts as an edge when it spans at least this fraction of the profile's range.
EDGE_FRACTION = 0.25
#: Rows each side of an edge that its levels are read from.
HALF_ROWS = 4
#: The levels either side of an edge's halfway crossing are read at least this many rows from
#: it, past the blurred edge (the bed's, blurred twice by 0.7 px, is within 0.6 % of its levels
#: there) ...
LEVEL_MARGIN = 2.5
#: ... the bed's (or the backlight's below a face) as the mean of this many rows: a textured
#: bed's rows differ by several per cent.
LEVEL_ROWS = 4
#: Times the crossing is found again from the rows its last reading puts the levels on (two
#: settle it within rounding on the paper campaign's beds).
LEVEL_READS = 4
#: A column shows the backlight above the surface when it is this fraction of the brightest.
BACKLIT = 0.95
#: Below a cone's flank the backlight is at least this fraction of the frame's (vignetting
#: dims a column by a few per cent); a wall with a hot pixel on it reaches about half.
FLANK_LIT = 0.75
#: Fraction of the columns cut from each end of every row's values before averaging.
TRIM = 0.1
#: Columns each side of a cone's lowest boundary point left out of its flanks' fits: the blur
#: rounds the apex over a couple of columns (a 0.7 px PSF, the s = 0.2 cone's nearly flat
#: flanks), and the lowest point is found to a column.
TIP_CORNER_COLS = 3
#: Opening frames averaged for the surface, and those the face's bottom edge is read in.
OPENING_FRAMES = 16


class SurfaceError(ValueError):
    """No bed surface (or no face edge) where one is expected; the message says what is seen."""


@dataclass(frozen=True)
class Contact:
    """A run's contact row (px), the bed surface row it was moved to, and how it was found."""

    row_px: float
    surface_row_px: float
    source: str  # "still+surface", "face+surface", "still" (not moved) or "" (none)


def _lowest_step(profile: np.ndarray, sign: int, below: int | None = None) -> int:
    """Row of the strongest step of the lowest run of large steps of ``sign`` (-1: bright
    above, dark below) above row ``below``."""
    step = sign * (profile[STEP_ROWS:] - profile[:-STEP_ROWS])
    big = step > EDGE_FRACTION * float(np.ptp(profile))
    if below is not None:
        big[max(below - STEP_ROWS - HALF_ROWS, 0) :] = False
    found = np.flatnonzero(big)
    if found.size == 0:
        raise SurfaceError("no edge across the view")
    last = first = int(found[-1])
    while first > 0 and big[first - 1]:
        first -= 1
    return first + int(np.argmax(step[first : last + 1])) + STEP_ROWS // 2


def _halfway(profile: np.ndarray, row: int, sign: int) -> float:
    """Sub-pixel row where ``profile`` crosses halfway between its levels on either side of the
    edge near ``row``, linear between rows.

    The levels are read LEVEL_MARGIN rows or more from the crossing itself, and the crossing is
    found again until the rows they are read from stop moving: read from rows counted from the
    integer ``row``, the bed's level took in its edge's tail whenever the surface lay just
    below a row, and the paper campaign's s = 0.2 still read 0.07 or 0.19 px below its true
    surface as the run it was compared with put that row one lower or higher.
    """
    crossing = float(row)
    for _ in range(LEVEL_READS):
        top, bottom = int(np.floor(crossing - LEVEL_MARGIN)), int(np.ceil(crossing + LEVEL_MARGIN))
        if top < 1 or bottom + LEVEL_ROWS > profile.size:
            raise SurfaceError("the edge is at the end of the view: no level beyond it to read")
        # The extreme of the two rows above, not a neighbouring edge's side (an intruder's
        # body a few rows above the bed in the still).
        above = profile[top - 1 : top + 1]
        beyond = profile[bottom : bottom + LEVEL_ROWS].mean()
        mid = 0.5 * (float(above[np.argmax(-sign * above)]) + float(beyond))
        y = sign * (profile[top : bottom + 1] - mid)
        past = np.flatnonzero(y > 0.0)
        if past.size == 0 or past[0] == 0:
            raise SurfaceError("the edge does not cross its halfway level")
        i = int(past[0])
        moved = crossing
        crossing = float(top + i - 1 + y[i - 1] / (y[i - 1] - y[i]))
        if abs(crossing - moved) < 1e-9:
            break
    return crossing


def surface_row(image: np.ndarray, near: float | None = None) -> float:
    """Bed surface row of a static image (rows, cols): the lowest bright-to-dark edge, in the
    mean over the columns where it shows (not a wall or an intruder in front of it).

    ``near``: the surface must lie within HALF_ROWS of this row (a still against its run);
    ``SurfaceError`` where it is hidden there, or there is none.
    """
    image = np.asarray(image, dtype=float)
    median = np.median(image, axis=1)
    row = _lowest_step(median, -1)
    # The bed fills the view below its surface: a dark bar with background below is no bed.
    halfway = 0.5 * (median[: row - 1].max() + median[row + 2 : row + HALF_ROWS + 1].mean())
    if median[row + 2 :].max() > halfway:
        raise SurfaceError(f"the lowest dark edge (row {row}) has bright rows below: no bed")
    if near is not None:
        row = int(round(near))
    seen = _backlit_columns(image, row)
    if near is not None and seen is None:
        raise SurfaceError(f"no bed surface seen against the backlight near row {near:.1f}")
    if seen is None or not seen.any():
        raise SurfaceError("no column shows the bed surface against the backlight")
    # Trimmed: a hot pixel or a grain thrown up in one column does not move the mean profile.
    crossing = _halfway(trim_mean(image[:, seen], TRIM, axis=1), row, -1)
    # The columns are chosen again around the surface found, not the row ``near`` gave: two
    # runs whose beds round to neighbouring rows must read their still alike.
    final = _backlit_columns(image, int(round(crossing)))
    if final is None or not final.any() or np.array_equal(final, seen):
        return crossing
    return _halfway(trim_mean(image[:, final], TRIM, axis=1), int(round(crossing)), -1)


def _backlit_columns(image: np.ndarray, row: int) -> np.ndarray | None:
    """Columns showing the bed surface near ``row`` against the backlight, at full step (None
    where no column steps down by EDGE_FRACTION of the view's range there)."""
    lo, hi = max(row - HALF_ROWS, 0), min(row + HALF_ROWS + 1, image.shape[0])
    above = image[lo : row - 1].mean(axis=0)
    drop = above - image[row + 2 : hi].mean(axis=0)
    if drop.max() < EDGE_FRACTION * float(np.ptp(np.median(image, axis=1))):
        return None
    # Beside an intruder's face or a wall the blurred edge of either would pull the crossing up.
    return (drop > 0.5 * float(np.median(np.abs(drop)))) & (
        above > BACKLIT * float(np.percentile(above, 90))
    )


def face_offset(frames: np.ndarray, marker_rows: np.ndarray, surface: float) -> float:
    """Rows from the marker down to a flat face's bottom edge (the lowest dark-to-bright edge
    above the bed surface), averaged over ``frames`` (n, rows, cols) at ``marker_rows``.

    The motion blur is symmetric about the mid-exposure position, where the marker is also
    tracked, so the edge's halfway crossing sits at the face in every frame."""
    offsets = []
    for frame, marker in zip(frames, marker_rows, strict=True):
        profile = np.median(np.asarray(frame, dtype=float), axis=1)
        row = _lowest_step(profile, 1, below=int(np.floor(surface)))
        offsets.append(_halfway(profile, row, 1) - marker)
    return float(np.mean(offsets))


def tip_offset(frames: np.ndarray, marker_rows: np.ndarray, surface: float) -> float:
    """Rows from the marker down to a cone's tip: the apex of its silhouette's lower boundary
    in ``frames`` (n, rows, cols) at ``marker_rows``.

    In every column under the cone the boundary is the lowest dark-to-bright edge above the
    bed surface; a straight flank's halfway crossing sits on it (the blur and the vertical
    motion blur are symmetric). Each flank is a line fitted to the columns more than
    TIP_CORNER_COLS from the lowest boundary, where the blur rounds the apex, and the tip is
    where the two lines meet: a tilted cone's flanks need not share a slope.
    """
    cols, offsets = [], []
    bed = int(np.floor(surface))
    for frame, marker in zip(frames, marker_rows, strict=True):
        frame = np.asarray(frame, dtype=float)
        light = float(np.percentile(frame[:bed], 90))
        for col in range(frame.shape[1]):
            profile = frame[:, col]
            try:
                crossing = _halfway(profile, _lowest_step(profile, 1, below=bed), 1)
            except SurfaceError:
                continue
            # Backlight below the boundary, not a wall with a hot pixel on it.
            below = int(np.ceil(crossing + LEVEL_MARGIN))
            if profile[below : below + LEVEL_ROWS].mean() > FLANK_LIT * light:
                cols.append(col)
                offsets.append(crossing - marker)
    seen, counts = np.unique(cols, return_counts=True)
    # A column's boundary is its median over the frames: a hot pixel or a noisy frame's step
    # there moves one of them (one column of the paper campaign's s = 1.4 cone read 6 px low).
    steady = seen[counts >= len(frames) / 2]
    if steady.size == 0:
        raise SurfaceError("no cone's flank above the bed in the opening frames")
    cols_all, offsets_all = np.asarray(cols), np.asarray(offsets)
    col = steady.astype(float)
    offset = np.array([np.median(offsets_all[cols_all == c]) for c in steady])
    # The body's sides are blurred across the outermost columns: not a flank there.
    inner = (col > col[0] + 1) & (col < col[-1] - 1)
    apex = col[inner][np.argmax(offset[inner])] if inner.any() else np.nan
    left = inner & (col < apex - TIP_CORNER_COLS)
    right = inner & (col > apex + TIP_CORNER_COLS)
    if left.sum() < 3 or right.sum() < 3:
        raise SurfaceError("a flank of the cone shows in fewer than 3 columns: no tip to meet")
    slope_l, at_l = np.polyfit(col[left], offset[left], 1)
    slope_r, at_r = np.polyfit(col[right], offset[right], 1)
    if not slope_l > 0.0 > slope_r:
        raise SurfaceError("the intruder's lower boundary is no cone's: its flanks do not meet")
    meet = (at_r - at_l) / (slope_l - slope_r)
    return float(at_l + slope_l * meet)


def contact_row(
    opening: np.ndarray,
    marker_rows: np.ndarray,
    flat: bool,
    still: tuple[np.ndarray, float] | None,
) -> Contact:
    """The run's contact row from its ``opening`` frames (n, rows, cols) and their tracked
    ``marker_rows``.

    The band's height above the contact point comes from a ``flat`` face's bottom edge
    (``face_offset``) or a cone's tip (``tip_offset``) in the opening frames, else from
    ``still`` (its mean image and its marker row) where the still shows the bed surface near
    the run's; else the still's marker row is kept (the bed's scatter uncorrected).
    ``SurfaceError`` without a still where the frames show no face or tip.
    """
    surface = surface_row(opening.mean(axis=0))
    try:
        offset = face_offset if flat else tip_offset
        own = surface - offset(opening, marker_rows, surface)
        return Contact(own, surface, "face+surface" if flat else "tip+surface")
    except SurfaceError:
        if still is None:
            raise
    image, still_row = still
    try:
        height = surface_row(image, near=surface) - still_row
        return Contact(surface - height, surface, "still+surface")
    except SurfaceError:
        return Contact(still_row, surface, "still")


def measure_contact(
    video: Path, tracked: Tracked, still: Path | None, flat: bool, settings: TrackerConfig
) -> dict:
    """A tracked run's contact columns: ``contact_row_px`` from its own opening frames
    (``contact_row``), ``contact_source``, its bed ``surface_row_px``, the marker's row in the
    still, ``still_contact_row_px``, and the difference, ``contact_shift_px`` (the cross-check).

    Where the view shows no bed, face or tip to measure (a lab's own scene), the still's row is
    kept (``contact_source`` "still"), or none without a still (the impact is then found where
    the track leaves free fall).
    """
    still_row = measure_still(still, tracked, settings) if still else np.nan
    z = tracked.track["z_px"].to_numpy()[:OPENING_FRAMES]
    with Video(video) as recording:
        opening = recording.read(slice(0, OPENING_FRAMES)).astype(float)
    reference = None
    if still:
        with Video(still) as recording:
            reference = (recording.read().astype(float).mean(axis=0), still_row)
    try:
        if not np.isfinite(z).all():
            raise SurfaceError(f"the marker is lost in the first {OPENING_FRAMES} frames")
        contact = contact_row(opening, z, flat, reference)
    except SurfaceError:
        contact = Contact(still_row, np.nan, "still" if still else "")
    return {
        "contact_row_px": contact.row_px,
        "contact_source": contact.source,
        "surface_row_px": contact.surface_row_px,
        "still_contact_row_px": still_row,
        "contact_shift_px": contact.row_px - still_row,
    }
