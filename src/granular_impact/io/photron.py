"""Read and write Photron high-speed camera recordings (.cih/.cihx header + .mraw data).

A recording is a header next to a raw ``.mraw`` file of the same stem. The raw file is a plain
concatenation of frames, row-major, with pixels stored as 8-bit, 16-bit little-endian or 12-bit
packed (two pixels in three bytes, most significant bits first). ``pyMRAW`` is the reference
reader; everything written here loads with ``pyMRAW.load_video``.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from granular_impact.io.outputs import atomic_path
from granular_impact.schema import MAX_FRAME_PIXELS, MAX_FRAME_RATE, MAX_FRAMES, MIN_FRAME_RATE

__all__ = [
    "PhotronError",
    "Video",
    "VideoHeader",
    "parse_header",
    "read_header",
    "write_video",
]

SUPPORTED_BITS = (8, 12, 16)
WRITABLE_BITS = (8, 12)
HEADER_SUFFIXES = (".cih", ".cihx")
#: Largest header read: camera software writes 2-20 KB (the .cihx samples are 11 and 19 KB).
MAX_HEADER_BYTES = 2**20


class PhotronError(ValueError):
    """A recording that cannot be read as its header describes.

    The message names the file and the mismatch.
    """


@dataclass(frozen=True)
class VideoHeader:
    """What a .cih/.cihx header says about its recording."""

    header_path: Path
    mraw_path: Path
    frame_rate: float  # frames per second
    shutter_s: float  # exposure time in seconds
    n_frames: int
    width: int
    height: int
    color_bit: int  # storage bits per pixel: 8, 12 (packed) or 16
    effective_bit: int  # significant bits, in the lower bits of each stored value
    comment: str
    trigger_frame: int = 0  # index of the trigger (impact) frame, 'Correct Trigger Frame'

    @property
    def frame_bytes(self) -> int:
        """Bytes of one frame in the .mraw."""
        return self.width * self.height * self.color_bit // 8

    @property
    def expected_size(self) -> int:
        """Bytes of the whole .mraw."""
        return self.n_frames * self.frame_bytes

    @property
    def shape(self) -> tuple[int, int, int]:
        """(n_frames, height, width)."""
        return (self.n_frames, self.height, self.width)


# --------------------------------------------------------------------------------------------
# Header parsing
# --------------------------------------------------------------------------------------------

# Field name -> (.cih key, .cihx element paths tried in order). Data resolution comes first in
# the cihx because the file resolution may describe a different (e.g. cropped) export.
_FIELDS: dict[str, tuple[str, tuple[str, ...]]] = {
    "frame_rate": ("Record Rate(fps)", ("recordInfo/recordRate",)),
    "shutter": ("Shutter Speed(s)", ("recordInfo/shutterSpeed",)),
    "shutter_ns": ("Shutter Type2(nsec)", ("recordInfo/shutterSpeedNsec",)),
    "n_frames": ("Total Frame", ("frameInfo/totalFrame",)),
    "width": (
        "Image Width",
        ("imageDataInfo/resolution/width", "imageFileInfo/resolution/width"),
    ),
    "height": (
        "Image Height",
        ("imageDataInfo/resolution/height", "imageFileInfo/resolution/height"),
    ),
    "color_bit": ("Color Bit", ("imageDataInfo/colorInfo/bit",)),
    "effective_bit": ("EffectiveBit Depth", ("imageDataInfo/effectiveBit/depth",)),
    "comment": ("Comment Text", ("basicInfo/comment",)),
    "trigger_frame": ("Correct Trigger Frame", ("frameInfo/correctTriggerFrame",)),
    "file_format": ("File Format", ("imageFileInfo/fileFormat",)),
}

# name -> (key as shown in messages, raw text)
_RawFields = dict[str, tuple[str, str]]


def _decode_text(data: bytes) -> str:
    # Camera software on Japanese Windows may write comments in cp932 rather than UTF-8.
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError:
        return data.decode("cp932", errors="replace")


def _raw_fields_cih(path: Path, data: bytes) -> _RawFields:
    entries: dict[str, str] = {}
    for line in _decode_text(data).splitlines():
        # The camera information block ends at the first empty line; later blocks (software
        # versions, system info) reuse key names such as 'Saved Date'.
        if not line.strip():
            if entries:
                break
            continue
        if line.startswith("#"):
            continue
        # Values may contain ':' (times, error codes) and a few keys lack the space before it.
        sep = " : " if " : " in line else ":"
        key, found, value = line.partition(sep)
        if found:
            entries.setdefault(key.strip(), value.strip())
    if not entries:
        raise PhotronError(f"{path}: no 'key : value' lines found, not a .cih header")
    raw: _RawFields = {}
    for name, (key, _) in _FIELDS.items():
        if key in entries:
            raw[name] = (repr(key), entries[key])
    return raw


def _raw_fields_cihx(path: Path, data: bytes) -> _RawFields:
    # A binary preamble precedes the XML, so cut out the <cih> element itself.
    start, end = data.find(b"<cih>"), data.rfind(b"</cih>")
    if start < 0 or end < start:
        raise PhotronError(f"{path}: no <cih>...</cih> XML element found, not a .cihx header")
    try:
        root = ET.fromstring(_decode_text(data[start : end + len(b"</cih>")]))
    except ET.ParseError as exc:
        raise PhotronError(f"{path}: garbled XML in .cihx header ({exc})") from None
    raw: _RawFields = {}
    for name, (_, xml_paths) in _FIELDS.items():
        for xml_path in xml_paths:
            element = root.find(xml_path)
            if element is not None:
                raw[name] = (f"<{xml_path}>", (element.text or "").strip())
                break
    return raw


def _to_int(path: Path, key: str, text: str) -> int:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if value.is_integer():
        return int(value)
    raise PhotronError(f"{path}: key {key} has value {text!r}, expected an integer")


def _to_float(path: Path, key: str, text: str) -> float:
    try:
        if "/" in text:
            numerator, _, denominator = text.partition("/")
            value = float(numerator) / float(denominator)
        else:
            value = float(text)
    except (ValueError, ZeroDivisionError):
        raise PhotronError(f"{path}: key {key} has value {text!r}, expected a number") from None
    if not math.isfinite(value):
        raise PhotronError(f"{path}: key {key} has value {text!r}, expected a finite number")
    return value


def _positive(path: Path, key: str, value: float) -> None:
    if value <= 0:
        raise PhotronError(f"{path}: key {key} is {value}, expected a positive value")


def _require(path: Path, raw: _RawFields, name: str, is_cihx: bool) -> tuple[str, str]:
    if name not in raw:
        cih_key, xml_paths = _FIELDS[name]
        key = f"<{xml_paths[0]}>" if is_cihx else repr(cih_key)
        raise PhotronError(f"{path}: missing key {key}")
    return raw[name]


def _shutter_seconds(path: Path, raw: _RawFields, is_cihx: bool) -> float:
    # Exposure in nanoseconds is only a fallback for headers without the usual key.
    name = "shutter_ns" if "shutter" not in raw and "shutter_ns" in raw else "shutter"
    key, text = _require(path, raw, name, is_cihx)
    value = _to_float(path, key, text)
    _positive(path, key, value)
    if name == "shutter_ns":
        return value * 1e-9
    # The cihx stores the denominator (200000 means 1/200000 s); a fraction is explicit.
    return 1.0 / value if is_cihx and "/" not in text else value


def _check_size(path: Path, raw: _RawFields, ints: dict[str, int]) -> None:
    """Refuse frame counts and frame sizes no camera records (see MAX_FRAMES, MAX_FRAME_PIXELS)."""
    key = raw["n_frames"][0]
    if ints["n_frames"] > MAX_FRAMES:
        raise PhotronError(
            f"{path}: key {key} is {ints['n_frames']}, more than the {MAX_FRAMES} frames a "
            "camera's memory holds"
        )
    if ints["width"] * ints["height"] > MAX_FRAME_PIXELS:
        raise PhotronError(
            f"{path}: frames of {ints['width']} x {ints['height']} px are larger than any "
            f"high-speed sensor (at most {MAX_FRAME_PIXELS} px)"
        )


def _mraw_path_for(header_path: Path) -> Path:
    candidate = header_path.with_suffix(".mraw")
    # Files copied from Windows cameras often have upper-case extensions.
    upper = header_path.with_suffix(".MRAW")
    if not candidate.exists() and upper.exists():
        return upper
    return candidate


def parse_header(path: str | Path) -> VideoHeader:
    """Parse a .cih or .cihx header without looking at its .mraw."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in HEADER_SUFFIXES:
        raise PhotronError(
            f"{path}: unsupported header extension {path.suffix!r}, expected .cih or .cihx"
        )
    if not path.is_file():
        raise PhotronError(f"{path}: header file not found")
    size = path.stat().st_size
    if size > MAX_HEADER_BYTES:
        raise PhotronError(
            f"{path}: {size} bytes, larger than any camera header (at most {MAX_HEADER_BYTES})"
        )
    data = path.read_bytes()
    is_cihx = suffix == ".cihx"
    raw = _raw_fields_cihx(path, data) if is_cihx else _raw_fields_cih(path, data)

    if "file_format" in raw:
        key, text = raw["file_format"]
        if text.lower() != "mraw":
            raise PhotronError(f"{path}: key {key} is {text!r}, only MRaw files are supported")

    ints: dict[str, int] = {}
    for name in ("n_frames", "width", "height", "color_bit"):
        key, text = _require(path, raw, name, is_cihx)
        ints[name] = _to_int(path, key, text)
        _positive(path, key, ints[name])

    _check_size(path, raw, ints)
    color_key, _ = raw["color_bit"]
    if ints["color_bit"] not in SUPPORTED_BITS:
        raise PhotronError(
            f"{path}: key {color_key} is {ints['color_bit']}, supported bit depths are "
            f"{', '.join(map(str, SUPPORTED_BITS))}"
        )
    if ints["color_bit"] == 12 and (ints["width"] * ints["height"]) % 2:
        # Odd pixel counts would start every other frame in the middle of a 3-byte pair.
        raise PhotronError(
            f"{path}: 12-bit packed data needs an even width*height, got "
            f"{ints['width']}x{ints['height']}"
        )

    effective_bit = ints["color_bit"]
    if "effective_bit" in raw:
        key, text = raw["effective_bit"]
        effective_bit = _to_int(path, key, text)
        if not 0 < effective_bit <= 16:
            raise PhotronError(f"{path}: key {key} is {effective_bit}, expected 1..16")

    key, text = _require(path, raw, "frame_rate", is_cihx)
    frame_rate = _to_float(path, key, text)
    _positive(path, key, frame_rate)
    if not MIN_FRAME_RATE <= frame_rate <= MAX_FRAME_RATE:
        raise PhotronError(
            f"{path}: key {key} is {frame_rate:g}, outside the {MIN_FRAME_RATE:g} to "
            f"{MAX_FRAME_RATE:g} frames/s cameras record at"
        )

    trigger_frame = 0
    if "trigger_frame" in raw:
        key, text = raw["trigger_frame"]
        trigger_frame = _to_int(path, key, text)
        # The trigger falls inside the record, or at its end (end-trigger mode).
        if not 0 <= trigger_frame <= ints["n_frames"]:
            raise PhotronError(
                f"{path}: key {key} is {trigger_frame}, outside the record of "
                f"{ints['n_frames']} frames"
            )

    return VideoHeader(
        header_path=path,
        mraw_path=_mraw_path_for(path),
        frame_rate=frame_rate,
        shutter_s=_shutter_seconds(path, raw, is_cihx),
        n_frames=ints["n_frames"],
        width=ints["width"],
        height=ints["height"],
        color_bit=ints["color_bit"],
        effective_bit=effective_bit,
        comment=raw.get("comment", ("", ""))[1],
        trigger_frame=trigger_frame,
    )


def _check_data(header: VideoHeader) -> None:
    mraw = header.mraw_path
    if not mraw.is_file():
        raise PhotronError(f"{mraw}: data file not found (header {header.header_path})")
    actual = mraw.stat().st_size
    expected = header.expected_size
    if actual == expected:
        return
    n, h, w, bits = header.n_frames, header.height, header.width, header.color_bit
    whole, rest = divmod(actual, header.frame_bytes)
    message = (
        f"{mraw}: expected {expected} bytes ({n} frames of {w}x{h} px at {bits} bit, from "
        f"{header.header_path}) but found {actual} bytes, which would hold {whole} frames"
    )
    if rest:
        message += f" plus {rest} bytes"
    # A size that fits another storage depth exactly almost always means a wrong 'Color Bit'.
    for other in SUPPORTED_BITS:
        if other != bits and n * w * h * other == 8 * actual:
            message += f"; the size matches {n} frames at {other} bit, is the bit depth wrong?"
    raise PhotronError(message)


def read_header(path: str | Path) -> VideoHeader:
    """The header of a recording, checked against its data.

    Parameters
    ----------
    path
        A ``.cih`` or ``.cihx`` header.

    Returns
    -------
    VideoHeader
        Frame count, size, bit depth, frame rate, shutter, trigger frame and the ``.mraw`` path.

    Raises
    ------
    PhotronError
        The header cannot be parsed, or its ``.mraw`` is missing or of another size.
    """
    header = parse_header(path)
    _check_data(header)
    return header


# --------------------------------------------------------------------------------------------
# 12-bit packing
# --------------------------------------------------------------------------------------------


def _unpack12(packed: np.ndarray, dtype: np.dtype | type = np.uint16) -> np.ndarray:
    """(..., k, 3) uint8 byte triplets -> (..., 2k) pixels of ``dtype``.

    Reads straight from `packed` (e.g. a memory map); only its last axis must be contiguous.
    """
    packed = np.asarray(packed)
    # Bytes (b0, b1) and (b1, b2) read as overlapping big-endian uint16 hold px0 in the top 12
    # bits and px1 in the low 12 bits: one shift or mask per pixel, no temporaries.
    px0_word = packed[..., 0:2].view(">u2")[..., 0]
    px1_word = packed[..., 1:3].view(">u2")[..., 0]
    out = np.empty(packed.shape[:-1] + (2,), dtype=dtype)
    # Writing straight into a float output spares the caller a second pass to convert.
    np.right_shift(px0_word, 4, out=out[..., 0], casting="unsafe")
    np.bitwise_and(px1_word, 0x0FFF, out=out[..., 1], casting="unsafe")
    return out.reshape(packed.shape[:-2] + (2 * packed.shape[-2],))


def _pack12(frames: np.ndarray) -> np.ndarray:
    """(n, h, w) integers in 0..4095 with even h*w -> flat uint8 bytes."""
    pairs = frames.reshape(frames.shape[0], -1, 2)
    p0 = pairs[..., 0].astype(np.uint16)
    p1 = pairs[..., 1].astype(np.uint16)
    out = np.empty(pairs.shape[:-1] + (3,), dtype=np.uint8)
    out[..., 0] = p0 >> 4
    out[..., 1] = ((p0 & 0x0F) << 4) | (p1 >> 8)
    out[..., 2] = p1 & 0xFF
    return out.reshape(-1)


# --------------------------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------------------------


def _check_slice(name: str, s: Any) -> slice:
    if not isinstance(s, slice):
        raise TypeError(f"{name} must be a slice, got {type(s).__name__}")
    return s


def _local_slice(indices: range, offset: int) -> slice:
    """Slice selecting `indices` from an array whose element 0 is index `offset`."""
    start = indices[0] - offset
    stop = indices[-1] - offset + (1 if indices.step > 0 else -1)
    return slice(start, stop if stop >= 0 else None, indices.step)


def _check_unchanged(file: BinaryIO, header: VideoHeader) -> None:
    """Refuse to read a mapped file that has shrunk since it was opened: touching a page past
    its new end raises SIGBUS, which kills the process without a word."""
    size = os.fstat(file.fileno()).st_size
    if size < header.expected_size:
        raise PhotronError(
            f"{header.mraw_path}: shrank to {size} bytes while being read (its header gives "
            f"{header.expected_size}); is another program writing it?"
        )


class Video:
    """Lazy, memory-mapped access to a Photron recording; opening reads no pixel data.

    Parameters
    ----------
    path
        The ``.cih`` or ``.cihx`` header; the ``.mraw`` with the same stem sits beside it.
        8-bit, 12-bit packed and 16-bit data are read.

    Raises
    ------
    PhotronError
        The header is unreadable or does not match its data (size, frame count, bit depth); the
        message names the file and the mismatch.

    Examples
    --------
    >>> video = Video("run07.cihx")  # doctest: +SKIP
    >>> first = video.read(frames=slice(0, 1))[0]  # (height, width) uint16  # doctest: +SKIP
    """

    header: VideoHeader

    def __init__(self, path: str | Path) -> None:
        self.header = read_header(path)
        self._map: np.ndarray | None = None
        self._file: BinaryIO | None = None

    def __len__(self) -> int:
        return self.header.n_frames

    def __repr__(self) -> str:
        h = self.header
        return (
            f"Video({str(h.header_path)!r}, {h.n_frames} frames {h.width}x{h.height} "
            f"{h.color_bit}-bit @ {h.frame_rate:g} fps)"
        )

    @property
    def shape(self) -> tuple[int, int, int]:
        """(n_frames, height, width)."""
        return self.header.shape

    # Pickling a memmap would copy the whole recording, so workers re-open the file instead.
    def __getstate__(self) -> dict[str, Any]:
        return {"header": self.header}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.header = state["header"]
        self._map = None
        self._file = None

    def __enter__(self) -> Video:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        """Drop the memory map (it is re-created on the next read)."""
        self._map = None
        if self._file is not None:
            self._file.close()
            self._file = None

    def _memmap(self) -> np.ndarray:
        if self._map is None or self._file is None:
            h = self.header
            if h.color_bit == 8:
                dtype, shape = np.dtype(np.uint8), h.shape
            elif h.color_bit == 16:
                dtype, shape = np.dtype("<u2"), h.shape
            elif h.width % 2 == 0:
                # Even rows start on a byte triplet, so rows and column pairs are plain axes.
                dtype, shape = np.dtype(np.uint8), (h.n_frames, h.height, h.width // 2, 3)
            else:
                dtype, shape = np.dtype(np.uint8), (h.n_frames, h.frame_bytes)
            try:
                self._file = open(h.mraw_path, "rb")  # noqa: SIM115 - held as long as the map
                self._map = np.memmap(self._file, dtype=dtype, mode="r", shape=shape)
            except OSError as err:  # e.g. no address space left for a huge recording
                self.close()
                raise PhotronError(f"{h.mraw_path}: cannot be mapped ({err.strerror})") from None
        _check_unchanged(self._file, self.header)
        return self._map

    def read(
        self,
        frames: slice = slice(None),
        rows: slice = slice(None),
        cols: slice = slice(None),
        dtype: np.dtype | type = np.uint16,
    ) -> np.ndarray:
        """Frames[frames, rows, cols] as (n, h, w) ``dtype``, touching only the bytes needed.

        For 12-bit packed data only the byte range of the requested rows/cols is unpacked.
        """
        h = self.header
        fs = _check_slice("frames", frames)
        rs = _check_slice("rows", rows)
        cs = _check_slice("cols", cols)
        fr = range(*fs.indices(h.n_frames))
        rr = range(*rs.indices(h.height))
        cr = range(*cs.indices(h.width))
        if not (fr and rr and cr):
            return np.zeros((len(fr), len(rr), len(cr)), dtype=dtype)
        mm = self._memmap()
        if h.color_bit != 12:
            return np.array(mm[fs, rs, cs], dtype=dtype)
        if h.width % 2 == 0:
            first_pair = min(cr) // 2
            last_pair = max(cr) // 2
            # Gathering the strided triplets first is faster than unpacking through the stride.
            pixels = _unpack12(np.ascontiguousarray(mm[fs, rs, first_pair : last_pair + 1]), dtype)
            # A view into the freshly unpacked block (never into the file): no copy needed.
            return pixels[:, :, _local_slice(cr, 2 * first_pair)]
        return self._read12_gather(mm[fs], rr, cr).astype(dtype, copy=False)

    def _read12_gather(self, mm: np.ndarray, rr: range, cr: range) -> np.ndarray:
        # Odd widths put rows at half-triplet offsets, so gather each pixel's two bytes.
        idx = np.asarray(rr, dtype=np.int64)[:, None] * self.header.width + np.asarray(cr)
        is_odd = (idx & 1).astype(bool)
        first = 3 * (idx >> 1) + is_odd
        lo, hi = int(first.min()), int(first.max()) + 2
        block = np.asarray(mm[:, lo:hi])
        a = block[:, first - lo].astype(np.uint16)
        b = block[:, first - lo + 1].astype(np.uint16)
        return np.where(is_odd, ((a & 0x0F) << 8) | b, (a << 4) | (b >> 4)).astype(np.uint16)

    def iter_chunks(
        self,
        chunk_frames: int,
        rows: slice = slice(None),
        cols: slice = slice(None),
        dtype: np.dtype | type = np.uint16,
    ) -> Iterator[tuple[int, np.ndarray]]:
        """(first frame index, block) over the whole record, bounded memory."""
        if chunk_frames <= 0:
            raise ValueError(f"chunk_frames must be positive, got {chunk_frames}")
        for start in range(0, self.header.n_frames, chunk_frames):
            yield start, self.read(slice(start, start + chunk_frames), rows, cols, dtype)


# --------------------------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------------------------


def _format_number(value: float) -> str:
    if float(value).is_integer():
        return str(int(value))
    # Shortest text that parses back to the same float, without exponent notation.
    return np.format_float_positional(value, trim="-")


def _format_shutter(shutter_s: float) -> str:
    # Real cameras write '1/N'; keep that when the exposure is such a fraction.
    inverse = 1.0 / shutter_s
    denominator = round(inverse)
    if denominator >= 1 and math.isclose(inverse, denominator, rel_tol=1e-9, abs_tol=0.0):
        return f"1/{denominator}"
    return _format_number(shutter_s)


def _encoder(header_path: Path, color_bit: int) -> Callable[[np.ndarray], np.ndarray]:
    max_value = (1 << color_bit) - 1

    def encode(frames: np.ndarray) -> np.ndarray:
        info = np.iinfo(frames.dtype)
        if info.min < 0 or info.max > max_value:
            lo, hi = int(frames.min()), int(frames.max())
            if lo < 0 or hi > max_value:
                raise ValueError(
                    f"{header_path}: pixel values {lo}..{hi} do not fit {color_bit} bit "
                    f"(0..{max_value})"
                )
        if color_bit == 8:
            return np.ascontiguousarray(frames, dtype=np.uint8).reshape(-1)
        return _pack12(frames)

    return encode


def _stream_frames(
    header_path: Path, file: Any, chunks: Iterable[np.ndarray], color_bit: int
) -> tuple[int, int, int]:
    """Encode and write chunks; return (n_frames, height, width)."""
    encode = _encoder(header_path, color_bit)
    n_frames = 0
    frame_shape: tuple[int, int] | None = None
    for i, chunk in enumerate(chunks):
        frames = np.asarray(chunk)
        if frames.ndim != 3:
            raise ValueError(
                f"{header_path}: chunk {i} has shape {frames.shape}, expected (n, height, width)"
            )
        if frames.dtype.kind not in "ui":
            raise ValueError(
                f"{header_path}: chunk {i} has dtype {frames.dtype}, expected integer pixels"
            )
        if frame_shape is None:
            height, width = frames.shape[1:]
            if height <= 0 or width <= 0:
                raise ValueError(f"{header_path}: frames of {width}x{height} px are empty")
            if color_bit == 12 and (width * height) % 2:
                raise ValueError(
                    f"{header_path}: 12-bit packing needs an even width*height, got "
                    f"{width}x{height}"
                )
            frame_shape = (height, width)
        elif frames.shape[1:] != frame_shape:
            raise ValueError(
                f"{header_path}: chunk {i} has frames of {frames.shape[1:]} (height, width), "
                f"earlier chunks had {frame_shape}"
            )
        if frames.shape[0] == 0:
            continue
        file.write(memoryview(encode(frames)))
        n_frames += frames.shape[0]
    if frame_shape is None or n_frames == 0:
        raise ValueError(f"{header_path}: no frames to write")
    return n_frames, frame_shape[0], frame_shape[1]


def _cih_text(
    *,
    n_frames: int,
    height: int,
    width: int,
    color_bit: int,
    frame_rate: float,
    shutter_s: float,
    comment: str,
    camera: str,
    date: str,
    time: str,
    trigger_frame: int,
) -> str:
    lines = [
        "#Camera Information Header",
        f"Date : {date}",
        f"Time : {time}",
        f"Camera Type : {camera}",
        f"Record Rate(fps) : {_format_number(frame_rate)}",
        f"Shutter Speed(s) : {_format_shutter(shutter_s)}",
        f"Total Frame : {n_frames}",
        f"Original Total Frame : {n_frames}",
        # Photron numbers frames relative to the trigger, so the first saved one is -trigger.
        f"Start Frame : {-trigger_frame}",
        f"Correct Trigger Frame : {trigger_frame}",
        f"Image Width : {width}",
        f"Image Height : {height}",
        "Color Type : Mono",
        f"Color Bit : {color_bit}",
        "File Format : MRaw",
        f"EffectiveBit Depth : {color_bit}",
        "EffectiveBit Side : Lower",
        f"Comment Text : {comment}",
    ]
    return "\n".join(lines) + "\n"


def recording_of(header: VideoHeader) -> dict:
    """``write_video``'s recording settings of an existing video: to write an edited copy."""
    return {
        "color_bit": header.color_bit,
        "frame_rate": header.frame_rate,
        "shutter_s": header.shutter_s,
        "trigger_frame": header.trigger_frame,
    }


def write_video(
    header_path: str | Path,
    chunks: Iterable[np.ndarray],
    *,
    color_bit: int,
    frame_rate: float,
    shutter_s: float,
    comment: str = "",
    camera: str = "granular-impact virtual camera",
    date: str = "2026/01/01",
    time: str = "00:00",
    trigger_frame: int = 0,
) -> VideoHeader:
    """Write .mraw + .cih atomically (temporary names, then rename; nothing left behind on error).

    `chunks` are successive (n, h, w) integer blocks of frames; `color_bit` is 8 or 12 (packed
    like Photron); `trigger_frame` is the index of the frame at impact/trigger.
    """
    header_path = Path(header_path)
    if header_path.suffix.lower() != ".cih":
        raise ValueError(f"{header_path}: the writer produces .cih headers, use that extension")
    if color_bit not in WRITABLE_BITS:
        raise ValueError(f"{header_path}: color_bit must be 8 or 12, got {color_bit}")
    for name, number in (("frame_rate", frame_rate), ("shutter_s", shutter_s)):
        if not (math.isfinite(number) and number > 0):
            raise ValueError(f"{header_path}: {name} must be positive and finite, got {number}")
    if trigger_frame < 0:
        raise ValueError(f"{header_path}: trigger_frame must be >= 0, got {trigger_frame}")
    for name, text in (("comment", comment), ("camera", camera), ("date", date), ("time", time)):
        # A line break would end the header line and corrupt the following keys.
        if "\n" in text or "\r" in text:
            raise ValueError(f"{header_path}: {name} must be a single line, got {text!r}")

    mraw_path = header_path.with_suffix(".mraw")
    # The data are renamed into place first (the inner block ends first), then the header.
    with atomic_path(header_path) as tmp_header, atomic_path(mraw_path) as tmp_mraw:
        with open(tmp_mraw, "wb") as file:
            n_frames, height, width = _stream_frames(header_path, file, chunks, color_bit)
        if trigger_frame >= n_frames:
            raise ValueError(
                f"{header_path}: trigger_frame {trigger_frame} is beyond the {n_frames} frames"
            )
        text = _cih_text(
            n_frames=n_frames,
            height=height,
            width=width,
            color_bit=color_bit,
            frame_rate=frame_rate,
            shutter_s=shutter_s,
            comment=comment,
            camera=camera,
            date=date,
            time=time,
            trigger_frame=trigger_frame,
        )
        tmp_header.write_bytes(text.encode("utf-8"))
        # Remove an old header first so it is never paired with the new data.
        header_path.unlink(missing_ok=True)
    return read_header(header_path)
