"""A picture of what the tracker locked onto: check the lock at a glance before trusting a track.

Left, the record's first frame with the region of interest and the marker's window (the rows of
its template and the columns read); right, the tracked row over the record, flagged frames
marked below it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from granular_impact.io.photron import Video

#: Where a flagged frame is drawn, as a fraction of the track's span below its lowest point.
_FLAG_OFFSET = 0.04


def draw_lock(
    ax_frame,
    ax_track,
    video: str | Path,
    track: pd.DataFrame,
    window: tuple[int, int],
    columns: tuple[int, int],
) -> None:
    """Draw the lock into two matplotlib axes (``window`` rows and ``columns`` are half-open,
    in frame coordinates)."""
    from matplotlib.patches import Rectangle

    first = Video(video).read(frames=slice(0, 1))[0]
    ax_frame.imshow(first, cmap="gray", interpolation="nearest")
    top, bottom = window
    left, right = columns
    ax_frame.add_patch(
        Rectangle((left - 0.5, top - 0.5), right - left, bottom - top, fill=False, color="tab:red")
    )
    ax_frame.set_title("first frame: marker window", fontsize=8)
    ax_frame.set_xlabel("column (px)")
    ax_frame.set_ylabel("row (px)")
    ok = track["quality"] == "ok"
    ax_track.plot(track["frame"][ok], track["z_px"][ok], ".", ms=1, color="tab:blue", label="ok")
    span = np.nanmax(track["z_px"]) - np.nanmin(track["z_px"]) if ok.any() else 1.0
    low = np.nanmax(track["z_px"]) + _FLAG_OFFSET * span if ok.any() else 0.0
    for quality, colour in (("lost", "tab:orange"), ("edge", "tab:red")):
        flagged = track["quality"] == quality
        if flagged.any():
            ax_track.plot(
                track["frame"][flagged],
                np.full(int(flagged.sum()), low),
                "|",
                color=colour,
                label=f"{quality} ({int(flagged.sum())})",
            )
    ax_track.invert_yaxis()
    ax_track.set_xlabel("frame")
    ax_track.set_ylabel("marker row (px)")
    ax_track.legend(fontsize=7, loc="upper right")


def save_preview(
    path: str | Path,
    video: str | Path,
    track: pd.DataFrame,
    window: tuple[int, int],
    columns: tuple[int, int],
) -> None:
    """The lock of one video as a PNG at ``path``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from granular_impact.io.outputs import atomic_path

    fig, (ax_frame, ax_track) = plt.subplots(
        1, 2, figsize=(7.0, 3.2), gridspec_kw={"width_ratios": [1, 2.4]}
    )
    draw_lock(ax_frame, ax_track, video, track, window, columns)
    fig.suptitle(Path(video).name, fontsize=9)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png", dpi=110)
    plt.close(fig)
