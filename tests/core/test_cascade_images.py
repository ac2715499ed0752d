"""The cascades' per-frame images and the displacement read from them, held to the core's
CascadeSampler (its own [x, y] transforms, float64, a batched (M, 4, F) gather) and to the
tiles' fields."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, horizon
from ocean_gerstner.core.cascade_images import ImageDisplacement, ImageFrames
from ocean_gerstner.core.cascades import CascadeOcean

P = OceanParams(wind_speed=10.0, choppiness=1.0, resolution=64)


@pytest.fixture(scope="module")
def ocean():
    return CascadeOcean(P, resolutions=(64, 64, 64))


def test_images_hold_the_tile_fields_in_blender_pixel_order(ocean):
    frame = ImageFrames(ocean)(7.5)
    for (a, b), tile in zip(frame, ocean.tiles(7.5, dtype=np.float64), strict=True):
        xy_a, xy_b = a.transpose(1, 0, 2), b.transpose(1, 0, 2)  # texel [j, i] → node (i, j)
        jt = tile["jacobian_terms"]
        scale = np.abs(tile["displacement"]).max()
        np.testing.assert_allclose(xy_a[..., :3], tile["displacement"], atol=1e-6 * scale)
        np.testing.assert_allclose(xy_a[..., 3], jt[..., 2], atol=1e-6)
        np.testing.assert_allclose(xy_b[..., :2], tile["slope"], atol=1e-6)
        np.testing.assert_allclose(xy_b[..., 2:], jt[..., :2], atol=1e-6)
        assert a.dtype == b.dtype == np.float32 and a.flags.c_contiguous


@pytest.mark.parametrize("names", [("h", "dx", "h_x", "dy_y", "dx_y"), ("dy",)])
def test_written_fields_are_the_spectral_fields_in_pixel_order(ocean, names):
    """An odd one out (and a lone field) takes the irfft path; scales apply per field."""
    o = ocean.oceans[1]
    n = o.resolution
    out = np.zeros((len(names), n, n))
    o.write_fields(3.0, {name: (out[i], 0.5 + i) for i, name in enumerate(names)})
    want = o.spectral_fields(3.0, names)
    for i, name in enumerate(names):
        np.testing.assert_allclose(out[i], (0.5 + i) * want[name].T, rtol=0, atol=1e-12)


def _points(ocean, count=4000, seed=1):
    return np.random.default_rng(seed).uniform(-1.3, 1.3, (count, 2)) * ocean.sizes[0]


def test_the_displacement_is_the_samplers_where_every_cascade_shows(ocean):
    pts = _points(ocean)
    masks = np.ones((ocean.count, len(pts)))
    disp = ImageDisplacement(ocean, pts, masks, horizon.blend_weights(ocean, pts))
    got = disp(ImageFrames(ocean)(11.0))
    want = ocean.sample(pts, 11.0, ("displacement",))["displacement"]
    hs = 4.0 * want[:, 2].std()
    assert hs > 1.0
    np.testing.assert_allclose(got, want, atol=1e-5 * hs)


def test_a_masked_out_cascade_is_left_out_and_a_half_mask_halves_it(ocean):
    pts = _points(ocean, seed=2)
    blend = horizon.blend_weights(ocean, pts)
    frame = ImageFrames(ocean)(4.0)
    # A footprint between the last two bands' π/k_min skips only the last cascade.
    (k1, _), (k2, _) = ocean.bands[1], ocean.bands[2]
    footprint = math.sqrt((math.pi / k1) * (math.pi / k2))
    coarse = ocean.sample(pts, 4.0, ("displacement",), footprint=footprint)["displacement"]
    full = ocean.sample(pts, 4.0, ("displacement",))["displacement"]
    masks = np.ones((ocean.count, len(pts)))
    masks[2] = 0.0
    np.testing.assert_allclose(
        ImageDisplacement(ocean, pts, masks, blend)(frame), coarse, atol=1e-4
    )
    masks[2, ::2] = 0.5
    half = ImageDisplacement(ocean, pts, masks, blend)(frame)
    np.testing.assert_allclose(half[::2], 0.5 * (coarse + full)[::2], atol=1e-4)
    np.testing.assert_allclose(half[1::2], coarse[1::2], atol=1e-4)


def test_bad_masks_are_refused(ocean):
    pts = _points(ocean, 10)
    with pytest.raises(ValueError, match=r"masks has shape \(2, 10\), expected \(3, 10\)"):
        ImageDisplacement(ocean, pts, np.ones((2, 10)), {})
    with pytest.raises(ValueError, match="ocean must be a CascadeOcean"):
        ImageFrames(P)
