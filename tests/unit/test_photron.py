"""Tests for granular_impact.io.photron, checked against the reference reader pyMRAW."""

from __future__ import annotations

import os
import pickle
import shutil
import warnings
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np
import pyMRAW
import pytest

from granular_impact.io.photron import (
    PhotronError,
    Video,
    VideoHeader,
    parse_header,
    read_header,
    write_video,
)
from tests.helpers import ROOT

SAMPLES = ROOT / "tests" / "data" / "photron-samples"
RATE = 50_000.0
SHUTTER = 1 / 800_000
SHAPE = (7, 24, 34)  # frames, height, width; width*height even as 12-bit packing needs
CHUNK_SIZES = (3, 0, 1, 3)


def random_frames(bits: int, shape: tuple[int, int, int] = SHAPE, seed: int = 0) -> np.ndarray:
    frames = np.random.default_rng(seed).integers(0, 2**bits, shape, dtype=np.uint16)
    # Make sure the extremes of the range are exercised.
    frames[0, 0, 0] = 0
    frames[-1, -1, -1] = 2**bits - 1
    return frames


def chunked(frames: np.ndarray, sizes: Sequence[int] = CHUNK_SIZES) -> Iterator[np.ndarray]:
    start = 0
    for size in sizes:
        yield frames[start : start + size]
        start += size
    assert start == len(frames), "chunk sizes must cover all frames"


def write(path: Path, frames: np.ndarray, bits: int, **kwargs: object) -> VideoHeader:
    sizes = CHUNK_SIZES if len(frames) == sum(CHUNK_SIZES) else (len(frames),)
    return write_video(
        path,
        chunked(frames, sizes),
        color_bit=bits,
        frame_rate=RATE,
        shutter_s=SHUTTER,
        **kwargs,  # type: ignore[arg-type]
    )


def load_pymraw(header_path: Path) -> tuple[np.ndarray, dict[str, object]]:
    with warnings.catch_warnings():
        # pyMRAW warns 'Not 12bit image!' for every other effective depth.
        warnings.simplefilter("ignore")
        images, cih = pyMRAW.load_video(str(header_path))
    return np.array(images), cih


def edit_header(path: Path, old: str, new: str) -> None:
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new))


def assert_empty(directory: Path) -> None:
    assert sorted(p.name for p in directory.iterdir()) == []


# --------------------------------------------------------------------------------------------
# Round trips
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("bits", [8, 12])
def test_round_trip(tmp_path: Path, bits: int) -> None:
    frames = random_frames(bits)
    path = tmp_path / "shot.cih"
    header = write(path, frames, bits, comment="cone 30 deg, run 4")

    assert header == read_header(path)
    assert header.header_path == path
    assert header.mraw_path == tmp_path / "shot.mraw"
    assert header.frame_rate == RATE
    assert header.shutter_s == SHUTTER
    assert (header.n_frames, header.height, header.width) == SHAPE
    assert header.color_bit == header.effective_bit == bits
    assert header.comment == "cone 30 deg, run 4"
    assert header.trigger_frame == 0
    assert header.frame_bytes == SHAPE[1] * SHAPE[2] * bits // 8
    assert header.mraw_path.stat().st_size == header.expected_size

    images, cih = load_pymraw(path)
    np.testing.assert_array_equal(images, frames)
    assert cih["Record Rate(fps)"] == 50000
    assert cih["Shutter Speed(s)"] == "1/800000"
    assert cih["Total Frame"] == SHAPE[0]
    assert (cih["Image Height"], cih["Image Width"]) == SHAPE[1:]
    assert cih["Color Bit"] == bits
    assert cih["Comment Text"] == "cone 30 deg, run 4"

    video = Video(path)
    assert len(video) == SHAPE[0]
    assert video.shape == SHAPE
    data = video.read()
    assert data.dtype == np.uint16
    np.testing.assert_array_equal(data, frames)


@pytest.mark.parametrize("dtype", [np.uint8, np.int16, np.int64, np.uint32])
def test_write_accepts_any_integer_dtype(tmp_path: Path, dtype: type) -> None:
    frames = random_frames(8).astype(dtype)
    write(tmp_path / "a.cih", frames, 12)
    np.testing.assert_array_equal(Video(tmp_path / "a.cih").read(), frames)


def test_header_text_is_deterministic_and_complete(tmp_path: Path) -> None:
    frames = random_frames(12)
    (tmp_path / "a").mkdir()
    (tmp_path / "b").mkdir()
    write(tmp_path / "a" / "v.cih", frames, 12, date="2025/05/06", time="12:34")
    write(tmp_path / "b" / "v.cih", frames, 12, date="2025/05/06", time="12:34")
    text = (tmp_path / "a" / "v.cih").read_bytes()
    assert text == (tmp_path / "b" / "v.cih").read_bytes()

    lines = text.decode().splitlines()
    assert "" not in lines  # pyMRAW stops at the first empty line
    entries = dict(line.split(" : ", 1) for line in lines if not line.startswith("#"))
    assert entries["Date"] == "2025/05/06"
    assert entries["Time"] == "12:34"
    assert entries["Camera Type"] == "granular-impact virtual camera"
    assert entries["Color Type"] == "Mono"
    assert entries["File Format"] == "MRaw"
    assert entries["EffectiveBit Side"] == "Lower"
    required = [
        "Record Rate(fps)",
        "Shutter Speed(s)",
        "Total Frame",
        "Original Total Frame",
        "Start Frame",
        "Correct Trigger Frame",
        "Image Width",
        "Image Height",
        "Color Bit",
        "EffectiveBit Depth",
        "Comment Text",
    ]
    assert set(required) <= set(entries)


@pytest.mark.parametrize(
    ("shutter_s", "text"),
    [(1 / 200_000, "1/200000"), (0.5, "1/2"), (3.3e-6, "0.0000033"), (1.25e-5, "1/80000")],
)
def test_shutter_is_written_like_a_camera_and_round_trips(
    tmp_path: Path, shutter_s: float, text: str
) -> None:
    path = tmp_path / "v.cih"
    write_video(path, [random_frames(8)], color_bit=8, frame_rate=12_345.5, shutter_s=shutter_s)
    assert f"Shutter Speed(s) : {text}\n" in path.read_text()
    header = read_header(path)
    assert header.shutter_s == shutter_s
    assert header.frame_rate == 12_345.5
    assert load_pymraw(path)[1]["Record Rate(fps)"] == 12_345.5


def test_trigger_frame_round_trips(tmp_path: Path) -> None:
    path = tmp_path / "v.cih"
    header = write(path, random_frames(8), 8, trigger_frame=3)
    assert header.trigger_frame == 3
    cih = load_pymraw(path)[1]
    assert cih["Correct Trigger Frame"] == 3
    assert cih["Start Frame"] == -3  # Photron numbers frames relative to the trigger


# --------------------------------------------------------------------------------------------
# Sliced reads
# --------------------------------------------------------------------------------------------


def _write_16bit(path: Path, frames: np.ndarray) -> None:
    pyMRAW.save_mraw(frames, str(path), bit_depth=16)


VIDEO_KINDS = {
    "8bit": (8, SHAPE),
    "12bit": (12, SHAPE),
    "12bit-odd-width": (12, (5, 10, 33)),  # rows start in the middle of byte triplets
    "16bit": (16, SHAPE),
}


@pytest.fixture(params=list(VIDEO_KINDS), scope="module")
def video_and_frames(
    request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Video, np.ndarray]:
    bits, shape = VIDEO_KINDS[request.param]
    frames = random_frames(bits, shape, seed=1)
    path = tmp_path_factory.mktemp(request.param) / "v.cih"
    if bits == 16:
        _write_16bit(path, frames)
    else:
        write(path, frames, bits)
    return Video(path), frames


SLICES = [
    (slice(None), slice(None), slice(None)),
    (slice(1, 4), slice(3, 17), slice(5, 30)),
    (slice(None), slice(None), slice(1, 2)),
    (slice(None), slice(None), slice(3, 4)),
    (slice(2, 3), slice(0, 1), slice(3, None, 2)),
    (slice(None, None, 2), slice(None, None, -1), slice(None, None, -3)),
    (slice(None), slice(1, None, 3), slice(7, 0, -2)),
    (slice(-2, None), slice(-5, -1), slice(-7, None)),
    (slice(0, 100), slice(0, 100), slice(9, 100)),
    (slice(4, 4), slice(None), slice(None)),
    (slice(None), slice(2, 2), slice(None)),
    (slice(None), slice(None), slice(5, 1)),
]


@pytest.mark.parametrize("index", SLICES, ids=range(len(SLICES)))
def test_read_slices_match_full_array(
    video_and_frames: tuple[Video, np.ndarray], index: tuple[slice, slice, slice]
) -> None:
    video, frames = video_and_frames
    data = video.read(*index)
    assert data.dtype == np.uint16
    np.testing.assert_array_equal(data, frames[index])


def test_pymraw_agrees_on_all_kinds(video_and_frames: tuple[Video, np.ndarray]) -> None:
    video, frames = video_and_frames
    np.testing.assert_array_equal(load_pymraw(video.header.header_path)[0], frames)


def test_iter_chunks(video_and_frames: tuple[Video, np.ndarray]) -> None:
    video, frames = video_and_frames
    rows, cols = slice(1, 8), slice(3, 20, 2)
    chunks = list(video.iter_chunks(2, rows, cols))
    assert [start for start, _ in chunks] == list(range(0, len(frames), 2))
    assert all(len(block) <= 2 for _, block in chunks)
    np.testing.assert_array_equal(np.concatenate([b for _, b in chunks]), frames[:, rows, cols])
    with pytest.raises(ValueError, match="chunk_frames"):
        next(video.iter_chunks(0))


def test_read_rejects_non_slices(video_and_frames: tuple[Video, np.ndarray]) -> None:
    video, _ = video_and_frames
    with pytest.raises(TypeError, match="frames"):
        video.read(3)  # type: ignore[arg-type]


def test_pickle_does_not_copy_pixels(video_and_frames: tuple[Video, np.ndarray]) -> None:
    video, frames = video_and_frames
    video.read()  # make sure a memory map exists
    blob = pickle.dumps(video)
    assert len(blob) < 2_000
    clone = pickle.loads(blob)
    assert clone.header == video.header
    np.testing.assert_array_equal(clone.read(), frames)
    with clone:
        np.testing.assert_array_equal(clone.read(slice(1, 2)), frames[1:2])


def test_16bit_file_from_pymraw(tmp_path: Path) -> None:
    frames = random_frames(12)
    path = tmp_path / "v16.cih"
    _write_16bit(path, frames)
    header = read_header(path)
    # pyMRAW writes 'Shutter Speed(s) : 1.000000' and 'Record Rate(fps) : 1'.
    assert (header.frame_rate, header.shutter_s) == (1.0, 1.0)
    assert (header.color_bit, header.effective_bit) == (16, 12)
    assert header.expected_size == 2 * frames.size
    np.testing.assert_array_equal(Video(path).read(), frames)


# --------------------------------------------------------------------------------------------
# Real camera samples
# --------------------------------------------------------------------------------------------


def test_beam_sample_cihx() -> None:
    path = SAMPLES / "beam.cihx"
    # The cihx has a binary preamble before the XML.
    assert not path.read_bytes().startswith(b"<")
    video = Video(path)
    header = video.header
    assert header.mraw_path == SAMPLES / "beam.mraw"
    assert header.frame_rate == 50_000
    assert header.shutter_s == 1 / 200_000  # <shutterSpeed>200000</shutterSpeed>
    assert (header.n_frames, header.height, header.width) == (4, 80, 1024)
    # Stored as 16 bit (655360 bytes), 12 effective bits in the lower bits, not packed 12 bit.
    assert (header.color_bit, header.effective_bit) == (16, 12)
    assert header.expected_size == header.mraw_path.stat().st_size == 655_360
    assert header.comment == ""
    assert header.trigger_frame == 0

    reference, cih = load_pymraw(path)
    data = video.read()
    np.testing.assert_array_equal(data, reference)
    assert cih["Total Frame"] == 4
    assert 0 < data.max() <= 4095
    np.testing.assert_array_equal(
        video.read(slice(1, 3), slice(10, 50, 3), slice(101, 900, 7)),
        reference[1:3, 10:50:3, 101:900:7],
    )


def test_ball_sample_12_bit_packed() -> None:
    """A real FASTCAM Nova recording stored packed, 12 bits (1.5 bytes) per pixel."""
    video = Video(SAMPLES / "ball_12bit.cihx")
    header = video.header
    assert (header.color_bit, header.effective_bit) == (12, 12)
    assert (header.n_frames, header.height, header.width) == (15, 384, 384)
    assert header.expected_size == header.mraw_path.stat().st_size == 15 * 384 * 384 * 3 // 2
    reference, _ = load_pymraw(SAMPLES / "ball_12bit.cihx")
    data = video.read()
    np.testing.assert_array_equal(data, reference)
    assert data.min() > 0 and data.max() == 4095  # the backlight saturates a few pixels


def test_sample_60k_cih_header(tmp_path: Path) -> None:
    path = SAMPLES / "sample_60k_16bit.cih"
    header = parse_header(path)
    assert header.frame_rate == 60_000
    assert header.shutter_s == 1 / 800_000  # 'Shutter Speed(s) : 1/800000'
    assert (header.width, header.height, header.n_frames) == (896, 368, 12)
    assert (header.color_bit, header.effective_bit) == (16, 12)
    assert header.comment == "first test"
    assert header.trigger_frame == 1

    with pytest.raises(PhotronError, match=r"sample_60k_16bit\.mraw.*not found"):
        read_header(path)
    with pytest.raises(PhotronError, match=r"sample_60k_16bit\.mraw"):
        Video(path)

    # With a (sparse, all-zero) data file of the right size the header is accepted.
    copy = tmp_path / path.name
    shutil.copy(path, copy)
    with open(copy.with_suffix(".mraw"), "wb") as file:
        file.truncate(896 * 368 * 12 * 2)
    video = Video(copy)
    assert video.header == parse_header(copy)
    assert not video.read(slice(11, 12)).any()


# --------------------------------------------------------------------------------------------
# Header / data mismatches
# --------------------------------------------------------------------------------------------


@pytest.fixture
def shot(tmp_path: Path) -> Path:
    path = tmp_path / "shot.cih"
    write(path, random_frames(12), 12)
    return path


def test_truncated_mraw(shot: Path) -> None:
    mraw = shot.with_suffix(".mraw")
    size = mraw.stat().st_size
    os.truncate(mraw, size - 100)
    with pytest.raises(PhotronError, match=r"shot\.mraw") as info:
        read_header(shot)
    message = str(info.value)
    assert f"expected {size} bytes" in message
    assert f"found {size - 100} bytes" in message
    assert "would hold 6 frames plus" in message


def test_header_frame_count_larger_than_data(shot: Path) -> None:
    edit_header(shot, "Total Frame : 7\n", "Total Frame : 9\n")
    with pytest.raises(PhotronError, match=r"shot\.mraw.*9 frames.*would hold 7 frames"):
        Video(shot)


def test_wrong_width(shot: Path) -> None:
    edit_header(shot, "Image Width : 34", "Image Width : 36")
    with pytest.raises(PhotronError, match=r"shot\.mraw.*36x24"):
        read_header(shot)


def test_wrong_bit_depth(shot: Path) -> None:
    edit_header(shot, "Color Bit : 12", "Color Bit : 16")
    with pytest.raises(PhotronError, match=r"shot\.mraw.*matches 7 frames at 12 bit"):
        read_header(shot)


def test_missing_mraw(shot: Path) -> None:
    shot.with_suffix(".mraw").unlink()
    with pytest.raises(PhotronError, match=r"shot\.mraw.*not found"):
        read_header(shot)


def test_missing_header(tmp_path: Path) -> None:
    with pytest.raises(PhotronError, match=r"nothing\.cihx.*not found"):
        read_header(tmp_path / "nothing.cihx")


def test_unknown_extension(shot: Path) -> None:
    other = shot.with_suffix(".txt")
    shutil.copy(shot, other)
    with pytest.raises(PhotronError, match=r"shot\.txt.*unsupported header extension"):
        read_header(other)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("Image Height : 24\n", "", r"missing key 'Image Height'"),
        ("Record Rate(fps) : 50000", "Record Rate(fps) : fast", r"'Record Rate\(fps\)'.*'fast'"),
        ("Record Rate(fps) : 50000", "Record Rate(fps) : 0", r"'Record Rate\(fps\)'.*positive"),
        ("Shutter Speed(s) : 1/800000", "Shutter Speed(s) : 1/0", r"'Shutter Speed\(s\)'"),
        ("Image Width : 34", "Image Width : -34", r"'Image Width'.*positive"),
        ("Total Frame : 7\n", "Total Frame : 7.5\n", r"'Total Frame'.*integer"),
        ("Color Bit : 12", "Color Bit : 10", r"'Color Bit' is 10, supported"),
        ("File Format : MRaw", "File Format : Tiff", r"'File Format'.*MRaw"),
    ],
)
def test_bad_cih_keys(shot: Path, old: str, new: str, match: str) -> None:
    edit_header(shot, old, new)
    with pytest.raises(PhotronError, match=r"shot\.cih: .*" + match):
        read_header(shot)


@pytest.fixture
def beam(tmp_path: Path) -> Path:
    for name in ("beam.cihx", "beam.mraw"):
        shutil.copy(SAMPLES / name, tmp_path / name)
        (tmp_path / name).chmod(0o644)
    return tmp_path / "beam.cihx"


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        (b"<totalFrame>4</totalFrame>", b"", r"missing key <frameInfo/totalFrame>"),
        (b"<bit>16</bit>", b"<bit>sixteen</bit>", r"<imageDataInfo/colorInfo/bit>.*'sixteen'"),
        (b"<width>1024</width>", b"<width>1024</wid>", r"garbled XML"),
        (b"</cih>", b"", r"no <cih>"),
        (b"<totalFrame>4</totalFrame>", b"<totalFrame>5</totalFrame>", r"would hold 4 frames"),
    ],
)
def test_bad_cihx(beam: Path, old: bytes, new: bytes, match: str) -> None:
    data = beam.read_bytes()
    assert old in data
    beam.write_bytes(data.replace(old, new))
    with pytest.raises(PhotronError, match=r"beam\.(cihx|mraw)\b.*" + match):
        read_header(beam)


# --------------------------------------------------------------------------------------------
# Writer validation and atomicity
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("chunks", "kwargs", "match"),
    [
        ([np.full((2, 4, 4), 256)], {"color_bit": 8}, r"values 256\.\.256 do not fit 8 bit"),
        ([np.full((2, 4, 4), 4096)], {}, r"do not fit 12 bit"),
        ([np.full((2, 4, 4), -1)], {}, r"do not fit 12 bit"),
        ([np.zeros((2, 4, 4), dtype=float)], {}, r"dtype float64"),
        ([np.zeros((2, 3, 5), dtype=np.uint16)], {}, r"even width\*height"),
        (
            [np.zeros((2, 4, 4), np.uint8), np.zeros((2, 4, 6), np.uint8)],
            {},
            r"chunk 1 has frames of \(4, 6\)",
        ),
        ([np.zeros((4, 4), dtype=np.uint16)], {}, r"chunk 0 has shape \(4, 4\)"),
        ([], {}, r"no frames"),
        ([np.zeros((0, 4, 4), dtype=np.uint16)], {}, r"no frames"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"color_bit": 16}, r"color_bit must be 8 or 12"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"frame_rate": 0.0}, r"frame_rate"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"shutter_s": float("nan")}, r"shutter_s"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"comment": "a\nb"}, r"comment"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"trigger_frame": 2}, r"trigger_frame 2"),
        ([np.zeros((2, 4, 4), dtype=np.uint16)], {"trigger_frame": -1}, r"trigger_frame"),
    ],
)
def test_writer_rejects_bad_input(
    tmp_path: Path, chunks: list[np.ndarray], kwargs: dict[str, object], match: str
) -> None:
    options: dict[str, object] = {"color_bit": 12, "frame_rate": RATE, "shutter_s": SHUTTER}
    options.update(kwargs)
    with pytest.raises(ValueError, match=r"bad\.cih: .*" + match):
        write_video(tmp_path / "bad.cih", chunks, **options)  # type: ignore[arg-type]
    assert_empty(tmp_path)


def test_writer_rejects_other_extensions(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"v\.cihx.*\.cih"):
        write_video(tmp_path / "v.cihx", [random_frames(8)], color_bit=8, frame_rate=1, shutter_s=1)
    assert_empty(tmp_path)


def test_failing_chunk_iterator_leaves_nothing(tmp_path: Path) -> None:
    path = tmp_path / "v.cih"
    frames = random_frames(12)

    def failing() -> Iterator[np.ndarray]:
        yield frames[:3]
        # Mid-way, only a hidden temporary file may exist, never the final names.
        assert not path.exists()
        assert not path.with_suffix(".mraw").exists()
        assert all(p.name.startswith(".") for p in tmp_path.iterdir())
        yield frames[3:5]
        raise RuntimeError("camera unplugged")

    with pytest.raises(RuntimeError, match="camera unplugged"):
        write_video(path, failing(), color_bit=12, frame_rate=RATE, shutter_s=SHUTTER)
    assert_empty(tmp_path)


def test_overwrite_and_failed_overwrite(tmp_path: Path) -> None:
    path = tmp_path / "v.cih"
    first, second = random_frames(12, seed=1), random_frames(8, (3, 6, 8), seed=2)
    write(path, first, 12)
    write(path, second, 8)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.cih", "v.mraw"]
    np.testing.assert_array_equal(Video(path).read(), second)

    def failing() -> Iterator[np.ndarray]:
        yield first[:2]
        raise RuntimeError("disk full")

    # A failed rewrite leaves the previous recording intact.
    with pytest.raises(RuntimeError):
        write_video(path, failing(), color_bit=12, frame_rate=RATE, shutter_s=SHUTTER)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.cih", "v.mraw"]
    np.testing.assert_array_equal(Video(path).read(), second)


@pytest.mark.parametrize("bits", [8, 12])
def test_a_file_that_shrinks_while_mapped_is_refused(tmp_path: Path, bits: int) -> None:
    """Truncated under the reader (a copy overwritten in place): one refusal naming the file,
    not a SIGBUS on the next page touched."""
    path = tmp_path / "run.cih"
    header = write(path, random_frames(bits), bits)
    with Video(path) as video:
        first = video.read(frames=slice(0, 2))
        with open(header.mraw_path, "r+b") as data:
            data.truncate(header.frame_bytes)
        with pytest.raises(PhotronError, match=r"run\.mraw: shrank to \d+ bytes while being"):
            video.read(frames=slice(2, 4))
    assert first.shape[0] == 2
