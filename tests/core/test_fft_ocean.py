"""Tessendorf FFT ocean: calibrated heights, travelling waves, exact normals and Jacobian."""

import hashlib
import math
import os

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, fft_ocean, spectra

G = 9.80665  # standard gravity, m/s²


def _heights(p, seeds, t=0.0):
    for s in seeds:
        o = FFTOcean(OceanParams.from_dict({**p.to_dict(), "seed": s}))
        yield o.evaluate(t, ("displacement",))["displacement"][..., 2]


@pytest.mark.parametrize("u10", [5.0, 10.0, 20.0])
def test_fully_developed_pm_tiles_have_the_pm_height(u10):
    # Tile = 8 peak wavelengths, so the grid resolves the peak and the tail.
    wp = spectra.peak_frequency(OceanParams(spectrum="pierson_moskowitz", wind_speed=u10))
    p = OceanParams(
        spectrum="pierson_moskowitz",
        wind_speed=u10,
        resolution=256,
        tile_size=8 * 2 * math.pi * G / wp**2,
        choppiness=0.0,
    )
    hs = np.mean([4 * h.std() for h in _heights(p, range(20))])
    assert hs == pytest.approx(0.2202 * u10**2 / G, rel=0.03)


@pytest.mark.parametrize(
    ("name", "depth", "spread"),
    [
        ("jonswap", math.inf, "hasselmann"),
        ("tma", 8.0, "donelan_banner"),
        ("phillips", math.inf, "cos2s"),
    ],
)
def test_tile_height_variance_is_m0(name, depth, spread):
    p0 = OceanParams(spectrum=name, wind_speed=9.0, fetch=40e3, depth=depth, spreading=spread)
    wp = spectra.peak_frequency(p0)
    p = OceanParams.from_dict(
        {**p0.to_dict(), "tile_size": 8 * 2 * math.pi * G / wp**2, "resolution": 256}
    )
    omega = np.linspace(1e-3, 60 * wp, 600001)
    m0 = np.sum(spectra.frequency_spectrum(p, omega)) * (omega[1] - omega[0])
    hs = np.mean([4 * h.std() for h in _heights(p, range(20))])
    assert hs == pytest.approx(4 * math.sqrt(m0), rel=0.03)


@pytest.mark.parametrize("wind_direction", [0.0, 2.2, -1.0])
def test_waves_travel_downwind(wind_direction):
    p = OceanParams(
        wind_speed=10.0,
        wind_direction=wind_direction,
        tile_size=300.0,
        resolution=128,
        choppiness=0.0,
        seed=5,
    )
    o = FFTOcean(p)
    dt = 1.0
    h0 = o.evaluate(10.0, ("displacement",))["displacement"][..., 2]
    h1 = o.evaluate(10.0 + dt, ("displacement",))["displacement"][..., 2]
    # Cross-correlation peak: h1(x) ≈ h0(x − s).
    corr = np.fft.ifft2(np.conj(np.fft.fft2(h0)) * np.fft.fft2(h1)).real
    i, j = np.unravel_index(np.argmax(corr), corr.shape)
    n, dx = p.resolution, p.tile_size / p.resolution
    shift = np.array([(i + n // 2) % n - n // 2, (j + n // 2) % n - n // 2]) * dx
    wind = np.array([math.cos(wind_direction), math.sin(wind_direction)])
    assert shift @ wind > 0.5 * np.linalg.norm(shift) > 0
    # ...at about the phase speed of the energetic waves (peak: g/ω_p).
    c_peak = G / spectra.peak_frequency(p)
    assert 0.4 * c_peak * dt < shift @ wind < 1.6 * c_peak * dt


def _spectral_derivative(field, size, axis):
    n = field.shape[axis]
    k = np.fft.fftfreq(n, size / n) * 2 * np.pi
    k[n // 2] = 0.0  # Nyquist: not representable for a real field
    shape = [1, 1]
    shape[axis] = n
    return np.fft.ifft(1j * k.reshape(shape) * np.fft.fft(field, axis=axis), axis=axis).real


@pytest.mark.parametrize("chop", [0.0, 0.8, 1.6])
def test_normals_and_jacobian_match_derivatives_of_the_returned_surface(chop):
    p = OceanParams(wind_speed=14.0, tile_size=150.0, resolution=128, choppiness=chop, seed=2)
    f = FFTOcean(p).evaluate(7.5)
    d = f["displacement"]
    deriv = {
        (c, a): _spectral_derivative(d[..., c], p.tile_size, a) for c in range(3) for a in range(2)
    }
    rx = np.stack([1 + deriv[0, 0], deriv[1, 0], deriv[2, 0]], axis=-1)
    ry = np.stack([deriv[0, 1], 1 + deriv[1, 1], deriv[2, 1]], axis=-1)
    n = np.cross(rx, ry)
    n /= np.linalg.norm(n, axis=-1, keepdims=True)
    cosang = np.clip(np.sum(n * f["normal"], axis=-1), -1, 1)
    assert np.degrees(np.arccos(cosang)).max() < 0.05
    np.testing.assert_allclose(np.linalg.norm(f["normal"], axis=-1), 1.0, atol=1e-12)
    jac = rx[..., 0] * ry[..., 1] - rx[..., 1] * ry[..., 0]
    np.testing.assert_allclose(f["jacobian"], jac, atol=1e-9)
    assert abs(f["jacobian"].mean() - 1.0) < 1e-4


def test_folds_grow_with_choppiness():
    base = OceanParams(wind_speed=18.0, tile_size=200.0, resolution=128, seed=4)
    folded = []
    for chop in (0.0, 0.5, 1.0, 2.0, 3.0, 5.0, 8.0):
        p = OceanParams.from_dict({**base.to_dict(), "choppiness": chop})
        jac = FFTOcean(p).evaluate(3.0, ("jacobian",))["jacobian"]
        folded.append(np.mean(jac < 0))
    assert folded[0] == 0.0
    assert all(b >= a for a, b in zip(folded, folded[1:], strict=False))
    assert folded[-1] > 0.05


def test_no_choppiness_means_no_horizontal_motion():
    f = FFTOcean(OceanParams(choppiness=0.0, resolution=64)).evaluate(2.0)
    assert np.all(f["displacement"][..., :2] == 0)
    assert np.all(f["jacobian"] == 1.0)


def test_no_wind_is_flat_and_finite():
    f = FFTOcean(OceanParams(wind_speed=0.0, resolution=32)).evaluate(5.0)
    assert np.all(f["displacement"] == 0)
    np.testing.assert_array_equal(f["normal"][..., 2], 1.0)


def test_deterministic_whatever_the_call_order():
    p = OceanParams(resolution=64, seed=11)
    a = FFTOcean(p)
    first = a.evaluate(4.0)
    b = FFTOcean(p)
    for t in (9.0, 0.0, 123.4):
        b.evaluate(t)
    second = b.evaluate(4.0)
    for name in first:
        assert (
            hashlib.sha256(first[name].tobytes()).digest()
            == hashlib.sha256(second[name].tobytes()).digest()
        )
    other_seed = FFTOcean(OceanParams(resolution=64, seed=12)).evaluate(4.0)
    assert not np.array_equal(other_seed["displacement"], first["displacement"])


def test_transforms_on_one_thread_give_the_same_fields():
    # A bake worker turns the two-thread split off (fft_ocean.split_transforms): same bits.
    p = OceanParams(resolution=256, seed=3, choppiness=1.2)
    threaded = FFTOcean(p)
    try:
        fft_ocean.split_transforms(False)
        serial = FFTOcean(p)
    finally:
        fft_ocean.split_transforms((os.cpu_count() or 1) > 1)  # the module's default
    assert not serial._threaded
    assert threaded._threaded == ((os.cpu_count() or 1) > 1)
    for t in (0.0, 7.3):
        want, got = threaded.evaluate(t), serial.evaluate(t)
        for name in want:
            np.testing.assert_array_equal(got[name], want[name])


def test_resolution_changes_only_add_short_waves():
    # The same seed and tile at 64² and 128²: identical modes where both grids have them.
    lo = OceanParams(resolution=64, seed=9, choppiness=0.0)
    hi = OceanParams.from_dict({**lo.to_dict(), "resolution": 128})
    h_lo = FFTOcean(lo).evaluate(2.0, ("displacement",))["displacement"][..., 2]
    h_hi = FFTOcean(hi).evaluate(2.0, ("displacement",))["displacement"][..., 2]
    s_lo = np.fft.fft2(h_lo) / 64**2
    s_hi = np.fft.fft2(h_hi) / 128**2
    m = np.fft.fftfreq(64, 1 / 64).astype(int)
    keep = np.abs(m) < 32
    shared = s_hi[np.ix_(m[keep] % 128, m[keep] % 128)]
    np.testing.assert_allclose(shared, s_lo[np.ix_(keep, keep)], atol=1e-12)


def test_sample_is_periodic_and_interpolates_the_grid():
    p = OceanParams(resolution=32, tile_size=64.0, seed=1)
    o = FFTOcean(p)
    grid = o.evaluate(1.5)
    nodes = o.grid_points().reshape(-1, 2)
    on = o.sample(nodes + np.array([64.0, -128.0]), 1.5)
    np.testing.assert_allclose(on["displacement"], grid["displacement"].reshape(-1, 3), atol=1e-12)
    # Halfway between nodes [3, 5] and [4, 5] (spacing 2 m): the mean of the two.
    mid = o.sample(np.array([[7.0, 10.0]]), 1.5, ("displacement", "jacobian"))
    expected = 0.5 * (grid["displacement"][3, 5] + grid["displacement"][4, 5])
    np.testing.assert_allclose(mid["displacement"][0], expected, atol=1e-12)
    assert set(mid) == {"displacement", "jacobian"}


def test_only_requested_fields_are_returned_and_bad_names_refused():
    o = FFTOcean(OceanParams(resolution=16))
    assert set(o.evaluate(0.0, ("normal",))) == {"normal"}
    assert o.evaluate(0.0, ("displacement",), dtype=np.float32)["displacement"].dtype == np.float32
    with pytest.raises(ValueError, match="fields"):
        o.evaluate(0.0, ("height",))
    with pytest.raises(ValueError, match="t = nan"):
        o.evaluate(float("nan"))
