"""Cascades: one spectrum over several incommensurate FFT tiles, summed as one surface.

Expectations come from outside the code under test: the spectrum's own 1-D integrals, the
dispersion relation, finite differences of the returned surface, and direct measurements on
realisations (variances, correlations, space-time spectra)."""

import dataclasses
import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, dispersion, foam, spectra
from ocean_gerstner.core.cascades import CascadeOcean, visible_cascades

G = dispersion.GRAVITY
PARAMS = {
    "jonswap_deep": OceanParams(wind_speed=10.0, choppiness=1.0),
    "tma_shallow": OceanParams(
        spectrum="tma", depth=8.0, wind_speed=9.0, spreading="donelan_banner", fetch=40e3
    ),
    "pm_light": OceanParams(
        spectrum="pierson_moskowitz", wind_speed=5.0, spreading="cos2s", wind_direction=0.7
    ),
}


def _m0(p, w_lo=0.0, w_hi=math.inf):
    """∫ S(ω) dω between two frequencies on a fine linear grid (not the engine's quadrature)."""
    wp = spectra.peak_frequency(p)
    lo, hi = max(w_lo, wp / 10), min(w_hi, 100 * wp)
    if hi <= lo:
        return 0.0
    omega = np.linspace(lo, hi, 400001)
    return float(np.sum(spectra.frequency_spectrum(p, omega)) * (omega[1] - omega[0]))


def _peak_wavelength(p):
    return 2 * math.pi / float(dispersion.wavenumber(spectra.peak_frequency(p), p.depth))


def _with(p, **changes):
    return dataclasses.replace(p, **changes)


@pytest.mark.parametrize("count", [1, 2, 3, 4])
def test_bands_tile_the_wavenumber_axis_and_each_mode_sits_in_its_band(count):
    o = CascadeOcean(PARAMS["jonswap_deep"], count=count)
    assert o.bands[0][0] == 0.0
    for (_, hi), (lo, _) in zip(o.bands, o.bands[1:], strict=False):
        assert lo == hi  # shared bounds: no gap, no overlap
    top = o.bands[-1][1]
    assert top == pytest.approx((o.resolutions[-1] / 2 - 0.5) * 2 * math.pi / o.sizes[-1])
    for ocean, (lo, hi) in zip(o.oceans, o.bands, strict=True):
        kx, ky, h0, h0m, omega = (np.asarray(a) for a in ocean.modes)
        k = np.hypot(kx, ky)
        live = (np.abs(h0) + np.abs(h0m)) > 0
        assert live.any()
        assert np.all((k[live] >= lo) & (k[live] < hi))
        # ...and every mode of its lattice in the band is kept (no holes), but the Nyquist row.
        n = ocean.resolution
        inside = (k >= lo) & (k < hi) & (k > 0)
        inside[n // 2, :] = inside[:, n // 2] = False
        assert np.array_equal(inside, omega > 0)


def test_a_band_of_an_fft_tile_is_its_share_of_the_waves():
    # FFTOcean's optional band: none (or everything) is the tile bit for bit; two bands that
    # meet add up to the whole tile (linear superposition, no mode lost or doubled).
    p = OceanParams(resolution=64, seed=7, choppiness=0.8)
    whole = FFTOcean(p).evaluate(3.0)
    for band in (None, (0.0, math.inf)):
        part = FFTOcean(p, band=band).evaluate(3.0)
        for name in whole:
            assert np.array_equal(part[name], whole[name])
    cut = 0.4
    low = FFTOcean(p, band=(0.0, cut)).evaluate(3.0, ("displacement",))["displacement"]
    high = FFTOcean(p, band=(cut, math.inf)).evaluate(3.0, ("displacement",))["displacement"]
    np.testing.assert_allclose(low + high, whole["displacement"], atol=1e-12)
    assert np.abs(low).max() > 0.1 * np.abs(whole["displacement"]).max()
    assert np.abs(high).max() > 0.1 * np.abs(whole["displacement"]).max()


def test_sizes_are_far_from_simple_ratios():
    sizes = CascadeOcean(PARAMS["jonswap_deep"], count=4).sizes
    assert all(b < a for a, b in zip(sizes, sizes[1:], strict=False))
    n = np.arange(1, 1001)
    for i in range(4):
        for j in range(i + 1, 4):
            x = sizes[i] / sizes[j]
            # n·‖n x‖ (distance to the nearest integer): small for x near p/q with small q.
            assert np.min(n * np.abs(n * x - np.round(n * x))) > 0.1


@pytest.mark.parametrize("name", sorted(PARAMS))
def test_each_band_holds_the_spectrum_between_its_bounds(name):
    p = PARAMS[name]
    o = CascadeOcean(p)
    m0 = _m0(p)
    energies = o.band_energies
    for (lo, hi), e in zip(o.bands, energies, strict=True):
        w_lo = float(dispersion.angular_frequency(lo, p.depth))
        w_hi = float(dispersion.angular_frequency(hi, p.depth))
        assert e == pytest.approx(_m0(p, w_lo, w_hi), rel=0.02, abs=1e-3 * m0)
    # No double counting: the bands add up to the spectrum below the last band's top.
    w_top = float(dispersion.angular_frequency(o.bands[-1][1], p.depth))
    assert sum(energies) == pytest.approx(_m0(p, 0.0, w_top), rel=0.01)
    assert sum(energies) == pytest.approx(m0, rel=0.01)
    # The largest tile holds only the long flank (its repetition is what a viewer sees).
    assert energies[0] / sum(energies) == pytest.approx(0.10, abs=0.02)


@pytest.mark.parametrize("name", ["jonswap_deep", "tma_shallow"])
def test_hs_of_the_sum_is_the_spectrum_s_over_20_seeds(name):
    p = PARAMS[name]
    hs = []
    for seed in range(20):
        o = CascadeOcean(_with(p, seed=seed, choppiness=0.0))
        # Each tile's variance on its own grid (exact: Parseval); independent cascades add.
        var = sum(
            ocean.evaluate(2.0, ("displacement",))["displacement"][..., 2].var()
            for ocean in o.oceans
        )
        hs.append(4 * math.sqrt(var))
    assert np.mean(hs) == pytest.approx(4 * math.sqrt(_m0(p)), rel=0.03)


def test_the_summed_surface_has_the_variance_of_the_tiles():
    # Blends and cross-cascade terms keep the variance: measured at random points, exactly.
    p = _with(PARAMS["jonswap_deep"], seed=4)
    o = CascadeOcean(p, resolutions=(64, 64, 64))
    tiles = sum(ocean.evaluate(1.0)["displacement"][..., 2].var() for ocean in o.oceans)
    pts = np.random.default_rng(0).uniform(0, 4 * o.sizes[0], (2500, 2))
    h = o.sample(pts, 1.0, ("displacement",), interpolation="exact")["displacement"][:, 2]
    assert np.mean(h**2) == pytest.approx(tiles, rel=0.08)


def test_each_cascade_s_waves_advance_at_omega_of_k():
    # Three snapshots of a mode obey h(t+τ) + h(t−τ) = 2 cos(ωτ) h(t) exactly, for the waves
    # travelling both ways; ω from the finite-depth dispersion relation.
    p = _with(PARAMS["tma_shallow"], depth=4.0, choppiness=0.0)
    o = CascadeOcean(p, resolutions=(64, 64, 64))
    tau = 0.37
    frames = [o.tiles(t, dtype=np.float64) for t in (10 - tau, 10.0, 10 + tau)]
    for c, ocean in enumerate(o.oceans):
        snaps = [np.fft.fft2(f[c]["displacement"][..., 2]) for f in frames]
        n, dk = ocean.resolution, 2 * math.pi / ocean.tile_size
        m = np.fft.fftfreq(n, 1 / n)
        k = np.hypot(*np.meshgrid(m * dk, m * dk, indexing="ij"))
        omega = dispersion.angular_frequency(k, p.depth)
        live = np.abs(snaps[1]) > 1e-6 * np.abs(snaps[1]).max()
        assert live.sum() > 100
        lhs = snaps[0] + snaps[2]
        rhs = 2 * np.cos(omega * tau) * snaps[1]
        scale = np.abs(snaps).max()
        assert np.max(np.abs(lhs - rhs)[live]) < 1e-9 * scale
        # Deep-water ω would not do: the test can tell the depth, wherever the band holds waves
        # long enough to feel it (the shortest cascade's may not, in 4 m of water).
        rhs_deep = 2 * np.cos(np.sqrt(G * k) * tau) * snaps[1]
        if np.max(np.abs(rhs - rhs_deep)[live]) > 1e-2 * scale:
            assert np.max(np.abs(lhs - rhs_deep)[live]) > 1e-3 * scale


def test_the_summed_blended_surface_has_the_dispersion_relation_s_space_time_spectrum():
    # A patch of the sum (all cascades, blends on) sampled in space and time: in every |k| ring
    # holding energy, the energy-weighted |ω| is ω(|k|) (the blend smears k by ~10 %).
    p = _with(PARAMS["jonswap_deep"], choppiness=0.0, seed=1)
    o = CascadeOcean(p, resolutions=(64, 64, 128))
    n, nt, side = 96, 64, 0.9 * o.sizes[1]
    dx, dt = side / n, 2 * math.pi / spectra.peak_frequency(p) / 16  # 4 peak periods
    x = np.arange(n) * dx
    pts = np.stack(np.meshgrid(x, x, indexing="ij"), -1).reshape(-1, 2) + 13.7
    sampler = o.sampler(pts)
    h = np.stack(
        [
            sampler.evaluate(i * dt, ("displacement",))["displacement"][:, 2].reshape(n, n)
            for i in range(nt)
        ]
    )
    win = np.hanning(nt)[:, None, None] * np.hanning(n)[None, :, None] * np.hanning(n)
    power = np.abs(np.fft.fftn((h - h.mean()) * win)) ** 2
    w = np.abs(np.fft.fftfreq(nt, dt) * 2 * math.pi)[:, None, None]
    kk = np.fft.fftfreq(n, dx) * 2 * math.pi
    k = np.hypot(kk[:, None], kk[None, :])[None]
    k = np.broadcast_to(k, power.shape)
    edges = np.geomspace(0.6, 3.0, 9) * 2 * math.pi / _peak_wavelength(p)
    total = power.sum()
    checked = 0
    for a, b in zip(edges, edges[1:], strict=False):
        ring = (k >= a) & (k < b)
        e = power[ring].sum()
        if e < 0.02 * total:
            continue
        mean_w = np.sum(np.broadcast_to(w, power.shape)[ring] * power[ring]) / e
        mean_k = np.sum(k[ring] * power[ring]) / e
        assert mean_w == pytest.approx(float(dispersion.angular_frequency(mean_k)), rel=0.1)
        checked += 1
    assert checked >= 3


def _fd_tangents(disp, pts, h):
    """∂r/∂x, ∂r/∂y of r = x + disp(x) by 4th-order central differences."""
    out = []
    for axis in range(2):
        e = np.zeros(2)
        e[axis] = h
        d = (-disp(pts + 2 * e) + 8 * disp(pts + e) - 8 * disp(pts - e) + disp(pts - 2 * e)) / (
            12 * h
        )
        d[:, axis] += 1
        out.append(d)
    return out


def _fd_surface(o, pts, t, h, **kwargs):
    """The summed surface's tangents."""
    return _fd_tangents(
        lambda q: o.sample(q, t, ("displacement",), **kwargs)["displacement"], pts, h
    )


@pytest.mark.parametrize(("chop", "decorrelate"), [(0.0, True), (1.3, True), (1.3, False)])
def test_normals_and_jacobian_are_those_of_the_summed_surface(chop, decorrelate):
    p = _with(PARAMS["jonswap_deep"], wind_speed=14.0, choppiness=chop, seed=3)
    o = CascadeOcean(p, resolutions=(64, 64, 64), decorrelate=decorrelate)
    pts = np.random.default_rng(2).uniform(0, 2 * o.sizes[0], (200, 2))
    t = 4.2
    f = o.sample(pts, t, interpolation="exact")
    rx, ry = _fd_surface(o, pts, t, 1e-3 * o.sizes[-1] / 64, interpolation="exact")
    n = np.cross(rx, ry)
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    angle = np.degrees(np.arccos(np.clip(np.sum(n * f["normal"], axis=1), -1, 1)))
    assert angle.max() < 1e-4
    jac = rx[:, 0] * ry[:, 1] - rx[:, 1] * ry[:, 0]
    np.testing.assert_allclose(f["jacobian"], jac, atol=1e-8)
    np.testing.assert_allclose(np.linalg.norm(f["normal"], axis=1), 1.0, atol=1e-12)
    if chop:
        # The Jacobian of a sum is not the sum of the cascades' Jacobians.
        assert jac.min() < 0.9
        naive = 1.0
        for c in range(o.count):
            sx, sy = _fd_surface_single(o, c, pts[:40], t)
            naive = naive + (sx[:, 0] * sy[:, 1] - sx[:, 1] * sy[:, 0] - 1.0)
        assert np.max(np.abs(naive - jac[:40])) > 1e-3


def _fd_surface_single(o, c, pts, t):
    """∂r/∂x, ∂r/∂y of cascade c alone, by finite differences: cascades 0..c minus 0..c−1,
    each selected by a footprint that skips the finer ones."""
    h = 1e-3 * o.sizes[-1] / 64

    def disp(q):
        def upto(last):
            if last < 0:
                return 0.0
            fp = 1.001 * math.pi / o.bands[last + 1][0] if last + 1 < o.count else 1e-9
            return o.sample(q, t, ("displacement",), interpolation="exact", footprint=fp)[
                "displacement"
            ]

        return upto(c) - upto(c - 1)

    return _fd_tangents(disp, pts, h)


def test_foam_comes_from_the_summed_jacobian():
    p = _with(PARAMS["jonswap_deep"], wind_speed=18.0, choppiness=2.0, seed=6)
    o = CascadeOcean(p, resolutions=(64, 64, 64))
    pts = np.random.default_rng(5).uniform(0, o.sizes[0], (300, 2))
    sampler = o.sampler(pts, interpolation="exact")
    history = o.foam_history(sampler, threshold=0.6, softness=0.3, decay_time=0.0)
    rx, ry = _fd_surface(o, pts, 3.0, 1e-3 * o.sizes[-1] / 64, interpolation="exact")
    jac = rx[:, 0] * ry[:, 1] - rx[:, 1] * ry[:, 0]
    expected = np.clip((0.6 - jac) / 0.3, 0, 1)
    assert expected.max() > 0  # some foam to compare
    np.testing.assert_allclose(history(3.0), expected, atol=1e-6)
    assert isinstance(history, foam.FoamHistory)


def _monahan(u10):
    """Whitecap coverage of Monahan & O'Muircheartaigh (1980): W = 3.84e-6 · U10^3.41."""
    return 3.84e-6 * u10**3.41


@pytest.mark.parametrize("u10", [5.0, 10.0, 15.0, 20.0, 25.0])
def test_foam_covers_monahan_s_whitecap_fraction_at_every_wind(u10):
    """With its wind's threshold the sea's instantaneous foam (coverage ≥ ½, what the material
    shows as white) covers W(U10) within a factor 1.5, measured on points and at times the
    calibration never saw; a fixed threshold (the moderate sea's 0.93) falls short of it from
    15 m/s on."""
    p = _with(PARAMS["jonswap_deep"], wind_speed=u10, fetch=800e3, choppiness=1.0, seed=3)
    o = CascadeOcean(p, resolutions=(128, 128, 128))
    threshold = o.whitecap_threshold()
    pts = np.random.default_rng(11).uniform(-1.5, 1.5, (40000, 2)) * o.sizes[0]
    sampler = o.sampler(pts)
    jac = np.concatenate([sampler.evaluate(t, ("jacobian",))["jacobian"] for t in (7, 23, 90)])
    white = np.mean(foam.coverage(jac, threshold) >= 0.5)
    assert 1 / 1.5 < white / _monahan(u10) < 1.5, (white, _monahan(u10))
    if u10 >= 15.0:  # W grows like U10^3.4, a fixed threshold's foam far more slowly
        assert np.mean(foam.coverage(jac, 0.93) >= 0.5) < _monahan(u10) / 1.5


@pytest.mark.parametrize("changes", [{"choppiness": 0.0}, {"wind_speed": 0.0}])
def test_a_sea_without_compression_gets_no_foam(changes):
    """No chop (or no waves): J ≡ 1 everywhere, nothing breaks, whatever W says."""
    o = CascadeOcean(_with(PARAMS["jonswap_deep"], **changes), resolutions=(64, 64, 64))
    pts = np.random.default_rng(4).uniform(0, o.sizes[0], (2000, 2))
    jac = o.sample(pts, 5.0, ("jacobian",))["jacobian"]
    np.testing.assert_allclose(jac, 1.0, atol=1e-12)
    assert foam.coverage(jac, o.whitecap_threshold()).max() == 0.0


def test_whitecap_fraction_is_monahan_s_law_capped_at_one():
    for u in (3.0, 10.0, 25.0):
        assert foam.whitecap_fraction(u) == pytest.approx(_monahan(u), rel=1e-12)
    assert foam.whitecap_fraction(60.0) == 1.0
    with pytest.raises(ValueError, match=r"wind_speed = -1\.0 is outside the allowed range"):
        foam.whitecap_fraction(-1.0)


def test_bilinear_sampling_is_each_tile_at_its_nodes():
    # One cascade, no blend: at its grid nodes the sampler returns the tile's own fields.
    p = _with(PARAMS["jonswap_deep"], choppiness=1.2)
    o = CascadeOcean(p, count=1, resolutions=(64,))
    grid = o.oceans[0].evaluate(2.5)
    x = np.arange(64) * o.sizes[0] / 64
    pts = np.stack(np.meshgrid(x, x, indexing="ij"), -1).reshape(-1, 2) + 3 * o.sizes[0]
    f = o.sample(pts, 2.5)
    for name in ("displacement", "normal", "jacobian"):
        ref = grid[name].reshape((64 * 64,) + grid[name].shape[2:])
        np.testing.assert_allclose(f[name], ref, atol=1e-9)
    # Between nodes it converges to the exact sum of the modes as the grid refines: cascade 0
    # of two (its band does not depend on its resolution), alone under a large footprint.
    q = np.random.default_rng(0).uniform(0, 3 * o.sizes[0], (400, 2))
    errors = []
    for n in (64, 128, 256):
        two = CascadeOcean(p, count=2, resolutions=(n, 64))
        d = [
            two.sample(q, 1.0, ("displacement",), footprint=1e5, interpolation=i)["displacement"]
            for i in ("bilinear", "exact")
        ]
        errors.append(np.sqrt(np.mean((d[0] - d[1]) ** 2)))
    assert errors[0] > 3 * errors[1] > 9 * errors[2]


def test_tiles_are_the_texture_fields_of_each_cascade():
    p = _with(PARAMS["jonswap_deep"], choppiness=0.9)
    o = CascadeOcean(p, resolutions=(64, 64, 128))
    tiles = o.tiles(3.0)
    for ocean, tile in zip(o.oceans, tiles, strict=True):
        n, size = ocean.resolution, ocean.tile_size
        assert tile["displacement"].shape == (n, n, 3)
        assert tile["slope"].shape == (n, n, 2)
        assert tile["jacobian_terms"].shape == (n, n, 3)
        assert all(v.dtype == np.float32 for v in tile.values())
        ref = ocean.evaluate(3.0)
        np.testing.assert_allclose(tile["displacement"], ref["displacement"], atol=1e-5)
        # The Jacobian terms assemble into the tile's own Jacobian...
        jxx, jyy, jxy = (tile["jacobian_terms"][..., i].astype(np.float64) for i in range(3))
        np.testing.assert_allclose((1 + jxx) * (1 + jyy) - jxy**2, ref["jacobian"], atol=1e-5)
        # ...and the slope is the spectral derivative of the tile's height.
        kk = np.fft.fftfreq(n, size / n) * 2 * math.pi
        kk[n // 2] = 0.0
        h = tile["displacement"][..., 2].astype(np.float64)
        hx = np.fft.ifft(1j * kk[:, None] * np.fft.fft(h, axis=0), axis=0).real
        np.testing.assert_allclose(tile["slope"][..., 0], hx, atol=1e-5)
        # ...and the first Jacobian term is λ ∂Dx/∂x of the displacement.
        dxx = np.fft.ifft(
            1j * kk[:, None] * np.fft.fft(tile["displacement"][..., 0], axis=0), axis=0
        ).real
        np.testing.assert_allclose(jxx, dxx, atol=1e-5)
    b = o.blend_parameters(1)
    assert o.blend_parameters(0) is None and b["wavevectors"].shape == (5, 2)


def test_the_same_seed_gives_the_same_large_waves_at_every_resolution():
    p = _with(PARAMS["jonswap_deep"], choppiness=0.0, seed=9)
    fine = CascadeOcean(p, resolutions=(128, 64, 64))
    coarse = CascadeOcean(p, resolutions=(64, 64, 32))
    assert fine.sizes == coarse.sizes and fine.bands[:-1] == coarse.bands[:-1]
    # Cascade 0: the coarse tile is exactly the fine one at the coarse nodes.
    h_f = fine.oceans[0].evaluate(5.0, ("displacement",))["displacement"][::2, ::2, 2]
    h_c = coarse.oceans[0].evaluate(5.0, ("displacement",))["displacement"][..., 2]
    np.testing.assert_allclose(h_c, h_f, atol=1e-12 * np.abs(h_f).max())
    # The whole sum differs only by the last cascade's waves between the two tops: their
    # variance is the spectrum's between those wavenumbers.
    pts = np.random.default_rng(3).uniform(0, 3 * fine.sizes[0], (2500, 2))
    d = fine.sample(pts, 5.0, ("displacement",), interpolation="exact")["displacement"][:, 2]
    d -= coarse.sample(pts, 5.0, ("displacement",), interpolation="exact")["displacement"][:, 2]
    w_lo, w_hi = (
        float(dispersion.angular_frequency(k, p.depth))
        for k in (coarse.bands[-1][1], fine.bands[-1][1])
    )
    assert np.mean(d**2) == pytest.approx(_m0(p, w_lo, w_hi), rel=0.15)
    assert np.mean(d**2) < 0.05 * _m0(p)
    # Other seeds differ in every cascade.
    other = CascadeOcean(_with(p, seed=10), resolutions=(128, 64, 64))
    for a, b in zip(fine.oceans, other.oceans, strict=True):
        assert not np.allclose(a.modes[2], b.modes[2])
    assert len(set(fine.seeds)) == 3 and fine.seeds[0] == 9


@pytest.mark.parametrize(
    "p",
    [
        PARAMS["jonswap_deep"],
        PARAMS["tma_shallow"],
        _with(PARAMS["tma_shallow"], depth=3.0, wind_speed=15.0),
        PARAMS["pm_light"],
        OceanParams(spectrum="phillips", wind_speed=20.0, swell=0.8),
    ],
)
def test_the_largest_tile_spans_at_least_8_peak_wavelengths(p):
    for count in (1, 2, 3, 4):
        o = CascadeOcean(p, count=count, resolutions=(128,) * count)
        assert o.sizes[0] >= 8 * _peak_wavelength(p) * (1 - 1e-9)
    # A calm sea has no peak: the tile size stands in.
    calm = CascadeOcean(_with(p, wind_speed=0.0, tile_size=300.0))
    assert calm.sizes[0] == 300.0
    assert np.all(calm.sample(np.zeros((4, 2)), 1.0)["displacement"] == 0)


def test_user_sizes_are_kept():
    p = PARAMS["jonswap_deep"]
    one = CascadeOcean(p, sizes=900.0)
    assert one.sizes[0] == 900.0
    assert one.sizes[0] / one.sizes[1] == pytest.approx(2 + (1 + math.sqrt(5)) / 2)
    assert one.sizes[1] / one.sizes[2] == pytest.approx(3 + 1 / math.sqrt(2))
    given = CascadeOcean(p, sizes=(700.0, 150.0, 40.0))
    assert given.sizes == (700.0, 150.0, 40.0)
    # A band starts on ring 8.4 of its own tile.
    assert given.bands[1][0] * 150.0 / (2 * math.pi) == pytest.approx(8.4)


def _correlation_one_tile_apart(sample, size, seed=0):
    """Height correlation between points one `size` apart along x and y, over 4×4 tiles."""
    pts = np.random.default_rng(seed).uniform(0, 4 * size, (30000, 2))
    h0 = sample(pts)
    out = []
    for lag in ((size, 0.0), (0.0, size)):
        out.append(np.corrcoef(h0, sample(pts + np.array(lag)))[0, 1])
    return out


def test_the_sea_does_not_repeat_one_largest_tile_apart():
    p = _with(PARAMS["jonswap_deep"], seed=2)
    # A single tile (8 peak wavelengths) repeats exactly.
    single = FFTOcean(_with(p, tile_size=8 * _peak_wavelength(p), resolution=128))
    corr = _correlation_one_tile_apart(
        lambda q: single.sample(q, 1.0, ("displacement",))["displacement"][:, 2], single.tile_size
    )
    assert min(corr) > 0.99
    o = CascadeOcean(p)

    def heights(ocean):
        return lambda q: ocean.sample(q, 1.0, ("displacement",))["displacement"][:, 2]

    corr = _correlation_one_tile_apart(heights(o), o.sizes[0])
    assert max(np.abs(corr)) <= 0.2
    # The peak sits in cascade 1: without the blend it repeats one cascade-1 tile apart;
    # with it, it does not.
    plain = CascadeOcean(p, decorrelate=False)
    assert min(_correlation_one_tile_apart(heights(plain), o.sizes[1])) > 0.6
    assert max(np.abs(_correlation_one_tile_apart(heights(o), o.sizes[1]))) <= 0.2
    one = CascadeOcean(p, count=1)
    assert min(_correlation_one_tile_apart(heights(one), one.sizes[0])) > 0.99


def test_cascades_too_short_for_the_spacing_are_skipped_there():
    o = CascadeOcean(PARAMS["jonswap_deep"], count=4, resolutions=(64, 64, 64, 64))
    for spacing in (0.01, 0.3, 1.0, 3.0, 10.0, 40.0, 1e4):
        longest = [math.inf] + [2 * math.pi / lo for lo, _ in o.bands[1:]]
        assert visible_cascades(o.bands, spacing) == tuple(
            c for c in range(4) if longest[c] > 2 * spacing
        )
    # A huge footprint leaves only the largest cascade: the sum is that tile alone.
    pts = np.random.default_rng(0).uniform(0, 1000, (50, 2))
    far = o.sample(pts, 2.0, ("displacement",), footprint=1e4)["displacement"]
    alone = o.oceans[0].sample(pts, 2.0, ("displacement",))["displacement"]
    np.testing.assert_allclose(far, alone, atol=1e-9)
    # Per-point footprints: near points see every cascade, far ones only some.
    fp = np.where(np.arange(50) < 25, 1e-3, 1e4)
    mixed = o.sample(pts, 2.0, ("displacement",), footprint=fp)["displacement"]
    near = o.sample(pts, 2.0, ("displacement",))["displacement"]
    np.testing.assert_allclose(mixed[:25], near[:25], atol=1e-12)
    np.testing.assert_allclose(mixed[25:], alone[25:], atol=1e-9)


def test_outputs_are_finite_and_float32_when_asked():
    for p in (
        _with(PARAMS["jonswap_deep"], wind_speed=40.0, choppiness=3.0),
        _with(PARAMS["jonswap_deep"], wind_speed=0.5),
    ):
        o = CascadeOcean(p, resolutions=(64, 64, 64))
        pts = np.random.default_rng(1).uniform(-1e4, 1e4, (500, 2))
        f = o.sample(pts, 1e6, dtype=np.float32)
        for v in f.values():
            assert v.dtype == np.float32 and np.all(np.isfinite(v))


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"count": 0}, "count = 0 must be an integer in [1, 4]"),
        ({"count": 5}, "count = 5 must be an integer in [1, 4]"),
        ({"count": 2.0}, "count = 2.0 must be an integer in [1, 4]"),
        ({"sizes": (100.0, 200.0, 10.0)}, "sizes[1] = 200.0 must be smaller than sizes[0]"),
        ({"sizes": (100.0, 10.0)}, "must hold count = 3 values"),
        ({"sizes": (100.0, -1.0, -2.0)}, "sizes[1] = -1.0 is outside the allowed range"),
        ({"sizes": float("nan")}, "sizes = nan is outside the allowed range"),
        ({"sizes": 1e6}, "sizes = 1000000.0 is outside the allowed range [0.01, 100000]"),
        ({"resolutions": (128, 128, 127)}, "resolutions[2] = 127 must be an even integer"),
        ({"resolutions": (128, 128)}, "must hold count = 3 even integers in [16, 4096]"),
        ({"resolutions": (32, 128, 128)}, "must be an even integer in [62, 4096]"),
        ({"resolutions": (128, 48, 128)}, "resolutions[1] = 48 cannot hold cascade 1's band"),
        ({"resolutions": (128, 128, 16)}, "resolutions[2] = 16 cannot hold cascade 2's band"),
        ({"resolutions": (128, 128, 16)}, "must be an even integer in [18, 4096]"),
        ({"decorrelate": 1}, "decorrelate = 1 must be True or False"),
        ({"memory_budget": 2**20}, "over the memory budget"),
    ],
)
def test_invalid_settings_are_refused_with_the_allowed_range(kwargs, message):
    with pytest.raises(ValueError) as err:
        CascadeOcean(PARAMS["jonswap_deep"], **kwargs)
    assert message in str(err.value)


def test_invalid_sampling_is_refused():
    o = CascadeOcean(PARAMS["jonswap_deep"], resolutions=(64, 64, 64))
    with pytest.raises(ValueError, match="interpolation = 'cubic' is not one of"):
        o.sampler(np.zeros((3, 2)), interpolation="cubic")
    with pytest.raises(ValueError, match=r"footprint = 0.0 \(point 0\) is outside the allowed"):
        o.sampler(np.zeros((3, 2)), footprint=0.0)
    with pytest.raises(ValueError, match="points_xy must be finite with shape"):
        o.sampler(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="over the memory budget"):
        CascadeOcean(
            PARAMS["jonswap_deep"], resolutions=(64, 64, 64), memory_budget=8 * 2**20
        ).sampler(np.zeros((100000, 2)))
    with pytest.raises(ValueError, match=r"spacing = 0.0 is outside the allowed range"):
        visible_cascades(o.bands, 0.0)
    with pytest.raises(ValueError, match="fields = "):
        o.sample(np.zeros((3, 2)), 1.0, ("height",))
