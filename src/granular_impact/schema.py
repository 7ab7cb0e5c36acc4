"""Field helpers for the ``...Config`` dataclasses that mirror the sections of params.yaml.

A field's metadata carries its bounds or its allowed choices; ``params.load`` checks every value
against them, and the command line checks its options against the same fields. This module
imports nothing numerical, so that loading params.yaml stays quick in every stage.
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
