"""Phases wrapped in float64: at t = 10⁶ s the float32 output matches an extended-precision
reference to better than 1e-4 of Hs (float32 phases would not)."""

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet

T = 1e6


def _reference_heights(ocean, t, phase_dtype):
    kx, ky, h0, h0m, omega = ocean.modes
    theta = np.remainder(omega.astype(phase_dtype) * phase_dtype(t), 2 * np.pi)
    theta = theta.astype(np.float64)
    rot = np.exp(-1j * theta)
    spec = h0 * rot + h0m * np.conj(rot)
    n = ocean.resolution
    return np.fft.irfft2(spec, s=(n, n)) * n * n


def test_fft_heights_at_a_million_seconds():
    p = OceanParams(resolution=128, tile_size=120.0, wind_speed=10.0, choppiness=0.0)
    ocean = FFTOcean(p)
    got = ocean.evaluate(T, ("displacement",), dtype=np.float32)["displacement"][..., 2]
    ref = _reference_heights(ocean, T, np.longdouble)
    hs = 4 * ref.std()
    assert np.max(np.abs(got - ref)) < 1e-4 * hs
    # The test can see the fault it guards against: float32 phases are far off.
    naive = _reference_heights(ocean, T, np.float32)
    assert np.max(np.abs(naive - ref)) > 1e-2 * hs


def test_gerstner_at_a_million_seconds():
    w = WaveSet.from_spectrum(OceanParams(wind_speed=10.0), 64)
    pts = np.random.default_rng(0).uniform(0, 200, (1000, 2))
    got = w.evaluate(pts, T, ("displacement",), dtype=np.float32)["displacement"]
    ld = np.longdouble
    theta = (
        (pts.astype(ld) @ w.wavevector.T.astype(ld))
        - w.omega.astype(ld) * ld(T)
        + w.phase.astype(ld)
    )
    ref_z = np.cos(np.remainder(theta, 2 * np.pi).astype(np.float64)) @ w.amplitude
    hs = 4 * np.sqrt(np.sum(w.amplitude**2) / 2)
    assert np.max(np.abs(got[:, 2] - ref_z)) < 1e-4 * hs
    assert hs == pytest.approx(4 * np.sqrt(np.sum(w.amplitude**2 / 2)))
