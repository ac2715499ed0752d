"""The normals-only detail tiles past the last cascade (core.detail): bands that continue the
cascades' chain, slopes that are the derivative of each level's own height, slope variance that
is the spectrum's over the band, loops, and refusals."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, detail, slopes
from ocean_gerstner.core.cascade_images import ImageFrames
from ocean_gerstner.core.cascades import CascadeOcean

P = OceanParams(wind_speed=10.0, choppiness=1.0, resolution=64)


@pytest.fixture(scope="module")
def ocean():
    return CascadeOcean(P, resolutions=(64, 64, 64))


def _kept_wavenumbers(tile):
    kx, ky, _, _, omega = (np.asarray(a) for a in tile.modes)
    return np.hypot(kx, ky)[omega > 0]


def test_levels_continue_the_cascades_bands_without_gap_or_overlap(ocean):
    levels = ocean.detail.levels
    assert len(levels) == detail.LEVELS
    assert levels[0].band[0] == ocean.bands[-1][1]  # starts where the last cascade ends
    assert levels[1].band[0] == levels[0].band[1]
    r = 2.0 + (1.0 + math.sqrt(5.0)) / 2.0
    for i, lv in enumerate(levels):
        assert lv.size == pytest.approx(ocean.sizes[-1] / r ** (i + 1), rel=1e-12)
        disc = (detail.RESOLUTION / 2 - 0.5) * 2.0 * math.pi / lv.size
        assert lv.band[1] == pytest.approx(disc, rel=1e-12)
    # the modes each tile keeps: above every cascade's, below the next level's
    top = max(_kept_wavenumbers(o).max() for o in ocean.oceans)
    for lv, tile in zip(levels, ocean.detail.tiles, strict=True):
        k = _kept_wavenumbers(tile)
        assert k.size > 1000
        assert top < k.min() and k.min() >= lv.band[0] and k.max() < lv.band[1]
        top = k.max()


def test_the_detail_stops_at_the_capillary_wavenumber():
    # a 2 m last tile at 128²: level 0 would reach 2·π·63.5·3.618/2 ≈ 722 rad/m
    plan = detail.plan(2.0, 63.5 * 2.0 * math.pi / 2.0)
    assert len(plan) == 1 and plan[0][1][1] == detail.K_TOP == slopes.K_M
    assert detail.plan(0.5, 400.0) == []  # already past it: no level


def test_slopes_are_the_derivatives_of_each_level_s_height(ocean):
    """The image's channels against the level's height differentiated spectrally (its own FFT,
    times i·k): a second method for ∂h/∂x and ∂h/∂y."""
    t = 3.7
    image = ocean.detail(t)
    n = detail.RESOLUTION
    for i, (lv, tile) in enumerate(zip(ocean.detail.levels, ocean.detail.tiles, strict=True)):
        h = tile.spectral_fields(t, ("h",))["h"]  # [x, y]
        k = np.fft.fftfreq(n, 1.0 / n) * 2.0 * math.pi / lv.size
        spec = np.fft.fft2(h)
        hx = np.fft.ifft2(1j * k[:, None] * spec).real
        hy = np.fft.ifft2(1j * k[None, :] * spec).real
        scale = np.abs(hx).max()
        assert scale > 0.05  # slopes of a few percent: a real sea
        np.testing.assert_allclose(image[..., 2 * i].T, hx, atol=2e-6 * scale)
        np.testing.assert_allclose(image[..., 2 * i + 1].T, hy, atol=2e-6 * scale)


def test_each_level_carries_the_spectrum_s_slope_variance_over_its_band():
    """Mean over 20 seeds and the tile of ∂h/∂x² + ∂h/∂y², against slopes.band_mss (the
    directional spectrum integrated over the band): within 3 %."""
    per_level = [[] for _ in range(detail.LEVELS)]
    for seed in range(20):
        ocean = CascadeOcean(OceanParams(wind_speed=10.0, seed=seed, resolution=64))
        image = ocean.detail(1.0)
        for i in range(detail.LEVELS):
            per_level[i].append(np.mean(image[..., 2 * i] ** 2 + image[..., 2 * i + 1] ** 2))
    p = ocean.params
    for i, lv in enumerate(ocean.detail.levels):
        expected = slopes.band_mss(p, *lv.band)[0]
        assert np.mean(per_level[i]) == pytest.approx(expected, rel=0.03)


def test_image_frames_fill_the_detail_and_a_looped_sea_s_detail_loops():
    period = 12.0
    ocean = CascadeOcean(OceanParams(wind_speed=8.0, resolution=64, loop_period=period))
    frames = ImageFrames(ocean)
    frames(2.0)
    first = frames.detail.copy()
    assert np.abs(first).max() > 0.05
    frames(2.0 + period)
    np.testing.assert_allclose(frames.detail, first, atol=1e-5)
    frames(2.3)
    assert np.abs(frames.detail - first).max() > 0.01  # it moves within the period


def test_no_levels_and_bad_levels(ocean):
    plain = CascadeOcean(P, resolutions=(64, 64, 64), detail_levels=0)
    assert plain.detail.levels == () and plain.detail.top is None
    assert not plain.detail(1.0).any()
    for bad in (-1, 3, 1.5, True, "2"):
        with pytest.raises(ValueError, match=r"levels = .*\[0, 2\]"):
            CascadeOcean(P, resolutions=(64, 64, 64), detail_levels=bad)


def test_the_detail_counts_in_the_memory_estimate():
    need = detail.estimate_memory(2)
    assert need > 2 * 128**2 * 48  # two tiles' tables
    with pytest.raises(ValueError, match="memory budget"):
        CascadeOcean(P, resolutions=(64, 64, 64), memory_budget=1)


def test_the_model_names_its_detail_tiles():
    from ocean_gerstner.core import models

    detail = models.CascadeModel.choose_detail(P, 1.0, 0)
    ocean = models.CascadeModel(detail, 0.5).ocean
    text = models.CascadeModel.describe(detail)
    sizes = ", ".join(f"{lv.size:.4g} m" for lv in ocean.detail.levels)
    assert text.endswith(f"; normal detail {sizes}") and len(ocean.detail.levels) == 2
