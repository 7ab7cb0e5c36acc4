"""The ADXL377 accelerometer carried by some intruders.

It senses the specific force along its axis (pointing down, +z): (a - g) / g in units of g, so it
reads 0 in free fall and about -h v^2 / (m g) during penetration. The analog output passes a
one-pole low-pass at the set bandwidth, is sampled, clipped at full scale and digitised.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from granular_impact.experiment.config import AccelerometerConfig

#: Substeps of the analog filter per output sample; the filter is exact for inputs that are
#: constant over a substep, so the error is that of sampling the true a(t) this finely.
_SUBSTEPS = 200


def record(
    acceleration: Callable[[np.ndarray], np.ndarray],
    t_first: float,
    t_last: float,
    cfg: AccelerometerConfig,
    g: float,
    rng: np.random.Generator,
) -> pd.DataFrame:
    """Samples ``t_s, specific_force_g`` between two times of the camera clock.

    ``acceleration(t)`` is the true acceleration (m/s^2) at camera-clock times ``t``. The sample
    clock runs free: its phase against the camera is random. The filter starts settled at 0,
    since the intruder has been falling freely for far longer than the filter time constant.
    """
    period = 1.0 / cfg.sample_rate_hz
    phase = rng.uniform(0.0, period)
    times = np.arange(t_first + phase, t_last, period)
    dt = period / _SUBSTEPS
    fine = t_first + phase - period + dt * np.arange(1, (times.size + 1) * _SUBSTEPS + 1)
    specific = (acceleration(fine - 0.5 * dt) - g) / g
    decay = np.exp(-2.0 * np.pi * cfg.bandwidth_hz * dt)
    filtered = _one_pole(specific, decay)
    sampled = filtered[_SUBSTEPS - 1 :: _SUBSTEPS][: times.size]
    noise_rms = cfg.noise_density_g_rthz * np.sqrt(np.pi / 2.0 * cfg.bandwidth_hz)
    reading = sampled + noise_rms * rng.standard_normal(times.size)
    lsb = 2.0 * cfg.full_scale_g / (2**cfg.adc_bits - 1)
    reading = np.clip(np.rint(reading / lsb) * lsb, -cfg.full_scale_g, cfg.full_scale_g)
    return pd.DataFrame({"t_s": times, "specific_force_g": reading})


def _one_pole(x: np.ndarray, decay: float) -> np.ndarray:
    """y[n] = decay y[n-1] + (1 - decay) x[n], from y = 0."""
    return lfilter([1.0 - decay], [1.0, -decay], x)
