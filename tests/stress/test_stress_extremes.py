"""The edges of the accepted parameter space, one test each: calm and gale, a puddle and the deep,
tiny and huge tiles, long runs, choppiness far past folding, every spectrum × spreading.
Floating-point faults are errors here (divide, overflow, invalid), so no silent NaN or inf."""

import dataclasses
import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, spectra
from ocean_gerstner.core.params import SPECTRA
from ocean_gerstner.core.spreading import SPREADINGS

G = 9.80665  # standard gravity, m/s²
RES = 32


@pytest.fixture(autouse=True)
def _fp_faults_raise():
    # Underflow (exp of a large negative number) is benign and everywhere in spectra.
    with np.errstate(divide="raise", over="raise", invalid="raise", under="ignore"):
        yield


def _points(size, n=400, seed=0):
    return np.random.default_rng(seed).uniform(-size, size, (n, 2))


def _check_fft(p, t=0.0):
    f = FFTOcean(p).evaluate(t)
    for name, value in f.items():
        assert np.all(np.isfinite(value)), name
    np.testing.assert_allclose(np.linalg.norm(f["normal"], axis=-1), 1.0, atol=1e-6)
    return f


def _check_gerstner(p, count=24, t=0.0):
    w = WaveSet.from_spectrum(p, count)
    f = w.evaluate(_points(p.tile_size), t)
    for name, value in f.items():
        assert np.all(np.isfinite(value)), name
    np.testing.assert_allclose(np.linalg.norm(f["normal"], axis=-1), 1.0, atol=1e-6)
    assert np.min(f["jacobian"]) >= (1.0 - w.steepness_sum) ** 2 - 1e-9
    return w, f


@pytest.mark.filterwarnings("error::RuntimeWarning")
def test_no_wind_is_an_exactly_flat_sea():
    p = OceanParams(wind_speed=0.0, resolution=RES, choppiness=1.0)
    with np.errstate(all="raise"):  # even underflow: a calm computes nothing small
        f = FFTOcean(p).evaluate(12.0)
        w = WaveSet.from_spectrum(p, 16)
        g = w.evaluate(_points(50.0), 12.0)
    for out in (f, g):
        assert np.all(out["displacement"] == 0.0)
        assert np.all(out["normal"] == np.array([0.0, 0.0, 1.0]))
        assert np.all(out["jacobian"] == 1.0)


@pytest.mark.parametrize("u10", [0.01, 60.0])
def test_weakest_and_strongest_wind(u10):
    p0 = OceanParams(spectrum="pierson_moskowitz", wind_speed=u10, resolution=64)
    wp = spectra.peak_frequency(p0)
    # A tile of 8 peak wavelengths holds the sea's energy; at 0.01 m/s that is under a
    # millimetre, below the smallest tile allowed, so only the Gerstner set is calibrated there.
    tile = 8 * 2 * math.pi * G / wp**2
    p = dataclasses.replace(p0, tile_size=min(max(tile, 0.01), 1e5))
    f = _check_fft(p, t=5.0)
    hs_pm = 0.2202 * u10**2 / G
    if tile >= 0.01:
        assert 4 * np.std(f["displacement"][..., 2]) == pytest.approx(hs_pm, rel=0.3)
    w, _ = _check_gerstner(p)
    assert 4 * math.sqrt(np.sum(w.amplitude**2) / 2) == pytest.approx(hs_pm, rel=0.01)


@pytest.mark.parametrize("depth", [0.1, math.inf])
def test_shallowest_and_deepest_water(depth):
    p = OceanParams(spectrum="tma", wind_speed=12.0, depth=depth, tile_size=100.0, resolution=RES)
    _check_fft(p, t=3.0)
    w, _ = _check_gerstner(p, t=3.0)
    if depth < 1:  # the depth factor removes almost all energy: ½ω²h/g at the peak
        assert np.sum(w.amplitude**2) / 2 < 1e-2 * spectra.spectral_moment_m0(
            dataclasses.replace(p, spectrum="jonswap")
        )


@pytest.mark.parametrize("fetch", [1.0, 1e7])
def test_shortest_and_longest_fetch(fetch):
    u = 15.0
    p = OceanParams(spectrum="jonswap", wind_speed=u, fetch=fetch, tile_size=50.0, resolution=RES)
    _check_fft(p, t=1.0)
    w, _ = _check_gerstner(p, t=1.0)
    # JONSWAP's energy law Hs = 0.0016·sqrt(x)·U²/g, x = gF/U² capped at full development.
    x = min(G * fetch / u**2, spectra.FULLY_DEVELOPED_FETCH["energy_law"])
    hs = 0.0016 * math.sqrt(x) * u**2 / G
    assert 4 * math.sqrt(np.sum(w.amplitude**2) / 2) == pytest.approx(hs, rel=0.01)


@pytest.mark.parametrize("tile_size", [1.0, 1e4])
def test_smallest_and_largest_tile(tile_size):
    p = OceanParams(wind_speed=10.0, tile_size=tile_size, resolution=64)
    # Expected variance of the tile, as a direct lattice sum of S(k)·Δk² (an independent route):
    # a 1 m tile holds only the tail, a 10 km one the long waves. A few modes dominate, so the
    # measured variance is averaged over seeds.
    n, dk = p.resolution, 2 * math.pi / tile_size
    m = np.arange(-n // 2 + 1, n // 2)
    kx, ky = np.meshgrid(m * dk, m * dk, indexing="ij")
    var = np.sum(spectra.wavevector_spectrum(p, kx, ky)) * dk**2
    got = [
        np.var(_check_fft(dataclasses.replace(p, seed=s), t=2.0)["displacement"][..., 2])
        for s in range(16)
    ]
    assert np.mean(got) == pytest.approx(var, rel=0.3)
    _check_gerstner(p, t=2.0)


def _direct_heights(ocean, pts, t):
    """h(x) = Σ w·Re(h̃(k,t)·e^{ik·x}) over the half spectrum (w = 2 off the ky = 0 column, whose
    real part is the sum of both halves' contributions), phases ω·t wrapped in float64."""
    kx, ky, h0, h0m, omega = (np.asarray(a) for a in ocean.modes)
    theta = np.remainder(omega * t, 2 * np.pi)
    ht = h0 * np.exp(-1j * theta) + h0m * np.exp(1j * theta)
    weight = np.where(ky == 0, 1.0, 2.0)
    keep = ht != 0
    phase = pts[:, :1] * kx[keep][None, :] + pts[:, 1:] * ky[keep][None, :]
    return np.real(np.exp(1j * phase) @ (weight[keep] * ht[keep]))


@pytest.mark.parametrize("t", [0.0, 1e6, 1e8])
def test_long_runs_match_a_direct_float64_sum(t):
    p = OceanParams(wind_speed=9.0, tile_size=80.0, resolution=RES, choppiness=0.0, seed=7)
    ocean = FFTOcean(p)
    got = ocean.evaluate(t, ("displacement",))["displacement"][..., 2]
    idx = np.random.default_rng(1).integers(0, RES, (12, 2))
    pts = idx * (p.tile_size / RES)
    ref = _direct_heights(ocean, pts, t)
    err = np.max(np.abs(got[idx[:, 0], idx[:, 1]] - ref))
    hs = 4 * np.std(got)
    assert err < 1e-9 * hs, f"t = {t:g} s: max |FFT − direct sum| = {err:.3e} m = {err / hs:.2e} Hs"
    _check_gerstner(p, t=t)


def test_choppiness_far_above_one_folds_without_nan():
    p = OceanParams(wind_speed=15.0, tile_size=100.0, resolution=64, choppiness=10.0, seed=3)
    f = _check_fft(p, t=4.0)
    assert np.mean(f["jacobian"] < 0) > 0.05  # folds, as λ ≫ 1 must
    # Gerstner clamps Q to 1 (no loops); an explicit set at Σ Q|k|A = 5 loops but stays finite.
    w, _ = _check_gerstner(p, t=4.0)
    assert w.steepness_sum == pytest.approx(1.0)
    loops = WaveSet(w.amplitude, w.wavevector, w.omega, w.phase, 5.0 * w.steepness)
    g = loops.evaluate(_points(50.0, 4000), 4.0)
    assert all(np.all(np.isfinite(v)) for v in g.values())
    np.testing.assert_allclose(np.linalg.norm(g["normal"], axis=-1), 1.0, atol=1e-6)
    assert np.mean(g["jacobian"] < 0) > 0


@pytest.mark.parametrize("spreading", SPREADINGS)
@pytest.mark.parametrize("spectrum", SPECTRA)
def test_every_spectrum_and_spreading(spectrum, spreading):
    for swell in (0.0, 1.0):
        p = OceanParams(
            spectrum=spectrum,
            spreading=spreading,
            swell=swell,
            wind_speed=11.0,
            depth=15.0,
            fetch=30e3,
            tile_size=120.0,
            resolution=RES,
        )
        f = _check_fft(p, t=6.0)
        assert np.std(f["displacement"][..., 2]) > 0
        _check_gerstner(p, t=6.0)
