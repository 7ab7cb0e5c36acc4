"""Intruder shapes: a cone of slope s on a cylinder of width w.

The same code gives the penetrated width used by the force law of the virtual experiment and
the silhouettes drawn in figure 1, so the picture and the physics cannot drift apart.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Intruder:
    """A conical intruder; ``slope`` s = l_tip / (w / 2), s = 0 is the flat cylinder."""

    slope: float
    width_cm: float
    mass_kg: float

    @property
    def tip_length_cm(self) -> float:
        """Height of the conical tip, l_tip = s w / 2."""
        return self.slope * self.width_cm / 2.0

    @property
    def label(self) -> str:
        """Short stable name, e.g. ``s1.4_w3.8``."""
        return f"s{self.slope:g}_w{self.width_cm:g}"

    def effective_width_m(self, depth_m: np.ndarray | float) -> np.ndarray:
        """Width of the intruder at the bed surface when its tip is at ``depth_m``.

        min(2 z / s, w) for a cone, w for the flat cylinder (from z = 0), 0 above the surface.
        """
        z = np.asarray(depth_m, dtype=float)
        w = self.width_cm / 100.0
        if self.slope == 0.0:
            return np.where(z >= 0.0, w, 0.0)
        return np.clip(2.0 * z / self.slope, 0.0, w)

    def silhouette_cm(self, body_height_cm: float) -> tuple[np.ndarray, np.ndarray]:
        """Closed outline (x, y) of the side view, tip at the origin, y upward."""
        half = self.width_cm / 2.0
        tip = self.tip_length_cm
        top = tip + body_height_cm
        x = np.array([0.0, half, half, -half, -half, 0.0])
        y = np.array([0.0, tip, top, top, tip, 0.0])
        return x, y
