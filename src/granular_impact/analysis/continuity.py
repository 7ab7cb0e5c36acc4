"""Whether a track resumes after a gap where its motion before the gap leads.

After a run of lost frames a tracker can resume on another feature that looks like the marker
(a cone's tip, then the band): a jump of tens to hundreds of pixels with good frames on both
sides. The marker itself continues its motion: its velocity changes across the gap, but not its
position by a jump. The tracker keeps such frames lost, and kinematics refuses a track that has
one bridged, both by ``resume_offset``.
"""

from __future__ import annotations

import numpy as np

#: Measured frames on each side of a gap whose straight line gives the position and velocity
#: there: enough to average the noise, few enough that the acceleration barely bends the line.
SIDE_FRAMES = 5


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Half-open runs of True in a boolean mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return list(zip(starts.tolist(), stops.tolist(), strict=True))


def _line(frames: np.ndarray, z: np.ndarray) -> tuple[float, float, float | None]:
    """Centre frame, position there and velocity (None from a single frame) of a straight line
    through (frames, z)."""
    centre = float(frames.mean())
    if frames.size < 2:
        return centre, float(z.mean()), None
    slope, _ = np.polyfit(frames - centre, z, 1)
    return centre, float(z.mean()), float(slope)


def resume_offset(
    frames: np.ndarray, z: np.ndarray, before: np.ndarray, after: np.ndarray
) -> float:
    """How far the frames ``after`` a gap lie from where the frames ``before`` it lead.

    ``before`` and ``after`` index the measured frames on each side (at most SIDE_FRAMES each
    are used, the nearest to the gap). A line through each side gives a position and a velocity
    at its centre; across the gap the velocity is taken to change at a constant rate, so the
    mean of the two velocities carries the position over (exact for a constant acceleration;
    a side of one frame takes the other's velocity). Returns the signed offset, in z's unit.
    """
    before, after = before[-SIDE_FRAMES:], after[:SIDE_FRAMES]
    t0, z0, v0 = _line(frames[before], z[before])
    t1, z1, v1 = _line(frames[after], z[after])
    v0 = v1 if v0 is None else v0
    v1 = v0 if v1 is None else v1
    speed = 0.0 if v0 is None else 0.5 * (v0 + v1)
    return z1 - (z0 + speed * (t1 - t0))
