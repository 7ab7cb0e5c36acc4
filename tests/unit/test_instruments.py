"""The virtual instruments against their own definitions: the accelerometer (one-pole low-pass,
noise, ADC step, clipping, free-running clock) and the camera (shot and read noise, motion blur
of the band over the exposure)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from granular_impact.experiment import accelerometer, camera
from granular_impact.experiment.config import AccelerometerConfig
from tests.helpers import load_params

PARAMS = load_params()
ACCEL = PARAMS.accelerometer
G = PARAMS.constants.g_m_s2
#: A fine ADC and no noise, so that a reading is the filtered specific force to 2.4e-5 g.
IDEAL = dataclasses.replace(ACCEL, adc_bits=24, noise_density_g_rthz=0.0)


def _record(cfg: AccelerometerConfig, specific_g, seed: int = 0, duration: float = 0.05):
    """A record of the specific force ``specific_g(t)`` (in g) from t = 0, and its clock phase."""
    phase = np.random.default_rng(seed).uniform(0.0, 1.0 / cfg.sample_rate_hz)
    table = accelerometer.record(
        lambda t: G * (1.0 + specific_g(t)), 0.0, duration, cfg, G, np.random.default_rng(seed)
    )
    return table, phase


# --- accelerometer ---------------------------------------------------------------------------


def test_step_response_is_the_one_pole_low_pass() -> None:
    """A 1 g step: y = 1 - exp(-2 pi f_c (t - t0)), within half a step of the 24-bit ADC.

    The step is put on an edge of the filter's substeps (the phase is the record's first draw),
    where the piecewise-constant integration is exact.
    """
    period = 1.0 / IDEAL.sample_rate_hz
    phase = np.random.default_rng(0).uniform(0.0, period)
    substep = period / accelerometer._SUBSTEPS
    t0 = phase + 2 * period + 37 * substep
    table, _ = _record(IDEAL, lambda t: (t >= t0).astype(float))
    t = table["t_s"].to_numpy()
    expected = np.where(t >= t0, -np.expm1(-2.0 * np.pi * IDEAL.bandwidth_hz * (t - t0)), 0.0)
    lsb = 2.0 * IDEAL.full_scale_g / (2**IDEAL.adc_bits - 1)
    error = np.abs(table["specific_force_g"].to_numpy() - expected)
    assert error.max() <= 0.5 * lsb * (1.0 + 1e-9)  # achieved 1.07e-5 g of 1.19e-5: rounding
    # Not an instantaneous reading: the first sample after the step is well short of 1 g.
    assert 0.05 < table["specific_force_g"][t >= t0].iloc[0] < 0.95


def test_noise_rms_from_density_and_bandwidth() -> None:
    """White noise of rms density x sqrt(pi/2 f_c), a one-pole filter's noise bandwidth.

    Measured at 24 bits: the 12-bit step (0.098 g) is larger than the noise (0.048 g).
    """
    cfg = dataclasses.replace(ACCEL, adc_bits=24)
    table, _ = _record(cfg, lambda t: np.zeros_like(t), seed=3, duration=40.0)
    reading = table["specific_force_g"].to_numpy()
    expected = cfg.noise_density_g_rthz * np.sqrt(np.pi / 2.0 * cfg.bandwidth_hz)
    # 20 000 samples: the rms scatters by 0.5 %; achieved -0.34 %.
    assert np.sqrt(np.mean(reading**2)) == pytest.approx(expected, rel=0.015)
    assert abs(reading.mean()) < 5.0 * expected / np.sqrt(reading.size)
    # White: consecutive samples uncorrelated (achieved 0.0055, scatter 0.007).
    assert abs(np.corrcoef(reading[:-1], reading[1:])[0, 1]) < 0.03


def test_readings_are_whole_adc_steps() -> None:
    """Every reading a multiple of LSB = 2 full scale / (2^bits - 1); a slow ramp visits every
    step between its ends, one LSB apart."""
    lsb = 2.0 * ACCEL.full_scale_g / (2**ACCEL.adc_bits - 1)
    quiet = dataclasses.replace(ACCEL, noise_density_g_rthz=0.0)
    table, _ = _record(quiet, lambda t: 3.0 * t, duration=10.0)  # 0 to 30 g
    steps = table["specific_force_g"].to_numpy() / lsb
    np.testing.assert_allclose(steps, np.rint(steps), rtol=0, atol=1e-9)
    levels = np.unique(np.rint(steps))
    assert np.array_equal(np.diff(levels), np.ones(levels.size - 1))
    assert levels.size == pytest.approx(30.0 / lsb, abs=2)


def test_clipping_at_full_scale() -> None:
    """A 500 g shock each way reads exactly +-full scale, never beyond."""
    table, _ = _record(IDEAL, lambda t: np.where(t < 0.025, 500.0, -500.0))
    t = table["t_s"].to_numpy()
    reading = table["specific_force_g"].to_numpy()
    settled = (t > 0.01) & (t < 0.025)  # 5 filter time constants after the start
    assert np.all(reading[settled] == IDEAL.full_scale_g)
    assert np.all(reading[t > 0.04] == -IDEAL.full_scale_g)
    assert np.abs(reading).max() == IDEAL.full_scale_g


def test_sample_clock_runs_free() -> None:
    """Samples one period apart, the first at a phase uniform over a period after t_first."""
    period = 1.0 / ACCEL.sample_rate_hz
    phases = []
    for seed in range(1000):
        table, phase = _record(IDEAL, lambda t: np.zeros_like(t), seed=seed, duration=0.004)
        t = table["t_s"].to_numpy()
        np.testing.assert_allclose(np.diff(t), period, rtol=1e-9)
        assert t[0] == pytest.approx(phase, abs=1e-15)
        phases.append(t[0] / period)
    phases = np.asarray(phases)
    assert phases.min() >= 0.0 and phases.max() < 1.0
    # Uniform: mean 1/2 and variance 1/12 (1000 draws scatter by 0.009 and 0.0024; achieved
    # 0.011 and -0.0015).
    assert phases.mean() == pytest.approx(0.5, abs=0.04)
    assert phases.var() == pytest.approx(1.0 / 12.0, abs=0.008)


# --- camera ----------------------------------------------------------------------------------

CAM = PARAMS.camera


@pytest.mark.parametrize("signal", [0.05, 0.4, 0.8])
def test_noise_variance_is_shot_plus_read(signal: float) -> None:
    """Variance in levels^2: signal x full^2 / electrons at full scale (shot) + (read x full)^2,
    plus the 1/12 of rounding to levels; from the camera's settings, not its own formula."""
    full = 2.0**CAM.bit_depth - 1.0
    flat = np.full((64, 128, 128), signal, dtype=np.float32)
    frames = camera._expose(flat, CAM, full, np.random.default_rng(5)).astype(float)
    shot = signal * full**2 / CAM.electrons_per_level
    read = (CAM.read_noise_levels * full) ** 2
    # 1e6 pixels: the variance scatters by 0.14 %; achieved -0.10 to -0.11 %. The mean scatters
    # by 0.03 levels; achieved 0.013-0.024.
    assert frames.var() == pytest.approx(shot + read + 1.0 / 12.0, rel=0.005)
    assert frames.mean() == pytest.approx(signal * full, abs=0.1)


@pytest.mark.parametrize("blur_px", [0.0, 0.25, 3.0, 8.0])
def test_motion_blur_is_the_travel_during_the_exposure(blur_px: float) -> None:
    """The band's exposure-averaged profile is the band (height H) convolved with its travel
    during the exposure (L = v x shutter) and the optics (sigma): it holds H rows of band, and
    its variance is (H^2 + L^2) / 12 + sigma^2."""
    height = 10.0
    scene = camera.Scene(120, 16, 60.0, 7.5, 0.0, height, 4.0)
    start = np.array([40.3])
    occupancy, level = camera.rod_layer(scene, CAM, start, start + blur_px)
    band = (level[0, :, 0].astype(float) - CAM.rod_level) / (CAM.marker_level - CAM.rod_level)
    rows = np.arange(band.size)
    mean = np.sum(rows * band) / np.sum(band)
    variance = np.sum((rows - mean) ** 2 * band) / np.sum(band)
    # Achieved: 7e-8 relative in the sum (float32 levels), 2e-5 px in the mean and 2e-4 px^2 in
    # the variance (the 0.7 px optical blur sampled at 1 px); L = 0.25 px adds 5.2e-3 px^2.
    assert np.sum(band) == pytest.approx(height, rel=5e-7)
    assert mean == pytest.approx(start[0] + 0.5 * blur_px, abs=1e-4)
    expected = (height**2 + blur_px**2) / 12.0 + CAM.psf_sigma_px**2
    assert variance == pytest.approx(expected, abs=1e-3)
    assert occupancy.shape == (1, 120, 16)
