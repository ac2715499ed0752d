"""Level of detail: the mesh cap, and predicted errors that match measured ones.

Modes are hashed per wave-vector index, so an FFT tile at resolution N is exactly the low-k
subset of a tile at a higher resolution with the same params: their difference is the waves
the smaller tile leaves out, measurable at the smaller tile's grid nodes."""

import dataclasses
import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, dispersion, lod, spectra

G = 9.80665  # standard gravity, m/s²
PRESETS = {
    "jonswap_deep": OceanParams(tile_size=200.0, choppiness=0.0),
    "tma_shallow_swell": OceanParams(
        spectrum="tma",
        depth=5.0,
        spreading="donelan_banner",
        swell=0.5,
        wind_speed=15.0,
        tile_size=400.0,
    ),
    "pm_small_tile": OceanParams(
        spectrum="pierson_moskowitz",
        spreading="cos2s",
        wind_speed=5.0,
        tile_size=50.0,
        wind_direction=0.7,
    ),
    "phillips_gale": OceanParams(
        spectrum="phillips", spreading="none", wind_speed=25.0, tile_size=1000.0
    ),
}
SEEDS = range(3)


def _hs(p):
    """Hs = 4·sqrt(m0) by an independent quadrature: a fine linear grid, not the engine's."""
    wp = spectra.peak_frequency(p)
    omega = np.linspace(wp / 10, 100 * wp, 400001)
    return 4 * math.sqrt(np.sum(spectra.frequency_spectrum(p, omega)) * (omega[1] - omega[0]))


def _heights(p, n, seed):
    q = dataclasses.replace(p, resolution=n, seed=seed)
    return FFTOcean(q).evaluate(3.0, ("displacement",))["displacement"][..., 2]


def _measured_fft_error(p, n, n_ref):
    """RMS over seeds and nodes of (N tile − N_ref tile) at the N tile's nodes, over Hs."""
    step = n_ref // n
    sq = [np.mean((_heights(p, n_ref, s)[::step, ::step] - _heights(p, n, s)) ** 2) for s in SEEDS]
    return math.sqrt(np.mean(sq)) / _hs(p)


@pytest.mark.parametrize(
    ("tile", "spacing", "pow2", "even"),
    [
        (200.0, 0.5, 256, 400),  # 400 vertices per tile
        (200.0, 0.3, 512, 666),  # 666.7: rounded down
        (10.0, 1.0, 16, 16),  # coarser than the engine's minimum: the minimum
        (1e5, 0.01, 4096, 4096),  # finer than its maximum: the maximum
        (64.0, 1.0, 64, 64),  # exact
    ],
)
def test_mesh_resolution_is_what_the_mesh_can_show(tile, spacing, pow2, even):
    assert lod.mesh_resolution(tile, spacing) == pow2
    assert lod.mesh_resolution(tile, spacing, power_of_two=False) == even


def test_fft_resolution_never_exceeds_the_mesh():
    rng = np.random.default_rng(0)
    for name, p in PRESETS.items():
        for _ in range(2):
            spacing = p.tile_size / rng.uniform(16, 600)
            for pow2 in (True, False):
                n = lod.fft_resolution(p, 1e-4, spacing, power_of_two=pow2)
                assert n <= p.tile_size / spacing and n % 2 == 0, (name, spacing)
                assert not pow2 or n & (n - 1) == 0
    # A tiny budget with a mesh gives exactly the mesh's resolution, where the error is 0.
    p = PRESETS["jonswap_deep"]
    assert lod.fft_resolution(p, 1e-6, 200.0 / 100, power_of_two=False) == 100
    assert lod.fft_error(p, 100, 200.0 / 100) == 0.0


def test_gerstner_min_wavelength_is_twice_the_spacing_and_honoured():
    assert lod.min_wavelength(0.25) == 0.5
    p = PRESETS["pm_small_tile"]
    w = WaveSet.from_spectrum(p, 64, min_wavelength=lod.min_wavelength(0.25))
    assert np.all(2 * np.pi / np.hypot(*w.wavevector.T) >= 0.5 * (1 - 1e-12))


@pytest.mark.parametrize("name", PRESETS)
def test_predicted_fft_error_matches_the_measured_one(name):
    p = PRESETS[name]
    n_ref = 256
    for n in (16, 32, 64):
        # The reference misses its own tail too: compare the band between n and n_ref, which is
        # also the mesh-relative error for a mesh with n_ref vertices per tile.
        predicted = lod.fft_error(p, n, p.tile_size / n_ref)
        measured = _measured_fft_error(p, n, n_ref)
        assert measured == pytest.approx(predicted, rel=0.08), (n, measured, predicted)


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("tolerance", [0.05, 0.02])
def test_chosen_fft_resolution_meets_the_tolerance(name, tolerance):
    p = PRESETS[name]
    spacing = p.tile_size / 256  # the mesh: its own resolution is the reference
    n = lod.fft_resolution(p, tolerance, spacing)
    assert lod.fft_error(p, n, spacing) <= tolerance
    if n < 256:
        assert _measured_fft_error(p, n, 256) <= tolerance
    if n > 16:  # and it is the smallest power of two that does
        assert _measured_fft_error(p, n // 2, 256) > tolerance


def test_without_a_mesh_the_error_is_against_unlimited_resolution():
    p = PRESETS["jonswap_deep"]
    # The S ∝ k⁻⁴ tail puts m0_cut ∝ 1/K², so doubling N about halves the error.
    e = [lod.fft_error(p, n) for n in (256, 512, 1024)]
    assert e[0] / e[1] == pytest.approx(2.0, rel=0.05)
    assert e[1] / e[2] == pytest.approx(2.0, rel=0.05)
    # And it is the mesh-relative error once the mesh is far finer than both tiles.
    assert math.hypot(
        lod.fft_error(p, 64, p.tile_size / 4096), lod.fft_error(p, 4096)
    ) == pytest.approx(lod.fft_error(p, 64), rel=1e-6)


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("spacing", [None, 0.2])
def test_predicted_gerstner_error_matches_the_band_the_waves_leave_out(name, spacing):
    p = PRESETS[name]
    # Cumulative ∫ S dω on a fine linear grid (not the engine's log grid), up to the mesh's ω.
    wp = spectra.peak_frequency(p)
    top = 100 * wp
    if spacing is not None:
        top = min(top, float(dispersion.angular_frequency(math.pi / spacing, p.depth)))
    omega = np.linspace(wp / 10, top, 200001)
    s = spectra.frequency_spectrum(p, omega)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(omega))])
    hs = _hs(p)
    min_wl = 0.0 if spacing is None else 2 * spacing
    for tolerance in (0.05, 0.02, 0.01):
        count = lod.gerstner_count(p, tolerance, spacing)
        assert lod.gerstner_error(p, count, spacing) <= tolerance
        assert lod.gerstner_error(p, count - 1, spacing) > tolerance  # and it is the smallest
    count = lod.gerstner_count(p, 0.02, spacing)
    predicted = lod.gerstner_error(p, count, spacing)
    # Energy outside [min ω_i, max ω_i] of the actual sets, averaged over seeds (heavy-tailed:
    # the end waves' draws matter, so many seeds).
    out = []
    for seed in range(64):
        w = WaveSet.from_spectrum(dataclasses.replace(p, seed=seed), count, min_wavelength=min_wl)
        lo, hi = np.interp([w.omega.min(), w.omega.max()], omega, cdf)
        out.append(lo + cdf[-1] - hi)
    measured = math.sqrt(np.mean(out)) / hs
    assert measured == pytest.approx(predicted, rel=0.15), count
    assert measured <= 0.02 * 1.15


def test_smaller_tolerance_never_means_less_detail():
    tolerances = [0.2, 0.1, 0.05, 0.02, 0.01, 0.005, 0.002]
    for p in PRESETS.values():
        n = [lod.fft_resolution(p, tol) for tol in tolerances]
        counts = [lod.gerstner_count(p, tol) for tol in tolerances]
        assert n == sorted(n) and n[-1] > n[0]
        assert counts == sorted(counts) and counts[-1] > counts[0]


def test_a_calm_needs_nothing():
    p = OceanParams(wind_speed=0.0)
    assert lod.fft_error(p, 16) == 0.0 and lod.fft_resolution(p, 0.01) == 16
    assert lod.gerstner_error(p, 1) == 0.0 and lod.gerstner_count(p, 0.01) == 1


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda: lod.fft_resolution(OceanParams(), 0.0),
            r"tolerance = 0.0 is outside .*\(0, 1\]",
        ),
        (lambda: lod.fft_resolution(OceanParams(), 1.5), r"tolerance = 1.5 is outside"),
        (lambda: lod.gerstner_count(OceanParams(), math.nan), r"tolerance = nan"),
        (lambda: lod.gerstner_count(OceanParams(), "0.1"), r"tolerance = '0.1' must be a number"),
        (lambda: lod.mesh_resolution(200.0, 0.0), r"vertex_spacing = 0.0 is outside .*\(0, inf\)"),
        (lambda: lod.mesh_resolution(200.0, math.inf), r"vertex_spacing = inf is outside"),
        (lambda: lod.mesh_resolution(-1.0, 1.0), r"tile_size = -1.0 is outside"),
        (lambda: lod.min_wavelength(-2.0), r"vertex_spacing = -2.0 is outside"),
        (
            lambda: lod.fft_error(OceanParams(), 17),
            r"resolution = 17 must be an even integer in "
            r"\[16, 4096\]",
        ),
        (
            lambda: lod.gerstner_error(OceanParams(), 0),
            r"count = 0 is outside the allowed range \[1, 4096\]",
        ),
    ],
)
def test_bad_arguments_name_the_parameter_value_and_range(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_fast_size_is_the_largest_even_5_smooth_size_not_above_the_limit():
    def smooth(n):
        for p in (2, 3, 5):
            while n % p == 0:
                n //= p
        return n == 1

    for limit in range(16, 600):
        n = lod.fast_size(limit)
        assert n <= limit and n % 2 == 0 and smooth(n)
        assert not any(smooth(m) for m in range(n + 2, limit + 1, 2))
    assert lod.fast_size(254) == 250 and lod.fast_size(256) == 256 and lod.fast_size(3) == 16
