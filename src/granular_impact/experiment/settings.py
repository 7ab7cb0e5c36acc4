"""The virtual experiment's settings that the manuscript quotes, written by the
``virtual_settings`` stage to ``reports/stages/virtual_experiment.json``.

The manuscript stage reads no key of virtual/params.yaml, so that a lab's build (which has no
such file) and the virtual build share one stage; the virtual build hands the text its
settings through this report instead, beside the checks' reports.
"""

from __future__ import annotations

import dataclasses

from granular_impact.analysis.config import CollapseConfig
from granular_impact.experiment.config import Experiment
from granular_impact.experiment.synthesis import force_law
from granular_impact.geometry import Intruder

_PHYSICS = (
    "drag_coefficient",
    "tip_coefficient",
    "tip_min_slope",
    "static_saturation_cm",
    "reference_width_cm",
    "reference_density_g_cm3",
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
    accelerometer's range and rates, the bed's exponents, and the mean h (kg/m) the model gives
    the flat intruder of the shape family (``collapse``)."""
    target = collapse.shape_target
    flat = Intruder(0.0, collapse.shape_width_cm, config.intruder.mass_kg)
    return {
        "bed": {
            "name": config.synthesize.bed,
            **dataclasses.asdict(config.beds[config.synthesize.bed]),
        },
        "physics": {key: getattr(config.physics, key) for key in _PHYSICS},
        "scatter": {key: getattr(config.scatter, key) for key in _SCATTER},
        "camera": {key: getattr(config.camera, key) for key in _CAMERA},
        "scene": {key: getattr(config.scene, key) for key in _SCENE},
        "accelerometer": {key: getattr(config.accelerometer, key) for key in _ACCELEROMETER},
        "bearing_factor": {name: t.bearing_factor for name, t in config.targets.items()},
        "trigger_gate_cm": config.camera.trigger_gate_cm,
        # The mean drag at s = 0, where the tip term vanishes (C rho_g w^2 on the default bed);
        # the same at every depth.
        "flat_h_kg_m": {target: float(force_law(config, flat, target).drag(0.0))},
    }
