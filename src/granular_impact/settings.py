"""Fields of the configuration dataclasses: the bounds and choices params.yaml must meet."""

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
