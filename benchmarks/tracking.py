"""Speed and accuracy of our marker tracker against a plain read and two standard methods.

Usage: python benchmarks/tracking.py [run]    (default run: sand_s0_w3.8_h200_1)
       python benchmarks/tracking.py --video tests/data/photron-samples/ball_12bit.cihx

Run from the repository root. With a run, it must be listed in data/raw/runs.csv and have its
truth in data/truth/runs/<run>.csv: the errors are against the rendered band row. With
``--video`` (a real recording, no truth: the ball of pyMRAW's sample falls freely for 0.5 ms),
the errors are against each method's own least-squares parabola through its positions. On one
video it measures, side by side:

* ``ours``: ``granular_impact.analysis.tracking.track_video``;
* ``plain read``: every pixel of every frame decoded through ``Video.iter_chunks`` (numpy: the
  12-bit pairs unpacked from their byte triplets into uint16, not a copy of the bytes) and
  summed per frame: what reading the recording into frames costs in one process. (On the
  paper's 226 MB files it took 0.7-1.3 times as long as ``pyMRAW.load_video``'s decoding, timed
  in turn on the shared machine: a baseline as fast as the reference reader.)
* ``plain read, columns``: the same of only the columns our tracker's main pass reads (widened
  to even bounds, as it unpacks 12-bit pairs whole): the ceiling of a tracker that reads those
  bytes. Our tracker reads a few columns, so it can beat the whole-file read; the ratio to
  this ceiling says how much of its time is spent beyond reading;
* ``phase correlation``: ``skimage.registration.phase_cross_correlation`` of every frame (or a
  strided subset, if all frames would take too long) against frame 0, upsample factor 100, with
  its default spectrum whitening (``normalization='phase'``), and again with
  ``normalization=None`` (plain cross-correlation): on these frames the whitened version locks
  onto the long edges of the leaning rod instead of the band, so the second row is the fair
  competitor;
* ``OpenCV matchTemplate``: a template cut from frame 0 around the marker, matched with
  ``TM_CCOEFF_NORMED`` and refined by a 3-point parabola in each direction.

The peers are given the rows and columns of the marker our tracker locked onto in frame 0 (the
template of matchTemplate, the anchor of phase correlation): they have no detection of their
own, and the static bed edges in view would otherwise decide their result.

It prints a table with the wall time (best of 3, or of 1 for the slow phase correlation; ours
and the two plain reads are called in turn within each of the 3 rounds), the
throughput in MB (1e6 bytes) of .mraw file per second (scaled to the frames a method processed,
and for ours and the column read to the columns read),
the mean offset and the RMS error (after removing that offset) of the band-centre row against the
truth ``marker_row_px``, and the fraction of frames flagged or NaN. The page cache is warmed
first so that every method reads from memory. OpenCV and BLAS run on one thread (BLAS unless
OPENBLAS_NUM_THREADS etc. are already set): the numbers are per core, and tiny multi-threaded
matrix products do not stall when other processes share the 2 cores. Then it prints a
Cramer-Rao-style reference (estimated from the frames where the rod is at rest), the throughput
ratios the project targets with PASS/FAIL (ours at 0.5 or more of each plain read's frames per
second), and, when a speed target fails, a cProfile of
``track_video``. Against phase correlation, PASS also needs our RMS error no larger than the
peer's on the frames both kept, and no more frames flagged than the peer's plus half a per cent:
a tracker must not buy its accuracy by dropping the hard frames.

Phase correlation measures shifts, so its positions are anchored at the frame-0 band row that
the matchTemplate method also uses (a truth-independent constant); the RMS error never depends
on that constant.
"""

from __future__ import annotations

import os

# Before numpy loads its BLAS: one thread per method (see the module docstring).
for _name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_name, "1")

import cProfile  # noqa: E402
import io  # noqa: E402
import math  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from dataclasses import dataclass  # noqa: E402
from pathlib import Path  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
from skimage.registration import phase_cross_correlation  # noqa: E402

from granular_impact.analysis.tracking import Tracked, lock_and_track, track_video  # noqa: E402
from granular_impact.io.photron import Video  # noqa: E402

DEFAULT_RUN = "sand_s0_w3.8_h200_1"
RAW = Path("data/raw")
TRUTH = Path("data/truth/runs")
CHUNK_FRAMES = 512
REPEATS = 3
#: Columns cut from each side of frame 0 for the template, so the match can also move sideways.
TEMPLATE_COL_MARGIN = 2
PCC_UPSAMPLE = 100
#: Rows on each side of the band's resting row that the Cramer-Rao reference reads.
BAND_REACH_PX = 12
#: Phase correlation uses every frame if that is estimated to take at most this long.
PCC_BUDGET_S = 45.0
PCC_PROBE_FRAMES = 50
#: Table name -> ``normalization`` argument of phase_cross_correlation.
PCC_VARIANTS: dict[str, str | None] = {
    "phase correlation": "phase",
    "phase corr. norm=None": None,
}
TARGET_VS_READ = 0.5
TARGET_VS_PCC = 10.0
#: Share of frames ours may flag beyond what a peer flags and still pass against it.
FLAG_ALLOWANCE = 0.005


@dataclass
class Result:
    """One method's timing and its band-centre rows (NaN where flagged or not processed)."""

    method: str
    wall_s: float
    frames_done: np.ndarray  # indices of the frames the method processed
    z_px: np.ndarray | None  # per video frame; None for the plain read
    flagged: np.ndarray | None = None  # per video frame; defaults to ~isfinite(z_px)
    note: str = ""


def best_time(func: Callable[[], object], repeats: int) -> tuple[float, object]:
    """Shortest wall time of ``repeats`` calls and the last call's result."""
    best, out = math.inf, None
    for _ in range(repeats):
        start = time.perf_counter()
        out = func()
        best = min(best, time.perf_counter() - start)
    return best, out


def interleaved_best(
    funcs: dict[str, Callable[[], object]], repeats: int
) -> dict[str, tuple[float, object]]:
    """Per name, the shortest wall time of its function over ``repeats`` rounds and its last
    result. Each round calls every function in turn, so that a change in the load of the shared
    machine weighs on all of them alike and their ratios hold."""
    best = {name: (math.inf, None) for name in funcs}
    for _ in range(repeats):
        for name, func in funcs.items():
            start = time.perf_counter()
            out = func()
            best[name] = (min(best[name][0], time.perf_counter() - start), out)
    return best


def strided_chunks(video: Video, stride: int) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """(frame indices, uint16 block) over every ``stride``-th frame, bounded memory."""
    n = len(video)
    span = CHUNK_FRAMES * stride
    for start in range(0, n, span):
        frames = slice(start, min(start + span, n), stride)
        yield np.arange(n)[frames], video.read(frames=frames)


def parabola_offset(left: float, centre: float, right: float) -> float:
    """Sub-pixel offset of the vertex of the parabola through three samples at -1, 0, 1."""
    curvature = left - 2.0 * centre + right
    return 0.5 * (left - right) / curvature if curvature < 0 else 0.0


def run_ours(header_path: Path, cm_per_px: float) -> pd.DataFrame:
    """The project's tracker."""
    return track_video(header_path, cm_per_px)


def marker_columns(lock: Tracked) -> slice:
    """The columns our tracker's main pass reads: its profile columns widened to even bounds."""
    start, stop = lock.columns
    return slice(start - start % 2, min(stop + stop % 2, lock.frame_shape[1]))


def run_plain_read(video: Video, cols: slice = slice(None)) -> np.ndarray:
    """Sum of the pixels of every frame in ``cols``, read chunk by chunk through the memory map."""
    sums = np.empty(len(video), dtype=np.uint64)
    for first, block in video.iter_chunks(CHUNK_FRAMES, cols=cols):
        sums[first : first + len(block)] = block.sum(axis=(1, 2), dtype=np.uint64)
    return sums


def run_match_template(video: Video, lock: Tracked) -> tuple[np.ndarray, np.ndarray]:
    """Marker row per frame (NaN when the peak is on the search edge) and that flag."""
    frame0 = video.read(frames=slice(0, 1))[0]
    height, width = frame0.shape
    centre = anchor_row(lock)
    top, bottom = lock.window
    left = max(lock.columns[0] - TEMPLATE_COL_MARGIN, 0)
    right = min(lock.columns[1] + TEMPLATE_COL_MARGIN, width)
    template = np.ascontiguousarray(frame0[top:bottom, left:right], np.float32)
    z = np.full(len(video), np.nan)
    for first, block in video.iter_chunks(CHUNK_FRAMES):
        frames = block.astype(np.float32)
        for i, frame in enumerate(frames):
            score = cv2.matchTemplate(frame, template, cv2.TM_CCOEFF_NORMED)
            _, _, _, (x, y) = cv2.minMaxLoc(score)
            if not 0 < y < score.shape[0] - 1:
                continue
            dy = parabola_offset(score[y - 1, x], score[y, x], score[y + 1, x])
            # The sideways offset is fitted as asked, but only the vertical position is scored.
            if 0 < x < score.shape[1] - 1:
                parabola_offset(score[y, x - 1], score[y, x], score[y, x + 1])
            z[first + i] = y + dy + (centre - top)
    return z, ~np.isfinite(z)


def anchor_row(lock: Tracked) -> float:
    """Our frame-0 position of the marker: where the peers' shifts are counted from."""
    return float(lock.track["z_px"].iloc[0])


def run_phase_correlation(
    video: Video, stride: int, normalization: str | None, lock: Tracked
) -> tuple[np.ndarray, np.ndarray]:
    """Frames processed and their band-centre rows, from shifts against frame 0."""
    frame0 = video.read(frames=slice(0, 1))[0]
    reference = frame0.astype(float)
    done, shifts = [], []
    for frames, block in strided_chunks(video, stride):
        for index, frame in zip(frames, block, strict=True):
            shift, _, _ = phase_cross_correlation(
                reference,
                frame.astype(float),
                upsample_factor=PCC_UPSAMPLE,
                normalization=normalization,
            )
            done.append(index)
            shifts.append(shift[0])
    # The shift registers the frame onto frame 0: a band moved down by d gives -d. Shifts are
    # circular (modulo the frame height), so unwrap them along the monotonic-enough motion.
    moved = np.unwrap(-np.asarray(shifts), period=frame0.shape[0])
    z = np.full(len(video), np.nan)
    z[np.asarray(done)] = anchor_row(lock) + moved
    return np.asarray(done), z


def pcc_stride(video: Video, normalization: str | None) -> tuple[int, float]:
    """Stride keeping phase correlation within its budget, and the probed seconds per frame."""
    probe = video.read(frames=slice(0, PCC_PROBE_FRAMES)).astype(float)
    start = time.perf_counter()
    for frame in probe:
        phase_cross_correlation(
            probe[0], frame, upsample_factor=PCC_UPSAMPLE, normalization=normalization
        )
    per_frame = (time.perf_counter() - start) / len(probe)
    return max(1, math.ceil(per_frame * len(video) / PCC_BUDGET_S)), per_frame


def cramer_rao(
    video: Video, truth: pd.DataFrame, columns: tuple[int, int]
) -> tuple[float, float, int] | None:
    """Cramer-Rao bound (px) on the band row of one frame, from the frames at rest.

    The mean of the resting frames is the noiseless image, their per-pixel variance the noise
    (shot, read, quantisation). Only the band's neighbourhood counts (the columns our tracker
    locked onto, widened by 3 px, and 12 rows about the band's resting row): the static bed and
    wall also have row derivatives, but they say where the camera is, not where the band is.
    The row derivative is spectral (ramp removed per column) since a
    central difference underestimates the slope of edges blurred by a sub-pixel PSF. Returns the
    bound with the position alone unknown, with a free offset and gain per frame as well (as
    our tracker fits), and the number of resting frames; None without 100 resting frames.
    """
    at_rest = (truth["v_m_s"].to_numpy() == 0) & (truth["a_m_s2"].to_numpy() == 0)
    changes = np.flatnonzero(np.diff(np.r_[0, at_rest.astype(int), 0]))
    if changes.size == 0:
        return None
    runs = changes.reshape(-1, 2)
    first, stop = runs[np.argmax(runs[:, 1] - runs[:, 0])]
    if stop - first < 100:
        return None
    rest_row = int(round(float(truth["marker_row_px"].iloc[int(first)])))
    rows_near = slice(max(rest_row - BAND_REACH_PX, 0), rest_row + BAND_REACH_PX + 1)
    cols_near = slice(max(columns[0] - 3, 0), columns[1] + 3)
    frames = video.read(frames=slice(int(first), int(stop)), rows=rows_near, cols=cols_near)
    frames = frames.astype(float)
    # Flickering lamps change every frame's gain: taken out, or it would count as pixel noise.
    brightness = frames.mean(axis=(1, 2))
    frames *= (brightness.mean() / brightness)[:, None, None]
    mean = frames.mean(axis=0)
    var = frames.var(axis=0, ddof=1)
    rows = mean.shape[0]
    ramp = np.linspace(0.0, 1.0, rows)[:, None] * (mean[-1] - mean[0])[None, :] + mean[0]
    spectrum = np.fft.rfft(mean - ramp, axis=0)
    spectrum *= (2j * np.pi * np.fft.rfftfreq(rows))[:, None]
    slope = np.fft.irfft(spectrum, rows, axis=0) + (mean[-1] - mean[0])[None, :] / (rows - 1)
    # A pixel that never varies (stuck hot, or clipped) carries no information: it is left out,
    # as is any pixel quieter than the rounding to integer levels could make it.
    weight = np.where(var >= 1.0 / 12.0, 1.0 / np.maximum(var, 1.0 / 12.0), 0.0)
    jac = np.stack([np.ones_like(mean), mean, -slope], axis=-1).reshape(-1, 3)
    fisher = jac.T @ (jac * weight.reshape(-1, 1))
    alone = 1.0 / math.sqrt(fisher[2, 2])
    with_gain = math.sqrt(np.linalg.inv(fisher)[2, 2])
    return alone, with_gain, int(stop - first)


def profile_ours(header_path: Path, cm_per_px: float, top: int = 12) -> str:
    """cProfile of one ``track_video`` call, the top entries by own time."""
    profiler = cProfile.Profile()
    profiler.enable()
    run_ours(header_path, cm_per_px)
    profiler.disable()
    out = io.StringIO()
    pstats.Stats(profiler, stream=out).sort_stats("tottime").print_stats(top)
    lines = out.getvalue().splitlines()
    start = next(i for i, line in enumerate(lines) if "ncalls" in line)
    root = str(Path.cwd()) + "/"
    return "\n".join(line.replace(root, "") for line in lines[start:] if line.strip())


def error_stats(z: np.ndarray, truth_px: np.ndarray, done: np.ndarray) -> tuple[float, float]:
    """Mean offset and RMS error after removing it, over processed frames with a position."""
    err = (z - truth_px)[done]
    err = err[np.isfinite(err)]
    if err.size == 0:
        return math.nan, math.nan
    offset = float(err.mean())
    return offset, float(np.sqrt(np.mean((err - offset) ** 2)))


def flags_of(r: Result) -> np.ndarray:
    """Per video frame: the method flagged it or gave no position."""
    return r.flagged if r.flagged is not None else ~np.isfinite(r.z_px)


def flagged_share(r: Result, frames: np.ndarray) -> float:
    """Share of ``frames`` the method flagged."""
    return float(flags_of(r)[frames].mean())


def common_frames(a: Result, b: Result) -> np.ndarray:
    """Frames both methods processed and located."""
    both = np.intersect1d(a.frames_done, b.frames_done)
    return both[~flags_of(a)[both] & ~flags_of(b)[both]]


def common_rms(r: Result, frames: np.ndarray, truth_px: np.ndarray | None) -> float:
    """RMS error (offset removed) of a method on ``frames``, against the truth or, for a real
    recording, against the method's own parabola."""
    z = parabola_residuals(r.z_px) if truth_px is None else r.z_px - truth_px
    err = z[frames]
    return float(np.sqrt(np.mean((err - err.mean()) ** 2)))


def parabola_residuals(z: np.ndarray) -> np.ndarray:
    """Each position minus the least-squares parabola through the method's own positions: the
    reference for a real recording, where a freely falling ball follows a parabola."""
    frames = np.arange(z.size, dtype=float)
    ok = np.isfinite(z)
    fit = np.polyfit(frames[ok], z[ok], 2)
    return z - np.polyval(fit, frames)


def load(argv: list[str]) -> tuple[str, Path, float, np.ndarray | None]:
    """Name, header, scale and per-frame truth (None for a real recording) from the arguments."""
    if argv[:1] == ["--video"]:
        if len(argv) != 2:
            sys.exit("usage: python benchmarks/tracking.py --video HEADER")
        return Path(argv[1]).name, Path(argv[1]), 1.0, None
    run = argv[0] if argv else DEFAULT_RUN
    runs = pd.read_csv(RAW / "runs.csv").set_index("run")
    if run not in runs.index:
        sys.exit(f"run {run!r} is not listed in {RAW / 'runs.csv'}")
    header_path = RAW / runs.at[run, "video"]
    truth = pd.read_csv(TRUTH / f"{run}.csv")
    n = len(Video(header_path))
    truth_px = truth.set_index("frame")["marker_row_px"].reindex(np.arange(n)).to_numpy()
    return f"run {run}", header_path, float(runs.at[run, "cm_per_px"]), truth_px


def main() -> None:
    name, header_path, cm_per_px, truth_px = load(sys.argv[1:])
    video = Video(header_path)
    h = video.header
    n = len(video)
    mraw_bytes = h.mraw_path.stat().st_size
    all_frames = np.arange(n)

    cv2.setNumThreads(1)
    run_plain_read(video)  # warm the page cache: every method then reads from memory
    results: list[Result] = []

    lock = lock_and_track(header_path, cm_per_px)
    cols = marker_columns(lock)
    column_share = (cols.stop - cols.start) / h.width
    timed = interleaved_best(
        {
            "ours": lambda: run_ours(header_path, cm_per_px),
            "plain read": lambda: run_plain_read(video),
            "plain read, columns": lambda: run_plain_read(video, cols),
        },
        REPEATS,
    )
    wall, track = timed["ours"]
    assert isinstance(track, pd.DataFrame)
    results.append(
        Result(
            "ours",
            wall,
            all_frames,
            track["z_px"].to_numpy(float),
            (track["quality"] != "ok").to_numpy(),
        )
    )
    results.append(Result("plain read", timed["plain read"][0], all_frames, None))
    results.append(
        Result(
            "plain read, columns",
            timed["plain read, columns"][0],
            all_frames,
            None,
            note=f"columns {cols.start}-{cols.stop}",
        )
    )

    probes: list[str] = []
    for method, normalization in PCC_VARIANTS.items():
        stride, per_frame = pcc_stride(video, normalization)
        probes.append(f"{method}: {per_frame * 1e3:.2f} ms")
        start = time.perf_counter()
        done, z = run_phase_correlation(video, stride, normalization, lock)
        wall = time.perf_counter() - start
        note = "all frames" if stride == 1 else f"every {stride}th frame ({len(done)} of {n})"
        results.append(Result(method, wall, done, z, note=f"1 run, {note}"))

    wall, (z, flagged) = best_time(lambda: run_match_template(video, lock), REPEATS)
    results.append(Result("OpenCV matchTemplate", wall, all_frames, z, flagged))

    reference = "truth marker_row_px" if truth_px is not None else "each method's own parabola"
    print(
        f"{name}: {h.header_path.name} {n} frames of {h.width}x{h.height} px, "
        f"{h.color_bit}-bit, .mraw {mraw_bytes / 1e6:.2f} MB; marker window rows "
        f"{lock.window[0]}-{lock.window[1]}, columns {lock.columns[0]}-{lock.columns[1]}"
    )
    print(
        f"wall time: best of {REPEATS} (phase correlation: 1); MB = 1e6 bytes of .mraw, "
        f"scaled to the frames processed; errors in px against {reference}\n"
    )
    head = (
        f"{'method':<22}{'frames':>7}{'wall s':>9}{'MB/s':>9}{'offset px':>11}"
        f"{'RMS px':>9}{'flagged':>9}  note"
    )
    print(head)
    print("-" * len(head))
    throughput: dict[str, float] = {}
    rms: dict[str, float] = {}
    for r in results:
        share = column_share if r.method in ("ours", "plain read, columns") else 1.0
        mb_s = mraw_bytes * share * len(r.frames_done) / n / r.wall_s / 1e6
        throughput[r.method] = mb_s
        if r.z_px is None:
            cols = f"{'-':>11}{'-':>9}{'-':>9}"
        else:
            if truth_px is None:
                offset, rms[r.method] = error_stats(parabola_residuals(r.z_px), 0.0, r.frames_done)
            else:
                offset, rms[r.method] = error_stats(r.z_px, truth_px, r.frames_done)
            flags = r.flagged if r.flagged is not None else ~np.isfinite(r.z_px)
            cols = f"{offset:>+11.4f}{rms[r.method]:>9.4f}{flags[r.frames_done].mean():>9.2%}"
        print(f"{r.method:<22}{len(r.frames_done):>7}{r.wall_s:>9.3f}{mb_s:>9.1f}{cols}  {r.note}")
    print(f"(probed per frame: {'; '.join(probes)}; load average {os.getloadavg()[0]:.2f})")

    if truth_px is not None:
        print_cramer_rao(video, header_path, rms["ours"], lock)

    walls = {r.method: r.wall_s for r in results}
    speed_ok = True
    print("\ntargets (frames per second of ours over the reference's; throughput ratios)")
    for reference in ("plain read", "plain read, columns"):
        ratio = walls[reference] / walls["ours"]
        speed_ok &= ratio >= TARGET_VS_READ
        print(
            f"  ours / {reference:<22}{ratio:8.3f}  (>= {TARGET_VS_READ})   "
            f"{'PASS' if ratio >= TARGET_VS_READ else 'FAIL'}"
        )
    by_method = {r.method: r for r in results}
    ours = by_method["ours"]
    for method in PCC_VARIANTS:
        peer = by_method[method]
        ratio = throughput["ours"] / throughput[method]
        both = common_frames(ours, peer)
        rms_ours = common_rms(ours, both, truth_px)
        rms_peer = common_rms(peer, both, truth_px)
        flagged_ours = flagged_share(ours, peer.frames_done)
        flagged_peer = flagged_share(peer, peer.frames_done)
        ok = (
            ratio >= TARGET_VS_PCC
            and rms_ours <= rms_peer
            and flagged_ours <= flagged_peer + FLAG_ALLOWANCE
        )
        print(
            f"  ours / {method:<22}{ratio:8.1f}  (>= {TARGET_VS_PCC:g}), RMS on {both.size} "
            f"common frames {rms_ours:.4f} <= {rms_peer:.4f} px, flagged {flagged_ours:.2%} <= "
            f"{flagged_peer:.2%} + {FLAG_ALLOWANCE:.1%}   {'PASS' if ok else 'FAIL'}"
        )
    if not speed_ok:
        print("\ncProfile of one track_video call (top entries by own time):\n")
        print(profile_ours(header_path, cm_per_px))


def print_cramer_rao(video: Video, header_path: Path, rms_ours: float, lock: Tracked) -> None:
    """The bound from the frames at rest, beside our RMS error."""
    run = header_path.name.removesuffix(".cih")
    bound = cramer_rao(video, pd.read_csv(TRUTH / f"{run}.csv"), lock.columns)
    if bound is None:
        print("\nCramer-Rao reference: skipped (fewer than 100 frames at rest)")
        return
    alone, with_gain, n_rest = bound
    print(
        f"\nCramer-Rao reference (noise and image from {n_rest} frames at rest, the band's "
        f"pixels): "
        f"{alone:.4f} px per frame with only the row unknown, {with_gain:.4f} px with a free "
        f"offset and gain; ours is {rms_ours / with_gain:.2f}x the latter"
    )


if __name__ == "__main__":
    main()
