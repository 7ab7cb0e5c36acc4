"""Field helpers for the ``...Config`` dataclasses that mirror the sections of the params files.

A field's metadata carries its bounds or its allowed choices; ``params.load`` checks every value
against them, and the command line checks its options against the same fields. The bounds
of a recording (frames, frame rate, frame size) are here too: params.yaml, the Photron reader
and the kinematics all check against the same numbers, and the names of groups and planned
runs, which params.yaml refers to, and the rule every name that becomes part of a file name
obeys (``is_safe_name``). This module imports nothing numerical, so that loading params.yaml
stays quick in every stage.
"""

from __future__ import annotations

import dataclasses
import re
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
#: Gravity (m/s^2) accepted, in params and options alike: the Earth's surface spans 9.764
#: (summit of Nevado Huascaran) to 9.834 (the Arctic Ocean), local anomalies add under 0.003.
#: Anything outside is another unit (981 cm/s^2, 32.2 ft/s^2, 1 "g") or a typo (98.1, 0), which
#: the impact fits and the stopping laws would use without a visible error.
GRAVITY_M_S2 = (9.75, 9.85)
#: A tonne is beyond any laboratory drop, and a pixel of a metre films none: larger values are
#: typing errors (the runs table and the virtual experiment's params share these bounds).
MAX_MASS_KG = 1000.0
MAX_CM_PER_PX = 100.0
#: Seeds are stored in int64 columns and logs.
MAX_SEED = 2**63 - 1
#: Samples/s of an accelerometer's recorder: data-acquisition cards top out near 10 MS/s.
MAX_SAMPLE_RATE = 1.0e7

#: Names that become parts of file names and table cells (targets, beds, series, run ids): at
#: most MAX_NAME characters (run ids, built of them, 100), so that a run id stays a file name.
MAX_NAME = 40
NAME_RULE = "letters, digits and _ - ., not starting with . or -, without '..'"
_NAME = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.-]*")


def is_safe_name(name: object, max_length: int = MAX_NAME) -> bool:
    """Whether ``name`` is 1 to ``max_length`` characters obeying ``NAME_RULE``: no folder
    separator or '..' (it would write elsewhere), no leading '.' (a hidden file) or '-' (an
    option), and no first character a spreadsheet runs as a formula ('=', '+', '-', '@')."""
    return (
        isinstance(name, str)
        and len(name) <= max_length
        and _NAME.fullmatch(name) is not None
        and ".." not in name
    )
