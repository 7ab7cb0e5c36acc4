"""Field helpers for the ``...Config`` dataclasses that mirror the sections of the params files.

A field's metadata carries its bounds or its allowed choices; ``params.load`` checks every value
against them, and the command line checks its options against the same fields. The bounds
of a recording (frames, frame rate, frame size) are here too: params.yaml, the Photron reader
and the kinematics all check against the same numbers, and the names of groups and planned
runs, which params.yaml refers to. This module imports nothing
numerical, so that loading params.yaml stays quick in every stage.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Any


def bounded(default: Any = dataclasses.MISSING, **bounds: float) -> Any:
    """A numeric field with bounds (``gt``, ``ge``, ``lt``, ``le``), checked on load."""
    return field(default=default, metadata=bounds)


def choice(*choices: Any) -> Any:
    """A field that must take one of ``choices``."""
    return field(metadata={"choices": choices})


def group_label(target: str, slope: float, width_cm: float) -> str:
    """The name of the runs of one intruder in one target, ``<target>_s<slope>_w<width>``: the
    drag stage's tables and the truth models are named so."""
    return f"{target}_s{slope:g}_w{width_cm:g}"


def run_label(target: str, slope: float, width_cm: float, height_cm: float, repeat: int) -> str:
    """A planned drop's run id, e.g. ``sand_s1.4_w3.8_h90_1``."""
    return f"{group_label(target, slope, width_cm)}_h{height_cm:g}_{repeat}"


#: Frames in one record at most. A high-speed camera's memory sets it: a FASTCAM SA-Z's 128 GB
#: holds about 1.3 million 12-bit frames of 256 x 256 px (a drop needs tens of thousands);
#: sizes derived from a frame count (a header's, a params value's) are checked against it
#: before any allocation.
MAX_FRAMES = 2_000_000
#: Record rates (frames/s): 1 is below any high-speed camera's slowest setting, and the fastest
#: cameras (e.g. Shimadzu's HPV-X2) reach 10 million.
MIN_FRAME_RATE, MAX_FRAME_RATE = 1.0, 1.0e7
#: Pixels per frame: 2^24 (4096 x 4096) is beyond every high-speed sensor (the largest reach
#: about 4 Mpx at full rate, e.g. 2048 x 1952); a larger frame is a corrupt header or a typo.
MAX_FRAME_PIXELS = 2**24
