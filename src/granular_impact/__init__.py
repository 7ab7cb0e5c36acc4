"""Granular impact: from raw high-speed videos of conical intruders to the manuscript."""

__version__ = "0.1.0"
