"""Slope variance: the rendered surface carries Cox & Munk's mean square slope at every distance
and wind (geometry + normal maps + GGX roughness), with the unresolved part from Elfouhaily et
al.'s (1997) spectrum.

Expectations: Cox & Munk's published fits, Pierson–Moskowitz's fully developed Hs, closed forms
of the ω⁻⁵ tail, slopes measured on realisations, and Blender's own roughness mapping."""

import dataclasses
import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, dispersion, slopes, spectra
from ocean_gerstner.core.cascades import CascadeOcean

G = dispersion.GRAVITY
WINDS = (3.0, 5.0, 10.0, 15.0, 20.0)


def _cox_munk(u10):
    u = 1.02 * u10  # U12.5 over the sea
    return 0.003 + 5.12e-3 * u, 3.16e-3 * u, 0.003 + 1.92e-3 * u


def test_cox_munk_is_the_published_fit():
    assert slopes.cox_munk(10.0) == pytest.approx(_cox_munk(10.0))
    total, up, cross = slopes.cox_munk(7.0)
    assert up + cross == pytest.approx(total, rel=0.01)  # the fits nearly add up, as published


@pytest.mark.parametrize("u10", WINDS)
def test_the_elfouhaily_spectrum_carries_cox_munk_s_slopes(u10):
    total, up, cross = slopes.elfouhaily_mss(u10)
    cm_total, cm_up, cm_cross = _cox_munk(u10)
    assert total == pytest.approx(cm_total, rel=0.25)
    assert cross == pytest.approx(cm_cross, rel=0.25)
    assert up == pytest.approx(cm_up, rel=0.5)  # at 3 m/s its upwind share is high
    assert up > cross


def test_the_elfouhaily_spectrum_has_cox_munk_s_wind_dependence():
    # d(mss)/dU10 between 5 and 15 m/s: Cox–Munk's 5.12e-3·1.02.
    slope = (slopes.elfouhaily_mss(15.0)[0] - slopes.elfouhaily_mss(5.0)[0]) / 10.0
    assert slope == pytest.approx(5.12e-3 * 1.02, rel=0.25)


@pytest.mark.parametrize("u10", [5.0, 10.0, 20.0])
def test_the_elfouhaily_long_waves_are_a_fully_developed_sea(u10):
    # At Ω = 0.84 its long-wave branch is PM-like: Hs near 0.22 U²/g, peak at k_p = g Ω²/U².
    k = np.geomspace(1e-4, 1e4, 100001)
    b_l, b_h = slopes.elfouhaily_curvature(k, u10)
    s = (b_l + b_h) / k**3
    hs = 4 * math.sqrt(np.sum(0.5 * (s[1:] + s[:-1]) * np.diff(k)))
    assert hs == pytest.approx(0.2202 * u10**2 / G, rel=0.2)
    assert k[np.argmax(s)] == pytest.approx(G * 0.84**2 / u10**2, rel=0.05)
    # ...and its short-wave branch peaks at the gravity-capillary minimum k_m = 370 rad/m.
    assert k[np.argmax(b_h)] == pytest.approx(370.0, rel=0.05)


def test_the_pm_tail_has_the_wrong_wind_dependence():
    # α g² ω⁻⁵ has k²S(ω) = α/ω: mss ≈ α·ln(ω_max/ω_p), logarithmic in U10.
    mss = []
    for u10 in (5.0, 10.0, 15.0):
        p = OceanParams(spectrum="pierson_moskowitz", wind_speed=u10)
        mss.append(slopes.band_mss(p, 0.0, 370.0)[0])
        w_max = math.sqrt(G * 370.0)
        assert mss[-1] == pytest.approx(
            0.0081 * math.log(w_max / spectra.peak_frequency(p)), rel=0.1
        )
    assert mss[2] / mss[0] < 1.5  # Cox–Munk's grows 2.6×
    assert _cox_munk(15.0)[0] / _cox_munk(5.0)[0] > 2.5


@pytest.mark.parametrize("wind_direction", [0.0, 0.7])
def test_band_mss_is_what_the_cascades_slopes_measure(wind_direction):
    # Slope variances measured on each cascade's grid (no choppiness: slopes are ∇h), over
    # seeds, against band_mss of the same band: total, upwind and crosswind.
    p = OceanParams(wind_speed=10.0, choppiness=0.0, wind_direction=wind_direction)
    wind = np.array([math.cos(wind_direction), math.sin(wind_direction)])
    seeds = range(6)
    measured = np.zeros((3, 3))
    for seed in seeds:
        o = CascadeOcean(dataclasses.replace(p, seed=seed), resolutions=(128, 128, 128))
        for c, tile in enumerate(o.tiles(1.0, dtype=np.float64)):
            s = tile["slope"]
            along = s @ wind
            measured[c] += [np.mean(np.sum(s**2, axis=-1)), np.mean(along**2), 0.0]
            measured[c, 2] = measured[c, 0] - measured[c, 1]
    measured /= len(seeds)
    measured[:, 2] = measured[:, 0] - measured[:, 1]
    for c, (lo, hi) in enumerate(o.bands):
        expected = slopes.band_mss(p, lo, hi)
        np.testing.assert_allclose(measured[c], expected, rtol=0.06)


def test_ggx_roughness_carries_the_slope_variance_in_blender_s_terms():
    # α² = 2σ² per axis; isotropic α² = mss.
    ax, ay = slopes.ggx_alpha(0.03, 0.02)
    assert ax**2 / 2 == pytest.approx(0.03) and ay**2 / 2 == pytest.approx(0.02)
    assert slopes.ggx_alpha(0.01, 0.01)[0] ** 2 == pytest.approx(0.02)
    # Cycles' Principled BSDF: α = r², aspect = sqrt(1 − 0.9·anisotropic),
    # α_x = α/aspect, α_y = α·aspect (svm closure.h).
    for ax, ay in ((0.3, 0.2), (0.1, 0.1), (0.25, 0.05)):
        r, aniso, rotation = slopes.blender_roughness(ax, ay)
        aspect = math.sqrt(1 - 0.9 * aniso)
        assert (r**2 / aspect, r**2 * aspect) == pytest.approx((ax, ay))
        assert rotation == 0.0 and 0 <= aniso <= 1
    r, aniso, rotation = slopes.blender_roughness(0.1, 0.3)  # crosswind the wider: turn 90°
    assert rotation == 0.25 and (r**2 / math.sqrt(1 - 0.9 * aniso)) == pytest.approx(0.3)
    r, aniso, _ = slopes.blender_roughness(0.4, 0.0)  # past Blender's range: major axis kept
    assert aniso == 1.0 and r**2 / math.sqrt(0.1) == pytest.approx(0.4)


@pytest.mark.parametrize("spectrum", ["jonswap", "pierson_moskowitz"])
@pytest.mark.parametrize("u10", WINDS)
def test_the_rendered_mss_is_cox_munk_s_from_1_m_to_10_km(spectrum, u10):
    p = OceanParams(spectrum=spectrum, wind_speed=u10)
    o = CascadeOcean(p)
    cm = _cox_munk(u10)[0]
    previous = None
    for distance in np.geomspace(1.0, 1e4, 9):
        fp = slopes.pixel_footprint(distance)
        assert fp == pytest.approx(2 * distance * math.tan(math.radians(39.6) / 2) / 1920)
        b = slopes.slope_budget(p, o.bands, fp, vertex_spacing=max(0.05, 8 * fp))
        parts = [b[name] for name in ("geometry", "normal_map", "roughness")]
        assert all(min(part) >= 0 for part in parts)
        total = sum(part[0] for part in parts)
        assert total == pytest.approx(cm, rel=0.25)
        assert b["total"][0] == pytest.approx(total)
        # What is shown is the model's spectrum over the band the pixel resolves.
        k_pixel = min(o.bands[-1][1], math.pi / fp)
        shown = slopes.band_mss(p, 0.0, k_pixel)[0]
        assert parts[0][0] + parts[1][0] == pytest.approx(shown, rel=1e-4, abs=1e-9)
        # The roughness's lobe carries exactly its part: α² = 2σ² per axis.
        ax, ay = b["alpha"]
        assert (ax**2 + ay**2) / 2 == pytest.approx(parts[2][0], rel=1e-9)
        # Farther: less geometry, more roughness (to the quadratures' 1e-5).
        if previous is not None:
            assert parts[0][0] <= previous[0][0] * (1 + 1e-5) + 1e-12
            assert parts[2][0] >= previous[2][0] * (1 - 1e-5)
        previous = parts
    geometry, _, roughness = parts  # at 10 km: mostly roughness
    assert geometry[0] < 0.2 * roughness[0]


def test_a_detail_normal_map_moves_slope_from_the_roughness_into_the_texture():
    p = OceanParams(wind_speed=10.0)
    bands = CascadeOcean(p).bands
    near = slopes.pixel_footprint(1.0)
    plain = slopes.slope_budget(p, bands, near)
    detail = slopes.slope_budget(p, bands, near, detail_top=60.0)
    extra = slopes.band_mss(p, bands[-1][1], 60.0)[0]
    assert detail["normal_map"][0] == pytest.approx(plain["normal_map"][0] + extra, rel=1e-4)
    assert detail["roughness"][0] == pytest.approx(plain["roughness"][0] - extra, rel=1e-4)
    assert detail["total"][0] == pytest.approx(plain["total"][0])
    # Far away the pixel filters the detail out: nothing changes.
    far = slopes.pixel_footprint(5000.0)
    assert slopes.slope_budget(p, bands, far, detail_top=60.0) == slopes.slope_budget(p, bands, far)


def test_invalid_inputs_are_refused():
    p = OceanParams()
    bands = ((0.0, 1.0), (1.0, 5.0))
    for call, message in (
        (lambda: slopes.cox_munk(0.0), "wind_speed = 0.0 is outside the allowed range (0, 60]"),
        (lambda: slopes.elfouhaily_mss(float("nan")), "wind_speed = nan is outside"),
        (lambda: slopes.elfouhaily_curvature(1.0, 10.0, 0.5), "omega = 0.5 is outside"),
        (lambda: slopes.band_mss(p, 2.0, 1.0), "must satisfy 0 ≤ k_min < k_max"),
        (lambda: slopes.pixel_footprint(-1.0), "distance = -1.0 is outside the allowed range"),
        (lambda: slopes.pixel_footprint(1.0, fov=4.0), "fov = 4.0 is outside the allowed range"),
        (lambda: slopes.pixel_footprint(1.0, width=0), "width = 0 must be an integer ≥ 1"),
        (lambda: slopes.ggx_alpha(-0.1, 0.0), "must be finite and ≥ 0"),
        (lambda: slopes.slope_budget(p, bands, 0.0), "footprint = 0.0 is outside"),
        (lambda: slopes.slope_budget(p, bands, 1.0, -1.0), "vertex_spacing = -1.0 is outside"),
        (lambda: slopes.slope_budget(p, ((0.0, 1.0), (2.0, 3.0)), 1.0), "share their bounds"),
        (lambda: slopes.slope_budget(p, ((0.5, 1.0),), 1.0), "from k_min = 0 up"),
        (lambda: slopes.slope_budget(p, bands, 1.0, detail_top=2.0), "detail_top = 2.0 is outside"),
        (lambda: slopes.cox_munk("fast"), "wind_speed = 'fast' must be a number in (0, 60]"),
    ):
        with pytest.raises(ValueError) as err:
            call()
        assert message in str(err.value)
