"""Caustics: Snell refraction, energy conservation, flat-sea uniformity, focusing with depth."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams
from ocean_gerstner.core import caustics as c

N_WATER = 1.333


def fresnel_by_angles(theta_i, n=N_WATER):
    """Textbook unpolarised Fresnel from the angles (independent of the module's form)."""
    theta_t = np.arcsin(np.sin(theta_i) / n)
    rs = (np.sin(theta_i - theta_t) / np.sin(theta_i + theta_t)) ** 2
    rp = (np.tan(theta_i - theta_t) / np.tan(theta_i + theta_t)) ** 2
    return 0.5 * (rs + rp)


def sinusoid(n, tile, amplitude, waves=1):
    """Height field z = A cos(k x), k = 2π·waves/L, on the (N, N) grid: fields + slope."""
    k = 2 * np.pi * waves / tile
    x = np.arange(n) * tile / n
    h = amplitude * np.cos(k * x)
    slope = -amplitude * k * np.sin(k * x)
    disp = np.zeros((n, n, 3))
    disp[..., 2] = h[:, None]
    normal = np.zeros((n, n, 3))
    normal[..., 0] = (-slope / np.sqrt(1 + slope**2))[:, None]
    normal[..., 2] = (1 / np.sqrt(1 + slope**2))[:, None]
    return disp, normal


def sun(zenith_deg, azimuth_deg=0.0):
    z, a = math.radians(zenith_deg), math.radians(azimuth_deg)
    return np.array([math.sin(z) * math.cos(a), math.sin(z) * math.sin(a), math.cos(z)])


def test_fresnel_matches_textbook_and_normal_incidence():
    assert c.fresnel_dielectric(1.0) == pytest.approx(((N_WATER - 1) / (N_WATER + 1)) ** 2)
    theta = np.radians([10, 30, 50, 70, 85, 89])
    np.testing.assert_allclose(
        c.fresnel_dielectric(np.cos(theta)), fresnel_by_angles(theta), rtol=1e-10
    )


def test_refraction_obeys_snell():
    rng = np.random.default_rng(1)
    normals = rng.normal(size=(200, 3))
    normals[:, 2] = np.abs(normals[:, 2]) + 1.0
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    s = sun(40, 25)
    normals = normals[normals @ s > 0]  # lit facets (the others carry no flux)
    t, cos_i = c.refract(s, normals)
    np.testing.assert_allclose(np.linalg.norm(t, axis=1), 1.0, atol=1e-12)
    sin_i = np.linalg.norm(np.cross(s, normals), axis=1)
    sin_t = np.linalg.norm(np.cross(t, normals), axis=1)
    np.testing.assert_allclose(sin_t * N_WATER, sin_i, atol=1e-12)
    # Coplanar with the incident ray and the normal, and going into the water.
    np.testing.assert_allclose(np.einsum("ij,ij->i", np.cross(s, normals), t), 0, atol=1e-12)
    assert np.all(np.einsum("ij,ij->i", t, normals) < 0)


@pytest.mark.parametrize("zenith", [0.0, 30.0, 60.0])
def test_flat_sea_gives_uniform_transmitted_fraction(zenith):
    n = 32
    disp = np.zeros((n, n, 3))
    normal = np.zeros((n, n, 3))
    normal[..., 2] = 1
    img = c.caustic_image(disp, normal, 10.0, 3.0, sun(zenith, 20))
    f0 = ((N_WATER - 1) / (N_WATER + 1)) ** 2  # the angle formula is 0/0 at normal incidence
    expected = 1.0 - (fresnel_by_angles(math.radians(zenith)) if zenith else f0)
    np.testing.assert_allclose(img, expected, rtol=1e-9)


@pytest.mark.parametrize("amplitude,zenith", [(0.05, 0.0), (0.3, 35.0), (0.45, 60.0)])
def test_energy_matches_transmitted_flux_of_a_sinusoid(amplitude, zenith):
    """Mean of the image == ∫(ŝ·n)(1 − F) ds / (L ŝ_z) by independent fine quadrature along the
    arc length of z = A cos kx (with self-shadowed facets, ŝ·n < 0, receiving nothing)."""
    tile, n = 10.0, 128
    s = sun(zenith)
    disp, normal = sinusoid(n, tile, amplitude)
    img = c.caustic_image(disp, normal, tile, 2.0, s, resolution=96)

    x = np.linspace(0, tile, 200001)
    k = 2 * np.pi / tile
    hx = -amplitude * k * np.sin(k * x)
    ds = np.sqrt(1 + hx**2)
    cos_i = np.clip((-hx * s[0] + s[2]) / ds, 0, 1)
    theta = np.arccos(cos_i)
    transmitted = np.where(cos_i > 0, cos_i * (1 - fresnel_by_angles(np.maximum(theta, 1e-9))), 0.0)
    y = transmitted * ds  # trapezoid rule (np.trapz is gone in numpy 2, np.trapezoid new)
    expected = np.sum(0.5 * (y[1:] + y[:-1]) * np.diff(x)) / (tile * s[2])
    assert img.mean() == pytest.approx(expected, rel=0.01)
    assert np.all(np.isfinite(img)) and img.min() >= 0


def test_energy_of_a_choppy_fft_tile_with_folds():
    p = OceanParams(resolution=64, tile_size=50.0, wind_speed=9.0, choppiness=1.0)
    f = FFTOcean(p).evaluate(4.0, fields=("displacement", "normal", "jacobian"))
    s = sun(25, 70)
    img = c.caustic_image(f["displacement"], f["normal"], 50.0, 4.0, s, jacobian=f["jacobian"])
    # Transmitted flux per patch, summed independently of the splat: ∫(ŝ·n)(1-F) J/n_z dA.
    nrm = f["normal"].reshape(-1, 3)
    cos_i = np.clip(nrm @ s, 0, 1)
    theta = np.arccos(np.clip(cos_i, 0, 1 - 1e-15))
    t = np.where(cos_i > 0, cos_i * (1 - fresnel_by_angles(np.maximum(theta, 1e-9))), 0)
    j = np.maximum(f["jacobian"].reshape(-1), 0)
    expected = np.mean(t * j / nrm[:, 2]) / s[2]
    assert img.mean() == pytest.approx(expected, rel=0.01)
    assert 0.9 < img.mean() < 1.0
    assert np.all(np.isfinite(img))


def contrast(amplitude, depth):
    disp, normal = sinusoid(256, 10.0, amplitude, waves=2)
    return c.caustic_image(disp, normal, 10.0, depth, sun(0), resolution=256).max()


def test_focusing_grows_with_steepness():
    peaks = [contrast(a, 3.0) for a in (0.01, 0.04, 0.08, 0.16)]
    assert all(b > a for a, b in zip(peaks, peaks[1:], strict=False)), peaks
    assert peaks[0] < 1.2 < peaks[-1]


def test_focusing_peaks_near_the_focal_depth_then_diffuses():
    """A crest of curvature A k² is a lens of focal depth 1/((1 − 1/n)·A k²) for overhead sun."""
    amplitude, k = 0.02, 2 * np.pi * 2 / 10.0
    focal = 1.0 / ((1 - 1 / N_WATER) * amplitude * k**2)
    depths = focal * np.array([0.1, 0.3, 1.0, 3.0, 30.0])
    peaks = [contrast(amplitude, d) for d in depths]
    assert peaks[0] < peaks[1] < peaks[2], peaks
    assert peaks[2] > 3 * peaks[0]
    assert peaks[3] < peaks[2] and peaks[4] < peaks[2]


@pytest.mark.parametrize(
    "kwargs,name",
    [
        ({"depth": 0.0}, "depth"),
        ({"depth": float("nan")}, "depth"),
        ({"tile_size": -1.0}, "tile_size"),
        ({"sun_direction": (1.0, 0.0, -0.2)}, "sun_direction"),
        ({"ior": 0.5}, "ior"),
        ({"resolution": 1}, "resolution"),
        ({"sample_blur": -1}, "sample_blur"),
    ],
)
def test_bad_input_names_the_parameter(kwargs, name):
    disp, normal = sinusoid(8, 1.0, 0.01)
    args = {"tile_size": 1.0, "depth": 1.0, **kwargs}
    with pytest.raises(ValueError, match=name):
        c.caustic_image(disp, normal, **args)
    with pytest.raises(ValueError, match="normal.shape"):
        c.caustic_image(disp, normal[:4], 1.0, 1.0)
