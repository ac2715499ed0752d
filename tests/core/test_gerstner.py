"""Gerstner wave sets: no loops under the steepness bound, periodicity,
exact normals, spectral calibration."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, WaveSet, dispersion, spectra

G = 9.80665  # standard gravity, m/s²


def _dense_grid(size, n):
    x = np.linspace(0, size, n)
    return np.stack(np.meshgrid(x, x, indexing="ij"), axis=-1).reshape(-1, 2)


@pytest.mark.parametrize("q", [0.3, 0.7, 1.0])
@pytest.mark.parametrize("spectrum", ["jonswap", "pierson_moskowitz"])
def test_no_loops_when_global_steepness_at_most_one(q, spectrum):
    p = OceanParams(spectrum=spectrum, wind_speed=15.0, seed=3)
    w = WaveSet.from_spectrum(p, count=48, steepness=q)
    assert w.steepness_sum == pytest.approx(q)
    pts = _dense_grid(120.0, 300)
    for t in (0.0, 3.3, 71.0):
        jac = w.evaluate(pts, t, ("jacobian",))["jacobian"]
        assert jac.min() > 0
        assert jac.min() >= (1 - q) ** 2 - 1e-12


def test_random_wave_sets_with_bounded_steepness_never_loop():
    rng = np.random.default_rng(0)
    for _ in range(20):
        m = rng.integers(1, 12)
        k = rng.normal(size=(m, 2)) * rng.uniform(0.05, 2.0)
        a = rng.uniform(0.01, 1.0, m)
        q = rng.uniform(0, 1, m)
        kn = np.hypot(*k.T)
        q *= rng.uniform(0.2, 1.0) / np.sum(q * kn * a)  # Σ Q|k|A ≤ 1
        w = WaveSet(a, k, np.sqrt(G * kn), rng.uniform(0, 6.28, m), q)
        jac = w.evaluate(rng.uniform(-50, 50, (20000, 2)), rng.uniform(0, 100), "jacobian")
        assert jac["jacobian"].min() >= (1 - w.steepness_sum) ** 2 - 1e-12


def test_single_wave_is_time_periodic_and_travels_along_k():
    k = np.array([[0.3, 0.4]])
    omega = math.sqrt(G * 0.5)
    w = WaveSet([0.5], k, [omega], [0.2], [0.8])
    pts = np.random.default_rng(2).uniform(0, 30, (200, 2))
    period = 2 * math.pi / omega
    for t in (0.0, 5.0, 1e4):
        a = w.evaluate(pts, t)
        b = w.evaluate(pts, t + period)
        for name in a:
            np.testing.assert_allclose(a[name], b[name], atol=1e-9)
    # A crest at x0 at t = 0 sits at x0 + c·t·k̂ at time t (c = ω/|k|).
    khat = k[0] / 0.5
    x0 = -0.2 / 0.5 * khat  # θ = k·x + 0.2 = 0 there
    t = 1.3
    x1 = x0 + omega / 0.5 * t * khat
    z = w.evaluate(np.array([x0, x1]), [0, 0][0] * 0 + 0.0, "displacement")["displacement"][0, 2]
    z1 = w.evaluate(x1[None], t, "displacement")["displacement"][0, 2]
    assert z == pytest.approx(0.5) and z1 == pytest.approx(0.5)


def test_normals_tangents_and_jacobian_are_exact_derivatives():
    p = OceanParams(wind_speed=12.0, seed=7)
    w = WaveSet.from_spectrum(p, count=32, steepness=0.9)
    pts = np.random.default_rng(3).uniform(0, 100, (400, 2))
    t, h = 6.0, 1e-5
    f = w.evaluate(pts, t)

    def position(q):
        d = w.evaluate(q, t, "displacement")["displacement"]
        return d + np.column_stack([q, np.zeros(len(q))])

    rx = (position(pts + [h, 0]) - position(pts - [h, 0])) / (2 * h)
    ry = (position(pts + [0, h]) - position(pts - [0, h])) / (2 * h)
    n = np.cross(rx, ry)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    assert np.degrees(np.arccos(np.clip(np.sum(n * f["normal"], 1), -1, 1))).max() < 1e-3
    np.testing.assert_allclose(
        f["tangent"], rx / np.linalg.norm(rx, axis=1, keepdims=True), atol=1e-7
    )
    np.testing.assert_allclose(
        f["binormal"], ry / np.linalg.norm(ry, axis=1, keepdims=True), atol=1e-7
    )
    np.testing.assert_allclose(f["jacobian"], rx[:, 0] * ry[:, 1] - rx[:, 1] * ry[:, 0], atol=1e-7)


@pytest.mark.parametrize("count", [4, 16, 64, 256])
def test_from_spectrum_energy_sums_to_m0_and_waves_follow_dispersion(count):
    p = OceanParams(spectrum="tma", wind_speed=11.0, depth=12.0, fetch=50e3, seed=1)
    w = WaveSet.from_spectrum(p, count)
    omega = np.linspace(1e-3, 30, 300001)
    m0 = np.sum(spectra.frequency_spectrum(p, omega)) * (omega[1] - omega[0])
    assert np.sum(w.amplitude**2 / 2) == pytest.approx(m0, rel=0.005)
    kn = np.hypot(*w.wavevector.T)
    np.testing.assert_allclose(w.omega, dispersion.angular_frequency(kn, 12.0), rtol=1e-10)


def test_from_spectrum_spreads_directions_around_the_wind():
    p = OceanParams(wind_speed=10.0, wind_direction=1.0, spreading="cos2s", seed=4)
    w = WaveSet.from_spectrum(p, count=64)
    angles = np.arctan2(w.wavevector[:, 1], w.wavevector[:, 0])
    mean = np.angle(np.sum(w.amplitude**2 * np.exp(1j * angles)))
    assert mean == pytest.approx(1.0, abs=0.15)
    spread = np.angle(np.exp(1j * (angles - 1.0)))
    assert np.std(spread) > 0.2  # not all on one ray
    assert len(np.unique(np.round(angles, 6))) == 64


def test_min_wavelength_leaves_out_short_waves():
    p = OceanParams(wind_speed=10.0)
    w = WaveSet.from_spectrum(p, count=64, min_wavelength=8.0)
    assert np.all(2 * np.pi / np.hypot(*w.wavevector.T) >= 8.0 - 1e-9)


def test_bad_arguments_are_refused():
    p = OceanParams()
    with pytest.raises(ValueError, match="count = 0"):
        WaveSet.from_spectrum(p, 0)
    with pytest.raises(ValueError, match=r"steepness = 1.5 is outside the allowed range \[0, 1\]"):
        WaveSet.from_spectrum(p, 8, steepness=1.5)
    with pytest.raises(ValueError, match="wavevector has shape"):
        WaveSet([1.0, 2.0], [[1.0, 0.0]], [1.0, 1.0], [0.0, 0.0], [0.5, 0.5])
    with pytest.raises(ValueError, match="amplitude must be finite"):
        WaveSet([np.nan], [[1.0, 0.0]], [1.0], [0.0], [0.5])


def test_no_wind_gives_a_flat_finite_set():
    w = WaveSet.from_spectrum(OceanParams(wind_speed=0.0), 16)
    f = w.evaluate(np.zeros((3, 2)), 10.0)
    assert np.all(f["displacement"] == 0) and np.all(f["jacobian"] == 1)


@pytest.mark.parametrize("t", [0.0, 37.25, 1e6])
def test_point_evaluator_matches_the_direct_sum(t):
    """The tabulated angle-sum evaluation (one matrix product a frame) against the direct sum
    of WaveSet.evaluate: equal within float32 rounding of its table."""
    from ocean_gerstner.core.gerstner import PointEvaluator

    p = OceanParams(wind_speed=12.0, spreading="cos2s", choppiness=1.0, seed=4)
    waves = WaveSet.from_spectrum(p, count=48, steepness=0.9)
    pts = np.random.default_rng(1).uniform(-150.0, 150.0, size=(5000, 2))
    want = waves.evaluate(pts, t)
    got = PointEvaluator(waves, pts).evaluate(t)
    scale = waves.amplitude.sum()
    np.testing.assert_allclose(got["displacement"], want["displacement"], rtol=0, atol=2e-6 * scale)
    for name in ("normal", "tangent", "binormal"):
        np.testing.assert_allclose(got[name], want[name], rtol=0, atol=2e-6)
    np.testing.assert_allclose(got["jacobian"], want["jacobian"], rtol=0, atol=2e-6)
