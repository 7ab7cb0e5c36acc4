"""Random bytes as every input the command line reads: a valid result or one refusal, never a
traceback, never a changed input.

Each example is a valid file (a .cih or .cihx header, an .mraw, a track CSV, params.yaml) with
random bytes spliced in, cut short or replaced whole. The command (``granular-impact`` in this
process, as ``main`` is the one handler) must exit 0 with its output written, or exit 2 with one
line on stderr and no output; the inputs keep their bytes either way. Derandomized, so the suite
gives the same verdict on every run; the examples are few and small to keep it quick.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granular_impact.io import photron
from granular_impact.pipeline import cli
from tests.helpers import ROOT

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full

SAMPLES = Path("/work/shared/photron-samples")
TOKENS = [
    b"",
    b"nan",
    b"inf",
    b"-1",
    b"0",
    b"1e308",
    b"1e-324",
    b"abc",
    b",",
    b"\n",
    b":",
    b"\x00",
    b"\xff\xfe",
    b"<",
    b"</cih>",
    b"*a",
    b"&a",
    b"[",
    b"{",
]
FUZZ = settings(
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)


def mutations(original: bytes) -> st.SearchStrategy[bytes]:
    """``original`` with a random splice, cut short, or replaced by random bytes."""
    where = st.integers(0, len(original))
    insert = st.one_of(st.binary(max_size=48), st.sampled_from(TOKENS))

    def splice(at: int, cut: int, new: bytes) -> bytes:
        return original[:at] + new + original[at + cut :]

    return st.one_of(
        st.builds(splice, where, st.integers(0, 16), insert),
        where.map(lambda n: original[:n]),
        st.binary(max_size=512),
    )


def outcome(args: list[str], inputs: list[Path], output: Path | None) -> None:
    """Run the command; check the verdict and that no input changed."""
    before = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in inputs if p.exists()}
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main([*args, *(["-o", str(output)] if output else [])])
    after = {p: hashlib.sha256(p.read_bytes()).hexdigest() for p in before}
    assert after == before, "an input changed"
    lines = stderr.getvalue().strip().splitlines()
    assert code in (0, 2), stderr.getvalue()
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("granular-impact "), lines
        assert output is None or not output.exists(), "a refused command wrote its output"
    elif output is not None:
        assert output.is_file()


@pytest.fixture(scope="module")
def small_video(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A 60-frame 12-bit recording of a bright band falling half a px a frame on a dark
    background, clear of the frame's sides (a band across the whole width may be cut by them,
    and the tracker asks for a --roi)."""
    folder = tmp_path_factory.mktemp("video")
    rows = np.arange(48)[None, :, None]
    centre = 8 + np.arange(60)[:, None, None] * 0.5
    across = (np.abs(np.arange(32) - 15.5) < 5)[None, None, :]
    frames = 300 + 3000 * np.exp(-0.5 * ((rows - centre) / 2.0) ** 2) * across
    photron.write_video(
        folder / "v.cih",
        [frames.astype(np.uint16)],
        color_bit=12,
        frame_rate=30000,
        shutter_s=2e-5,
        trigger_frame=5,
    )
    return folder / "v.cih"


def _recording(folder: Path, header: bytes, header_name: str, mraw: bytes) -> Path:
    path = folder / header_name
    path.write_bytes(header)
    path.with_suffix(".mraw").write_bytes(mraw)
    return path


@FUZZ
@given(data=st.data())
def test_random_cih_headers(small_video: Path, data) -> None:
    header = data.draw(mutations(small_video.read_bytes()))
    with tempfile.TemporaryDirectory() as tmp:
        path = _recording(Path(tmp), header, "v.cih", small_video.with_suffix(".mraw").read_bytes())
        out = Path(tmp) / "t.csv"
        outcome(["track", str(path), "--cm-per-px", "0.04"], [path, path.with_suffix(".mraw")], out)


@FUZZ
@given(data=st.data())
def test_random_cihx_headers(data) -> None:
    header = data.draw(mutations((SAMPLES / "ball_12bit.cihx").read_bytes()))
    with tempfile.TemporaryDirectory() as tmp:
        path = _recording(Path(tmp), header, "b.cihx", (SAMPLES / "ball_12bit.mraw").read_bytes())
        out = Path(tmp) / "t.csv"
        outcome(["track", str(path), "--cm-per-px", "0.04"], [path, path.with_suffix(".mraw")], out)


@FUZZ
@given(data=st.data())
def test_random_mraw_data(small_video: Path, data) -> None:
    raw = small_video.with_suffix(".mraw").read_bytes()
    noise = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1))).bytes(len(raw))
    mraw = data.draw(st.one_of(mutations(raw), st.just(noise)))
    with tempfile.TemporaryDirectory() as tmp:
        path = _recording(Path(tmp), small_video.read_bytes(), "v.cih", mraw)
        out = Path(tmp) / "t.csv"
        outcome(["track", str(path), "--cm-per-px", "0.04"], [path, path.with_suffix(".mraw")], out)


@pytest.fixture(scope="module")
def track_csv(small_campaign, tmp_path_factory: pytest.TempPathFactory) -> bytes:
    return (small_campaign["tracks"] / "sand_s0_w3.8_h16_1.csv").read_bytes()


@FUZZ
@given(data=st.data())
def test_random_track_csv(track_csv: bytes, data) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path, out = Path(tmp) / "track.csv", Path(tmp) / "k.csv"
        path.write_bytes(data.draw(mutations(track_csv)))
        events = Path(tmp) / "events.csv"
        outcome(
            ["kinematics", str(path), "--mass-kg", "0.101", "--events", str(events)], [path], out
        )
        assert events.exists() == out.exists()


@FUZZ
@given(data=st.data())
def test_random_params(data) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "params.yaml"
        shutil.copy(ROOT / "params.yaml", path)
        path.write_bytes(data.draw(mutations(path.read_bytes())))
        outcome(["check-params", str(path)], [path], None)


def test_the_unchanged_inputs_give_results(small_video: Path, track_csv: bytes, tmp_path) -> None:
    """The control: without mutation every command succeeds, so the fuzzing reaches past the
    first check instead of being refused there."""
    for header in (small_video, SAMPLES / "ball_12bit.cihx"):
        outcome(["track", str(header), "--cm-per-px", "0.04"], [header], tmp_path / "t.csv")
        assert (tmp_path / "t.csv").is_file()
        (tmp_path / "t.csv").unlink()
    (tmp_path / "track.csv").write_bytes(track_csv)
    outcome(
        ["kinematics", str(tmp_path / "track.csv"), "--mass-kg", "0.101"],
        [tmp_path / "track.csv"],
        tmp_path / "k.csv",
    )
    assert (tmp_path / "k.csv").is_file()
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        assert cli.main(["check-params", str(ROOT / "params.yaml")]) == 0
