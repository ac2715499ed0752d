"""Dispersion relation: formulas against limits, inverse and derivative checks, and the
space–time spectrum of a synthesised sea lying on ω = sqrt(g k tanh(k h))."""

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, dispersion

G = 9.80665  # standard gravity, m/s²


def test_one_standard_gravity_and_the_reports_own():
    from ocean_gerstner.core import report_waves

    assert dispersion.GRAVITY == 9.80665
    assert report_waves.REPORT_GRAVITY == 9.81  # the report's scene keeps its printed value


def test_deep_and_shallow_limits():
    k = np.geomspace(1e-3, 10, 50)
    np.testing.assert_allclose(dispersion.angular_frequency(k), np.sqrt(G * k), rtol=1e-15)
    h = 0.5
    small = k[k * h < 0.01]
    np.testing.assert_allclose(
        dispersion.angular_frequency(small, h), small * np.sqrt(G * h), rtol=1e-4
    )
    big = k[k * 50 > 20]
    np.testing.assert_allclose(
        dispersion.angular_frequency(big, 50.0), np.sqrt(G * big), rtol=1e-12
    )


def test_capillary_term_matches_kelvin_minimum_phase_speed():
    # Capillary–gravity waves have their slowest phase speed (≈ 0.23 m/s) at k = sqrt(ρg/σ).
    k = np.geomspace(10, 2000, 200001)
    c = dispersion.angular_frequency(k, capillary=True) / k
    k_min = np.sqrt(1000 * G / 0.074)
    assert k[np.argmin(c)] == pytest.approx(k_min, rel=1e-3)
    assert c.min() == pytest.approx((4 * G * 0.074 / 1000) ** 0.25, rel=1e-6)


@pytest.mark.parametrize("depth", [np.inf, 10.0, 0.3])
@pytest.mark.parametrize("capillary", [False, True])
def test_group_velocity_is_the_derivative(depth, capillary):
    k = np.geomspace(1e-2, 50, 40)
    dk = k * 1e-6
    numeric = (
        dispersion.angular_frequency(k + dk, depth, capillary)
        - dispersion.angular_frequency(k - dk, depth, capillary)
    ) / (2 * dk)
    np.testing.assert_allclose(dispersion.group_velocity(k, depth, capillary), numeric, rtol=1e-6)


def test_group_velocity_limits():
    assert dispersion.group_velocity(np.array([0.0]), 4.0)[0] == pytest.approx(np.sqrt(G * 4.0))
    k = np.array([0.5])
    assert dispersion.group_velocity(k)[0] == pytest.approx(0.5 * np.sqrt(G / 0.5))


@pytest.mark.parametrize("depth", [np.inf, 10.0, 0.2])
def test_wavenumber_inverts_dispersion(depth):
    k = np.geomspace(1e-3, 30, 100)
    omega = dispersion.angular_frequency(k, depth)
    np.testing.assert_allclose(dispersion.wavenumber(omega, depth), k, rtol=1e-12)


@pytest.mark.parametrize("depth", [np.inf, 10.0])
def test_space_time_spectrum_lies_on_the_dispersion_curve(depth):
    # Heights of a wind sea on the whole grid over time; the 3-D (t, x, y) FFT puts the energy of
    # each wave vector at the ω of the dispersion relation, to within one frequency bin.
    n, size = 64, 400.0
    p = OceanParams(
        spectrum="jonswap",
        wind_speed=12.0,
        fetch=3e5,
        depth=depth,
        spreading="hasselmann",
        tile_size=size,
        resolution=n,
        choppiness=0.0,
        seed=3,
    )
    ocean = FFTOcean(p)
    frames, dt = 512, 0.25
    heights = np.stack(
        [ocean.evaluate(i * dt, ("displacement",))["displacement"][..., 2] for i in range(frames)]
    )
    window = np.hanning(frames)[:, None, None]
    spec = np.abs(np.fft.fftn(heights * window)) ** 2
    # h ∝ e^{i(k·x − ωt)}: numpy's forward FFT (e^{−i}) puts it at time bin −ω, space bin +k.
    omega_bins = -np.fft.fftfreq(frames, dt) * 2 * np.pi
    k_bins = np.fft.fftfreq(n, size / n) * 2 * np.pi
    d_omega = abs(omega_bins[1])
    energy = spec.sum(axis=0)
    strong = np.argwhere(energy > 1e-3 * energy.max())
    assert len(strong) >= 20
    for i, j in strong:
        # |ω|: bin (−ω, k) is also the wave drawn at −k travelling the other way (tested apart).
        found = abs(omega_bins[np.argmax(spec[:, i, j])])
        expected = dispersion.angular_frequency(np.hypot(k_bins[i], k_bins[j]), depth)
        assert abs(found - expected) <= d_omega, (i, j, found, expected)
