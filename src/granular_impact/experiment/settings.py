"""The virtual experiment's settings that the manuscript quotes, written by the
``virtual_settings`` stage to ``reports/stages/virtual_experiment.json``.

The manuscript stage reads no key of virtual/params.yaml, so that a lab's build (which has no
such file) and the virtual build share one stage; the virtual build hands the text its
settings through this report instead, beside the checks' reports.
"""

from __future__ import annotations

from granular_impact.analysis.config import CollapseConfig
from granular_impact.experiment.config import Experiment

_PHYSICS = (
    "drag_coefficient",
    "tip_coefficient",
    "tip_min_slope",
    "bearing_factor",
    "static_saturation_cm",
    "cone_friction",
    "fluctuation_amplitude",
    "correlation_grains",
    "container_depth_cm",
)
_SCATTER = ("packing_rel", "tilt_deg", "surface_cm")
_CAMERA = (
    "bit_depth",
    "roi_width_px",
    "flicker_rel",
    "flicker_hz",
    "vignetting",
    "prnu_rel",
    "hot_pixels",
)
_SCENE = ("ejecta_count", "shake_px", "shake_hz")
_ACCELEROMETER = ("full_scale_g", "bandwidth_hz", "sample_rate_hz")


def quoted_settings(config: Experiment, collapse: CollapseConfig) -> dict:
    """The force law's constants, the scatter, the camera and the scene it films, the
    accelerometer's range and rates, and the mean h (kg/m) the model gives the flat intruder of
    the shape family (``collapse``)."""
    target = collapse.shape_target
    rho_kg_m3 = 1000.0 * config.targets[target].grain_density_g_cm3
    width_m = collapse.shape_width_cm / 100.0
    return {
        "physics": {key: getattr(config.physics, key) for key in _PHYSICS},
        "scatter": {key: getattr(config.scatter, key) for key in _SCATTER},
        "camera": {key: getattr(config.camera, key) for key in _CAMERA},
        "scene": {key: getattr(config.scene, key) for key in _SCENE},
        "accelerometer": {key: getattr(config.accelerometer, key) for key in _ACCELEROMETER},
        # The mean drag at s = 0, where the tip term vanishes: C rho_g w^2.
        "flat_h_kg_m": {target: config.physics.drag_coefficient * rho_kg_m3 * width_m**2},
    }
