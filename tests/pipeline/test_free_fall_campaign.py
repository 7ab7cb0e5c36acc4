"""The free-fall check on the virtual camera's own tracks: every run of the session's small
campaign falls at g before its impact (1 ms of pretrigger and a light gate 1 cm above the bed
leave 2.6 to 7 ms), while the same tracks in other units, and a video whose header gives half
its frame rate, are refused through the command line."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from granular_impact.analysis.config import SmoothingConfig
from granular_impact.analysis.kinematics import (
    FALL_TOLERANCE,
    KinematicsError,
    fall_acceleration,
    read_track,
    track_kinematics,
)
from tests.helpers import G, run_cli

pytestmark = pytest.mark.full  # the full tier: scripts/test.sh --full

#: A flat intruder's run: without the contact row its impact is found as well as with it.
RUN = "sand_s0_w3.8_h16_1"
#: (t, z) factors: z in m and mm instead of cm, t in ms, a header of 15 000 and 60 000 frames/s.
UNITS = [(1.0, 0.01), (1.0, 10.0), (1000.0, 1.0), (2.0, 1.0), (0.5, 1.0)]


def _runs(small_campaign) -> pd.DataFrame:
    runs = pd.read_csv(small_campaign["raw"] / "runs.csv").set_index("run")
    tracks = pd.read_csv(small_campaign["tracks"] / "summary.csv").set_index("run")
    return runs.join(tracks["contact_row_px"])


def test_every_run_falls_at_g(small_campaign) -> None:
    """Measured on the small campaign: a/g 0.954 to 1.119, its standard error 0.010 to 0.069 g;
    each deviation is within the tolerance or within 3 standard errors, well inside the rule."""
    for run, row in _runs(small_campaign).iterrows():
        t, z, bridged = read_track(small_campaign["tracks"] / f"{run}.csv", 40)
        contact = row.contact_row_px * row.cm_per_px
        _, summary = track_kinematics(
            t, z, bridged, row.mass_kg, row.slope, SmoothingConfig(), G, contact, run
        )
        before = ~bridged & (t < summary["t_impact_s"])
        a, sigma = fall_acceleration(t[before], z[before], G)
        assert abs(a - G) < max(FALL_TOLERANCE * G, 3.0 * sigma), (run, a / G, sigma / G)


@pytest.mark.parametrize(("factor_t", "factor_z"), UNITS)
def test_every_run_in_other_units_is_refused(small_campaign, factor_t, factor_z) -> None:
    for run, row in _runs(small_campaign).iterrows():
        t, z, bridged = read_track(small_campaign["tracks"] / f"{run}.csv", 40)
        contact = row.contact_row_px * row.cm_per_px * factor_z
        with pytest.raises(KinematicsError, match=f"{run}: .*times g"):
            track_kinematics(
                t * factor_t,
                z * factor_z,
                bridged,
                row.mass_kg,
                row.slope,
                SmoothingConfig(),
                G,
                contact,
                run,
            )


@pytest.mark.parametrize(("factor_t", "factor_z"), UNITS)
def test_a_flat_run_in_other_units_is_refused_without_its_contact_row(
    small_campaign, factor_t, factor_z
) -> None:
    """The command line's default, the impact found with g: a 3.67 m/s drop's track in m, mm or
    ms gave v_i = 0.037, 36.7 or 0.011 m/s with exit 0."""
    row = _runs(small_campaign).loc[RUN]
    t, z, bridged = read_track(small_campaign["tracks"] / f"{RUN}.csv", 40)
    with pytest.raises(KinematicsError, match=f"{RUN}: .*Likely: z_cm in m"):
        track_kinematics(
            t * factor_t, z * factor_z, bridged, row.mass_kg, 0.0, SmoothingConfig(), G, None, RUN
        )


@pytest.mark.parametrize("contact", [True, False])
def test_a_header_at_half_the_frame_rate_is_refused(
    small_campaign, tmp_path: Path, contact
) -> None:
    """15 000 frames/s in the header of a 30 000 frames/s video: v_i came out 1.83 m/s and K_i
    four times low, with exit 0."""
    for suffix in (".cih", ".mraw"):
        shutil.copy(small_campaign["raw"] / "videos" / f"{RUN}{suffix}", tmp_path / f"v{suffix}")
    header = tmp_path / "v.cih"
    header.write_text(
        header.read_text().replace("Record Rate(fps) : 30000", "Record Rate(fps) : 15000")
    )
    track = tmp_path / "track.csv"
    assert run_cli("track", header, "--cm-per-px", 0.04, "-o", track).returncode == 0
    assert np.median(np.diff(pd.read_csv(track)["t_s"])) == pytest.approx(1 / 15000)
    row = _runs(small_campaign).loc[RUN]
    extra = ["--contact-row-px", row.contact_row_px] if contact else []
    done = run_cli("kinematics", track, "--mass-kg", 0.101, *extra, "-o", tmp_path / "k.csv")
    assert done.returncode == 2, done.stderr
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and str(track) in lines[0] and "frame rate" in lines[0]
    assert not (tmp_path / "k.csv").exists()
