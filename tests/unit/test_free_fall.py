"""The free fall before impact checked against g, and g against the Earth's: a track in metres or
millimetres, with t in ms, or read at half or twice its frame rate is refused by the function
and by the command line with the factor it falls at named; so are a --g or constants.g_m_s2
outside the Earth's surface gravity. Right tracks pass, and so do falls too short and noisy to
tell."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.special import ndtr, stdtrit

from granular_impact.analysis.collapse import CollapseError
from granular_impact.analysis.config import CollapseConfig, SmoothingConfig
from granular_impact.analysis.kinematics import (
    FALL_SIGMAS,
    FALL_TOLERANCE,
    KinematicsError,
    check_free_fall,
    fall_acceleration,
    kinematics,
)
from granular_impact.pipeline import cli
from granular_impact.stages.collapse import collapse_campaign
from granular_impact.stages.kinematics import kinematics_campaign
from tests.helpers import MASS, G, constant_drag_track, write_track

#: The tracker's white noise: 0.007 px of 0.04 cm (virtual/params.yaml, ensemble).
NOISE_M = 0.007 * 4e-4

#: How each fault rewrites a right track's (t, z), and the factor on g it then falls at.
FAULTS = {
    "z in m": (lambda t, z: (t, z / 100.0), 0.01),
    "z in mm": (lambda t, z: (t, z * 10.0), 10.0),
    "t in ms": (lambda t, z: (t * 1000.0, z), 1e-6),
    "header 15000 frames/s": (lambda t, z: (t * 2.0, z), 0.25),
    "header 60000 frames/s": (lambda t, z: (t / 2.0, z), 4.0),
}


def _track(v_i: float, noise_m: float = NOISE_M, seed: int = 0) -> tuple[np.ndarray, ...]:
    """A drop of constant f and b with 3 ms of free fall before impact, plus tracking noise."""
    t, z, _ = constant_drag_track(v_i, 1.3e-5)
    return t, z + np.random.default_rng(seed).normal(0.0, noise_m, z.size)


def _main(*args: object) -> tuple[int, str]:
    """``granular-impact ARGS`` in this process: its exit status and stderr."""
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = cli.main([str(a) for a in args])
    return code, stderr.getvalue()


def _factor(message: str) -> float:
    """The factor on g a refusal reports."""
    return float(re.search(r"([-+\d.e]+) times g", message).group(1))


@pytest.mark.parametrize("v_i", [1.0, 3.0, 6.0])
@pytest.mark.parametrize("fault", list(FAULTS))
def test_a_track_in_other_units_is_refused_with_its_factor(tmp_path: Path, fault, v_i) -> None:
    """With the contact row the frames before impact are the whole 3 ms of free fall: every
    fault is refused, at the factor it makes (measured within 20 %)."""
    edit, factor = FAULTS[fault]
    path = write_track(tmp_path / "track.csv", *edit(*_track(v_i)))
    with pytest.raises(KinematicsError, match=r"track\.csv: .*times g.*Likely: z_cm in m") as err:
        kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)
    assert _factor(str(err.value)) == pytest.approx(factor, rel=0.2)


@pytest.mark.parametrize("fault", list(FAULTS))
def test_without_a_contact_row_the_fault_is_refused_too(tmp_path: Path, fault) -> None:
    """Without the contact row the impact is found with g itself; a track falling slower than g
    moves it into the record's first frames, one falling faster is caught up to the velocity's
    peak (an exact track: the stretches there are shorter than the whole fall)."""
    edit, _ = FAULTS[fault]
    path = write_track(tmp_path / "track.csv", *edit(*_track(3.0, noise_m=0.0)))
    with pytest.raises(KinematicsError, match=r"track\.csv: .*Likely: z_cm in m"):
        kinematics(path, MASS, 0.0, SmoothingConfig(), G)


@pytest.mark.parametrize("v_i", [1.0, 2.0, 3.0, 4.5, 6.0])
@pytest.mark.parametrize("contact", [0.0, None])
@pytest.mark.parametrize("g", [G, 9.78, 9.85])
def test_right_tracks_pass(tmp_path: Path, v_i, contact, g) -> None:
    """Noisy right tracks pass, also analysed with another g of the Earth's surface."""
    path = write_track(tmp_path / "track.csv", *_track(v_i, seed=int(v_i * 10)))
    summary = kinematics(path, MASS, 0.0, SmoothingConfig(), g, z_contact_cm=contact)[1]
    assert summary["v_i_m_s"] == pytest.approx(v_i, rel=2e-3)


@pytest.mark.parametrize("scale", [1.0, 10.0])
def test_a_fall_too_short_and_noisy_to_tell_is_not_refused(tmp_path: Path, scale) -> None:
    """0.2 ms of free fall at 0.05 px: a standard error of tens of g, so neither cm nor mm is
    refused for noise (the fault is left to a segment that can tell)."""
    t, z = _track(3.0, noise_m=0.05 * 4e-4)
    late = t > -0.0002
    path = write_track(tmp_path / "track.csv", t[late], z[late] * scale)
    kinematics(path, MASS, 0.0, SmoothingConfig(), G, z_contact_cm=0.0)


@pytest.mark.parametrize(
    "ratio", [1 + sign * (FALL_TOLERANCE + d) for sign in (-1, 1) for d in (-0.01, 0.01)]
)
def test_an_exact_fall_is_held_to_the_tolerance(ratio) -> None:
    t = np.arange(90) / 30000.0
    z = 0.5 * ratio * G * t**2
    everywhere = np.ones(t.size, bool)
    if abs(ratio - 1.0) > FALL_TOLERANCE:
        with pytest.raises(KinematicsError, match=f"{ratio:.3g} times g"):
            check_free_fall(t, z, everywhere, np.zeros(t.size), t[-1] + 1e-9, G, None)
    else:
        check_free_fall(t, z, everywhere, np.zeros(t.size), t[-1] + 1e-9, G, None)


def test_a_noisy_fall_is_refused_only_beyond_its_standard_errors() -> None:
    """The rule itself: refused when |a - g| > max(FALL_TOLERANCE g, t_q sigma_a), t_q the
    Student's t of FALL_SIGMAS on the fit's degrees of freedom. A fall at 1.6 g over 3 ms is
    refused at little noise and passes at much, as its standard error says."""
    t = np.arange(90) / 30000.0
    verdicts = []
    for noise_px in (0.002, 0.005, 0.01, 0.02, 0.04, 0.08):
        rng = np.random.default_rng(int(noise_px * 1000))
        z = 2.0 * t + 0.8 * G * t**2 + rng.normal(0.0, noise_px * 4e-4, t.size)
        a, sigma = fall_acceleration(t, z, G)
        rule = abs(a - G) > max(FALL_TOLERANCE * G, stdtrit(t.size - 3, ndtr(FALL_SIGMAS)) * sigma)
        try:
            check_free_fall(t, z, np.ones(t.size, bool), np.zeros(t.size), t[-1] + 1e-9, G, None)
            verdicts.append(False)
        except KinematicsError:
            verdicts.append(True)
        assert verdicts[-1] == rule, (noise_px, a / G, sigma / G)
    assert verdicts[0] and not verdicts[-1]


def test_fall_acceleration_is_exact_on_a_parabola_on_any_clock() -> None:
    t = 3600.0 + np.arange(100) / 30000.0  # a lab's clock an hour in
    a, sigma = fall_acceleration(t, 0.1 + 2.0 * (t - 3600) + 4.5 * (t - 3600) ** 2, G)
    assert a == pytest.approx(9.0, rel=1e-6) and sigma < 1e-3


@pytest.mark.parametrize("fault", list(FAULTS))
@pytest.mark.parametrize("contact", [True, False])
def test_the_command_line_refuses_a_track_in_other_units(tmp_path: Path, fault, contact) -> None:
    edit, _ = FAULTS[fault]
    path = write_track(
        tmp_path / "track.csv", *edit(*_track(3.0, noise_m=0.0 if not contact else NOISE_M))
    )
    out = tmp_path / "kin.csv"
    extra = ["--contact-row-px", 0.0] if contact else []
    code, stderr = _main("kinematics", path, "--mass-kg", MASS, *extra, "-o", out)
    assert code == 2, stderr
    assert len(stderr.strip().splitlines()) == 1
    assert str(path) in stderr and "Likely: z_cm in m" in stderr
    assert not out.exists()


def test_the_command_line_takes_a_right_track(tmp_path: Path) -> None:
    path = write_track(tmp_path / "track.csv", *_track(3.0))
    code, stderr = _main("kinematics", path, "--mass-kg", MASS, "-o", tmp_path / "kin.csv")
    assert code == 0, stderr


@pytest.mark.parametrize("g", ["100", "0", "9.5", "9.9", "981", "nan", "-9.81"])
def test_a_gravity_off_the_earth_is_refused_on_the_command_line(tmp_path: Path, g) -> None:
    path = write_track(tmp_path / "track.csv", *_track(3.0))
    out = tmp_path / "kin.csv"
    code, stderr = _main("kinematics", path, "--mass-kg", MASS, "--g", g, "-o", out)
    assert code == 2, stderr
    assert f"--g = {float(g)!r} is out of range; it must be the Earth's surface gravity" in stderr
    assert len(stderr.strip().splitlines()) == 1 and not out.exists()


def test_a_gravity_off_the_earth_is_refused_by_the_stages(tmp_path: Path) -> None:
    """constants.g_m_s2 is checked before any file is read or written."""
    with pytest.raises(KinematicsError, match=r"constants.g_m_s2 = 100.0 is out of range"):
        kinematics_campaign(
            tmp_path / "raw", tmp_path / "tracks", tmp_path / "kin", SmoothingConfig(), 100.0
        )
    with pytest.raises(CollapseError, match=r"constants.g_m_s2 = 0.0 is out of range"):
        collapse_campaign(
            tmp_path / "raw",
            tmp_path / "kin",
            tmp_path / "drag",
            tmp_path / "collapse",
            tmp_path / "collapse.json",
            CollapseConfig(),
            0.0,
        )
    assert list(tmp_path.iterdir()) == []
