"""Spectra against their published integrals, limits and tail laws; spreading normalisation."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, spectra, spreading

G = 9.80665  # standard gravity, m/s²


def _m0(S, omega):
    # Independent quadrature (Simpson on a uniform grid), not the module's trapezoid.
    h = omega[1] - omega[0]
    return h / 3 * (S[0] + S[-1] + 4 * S[1:-1:2].sum() + 2 * S[2:-1:2].sum())


@pytest.mark.parametrize("u10", [5.0, 10.0, 20.0])
def test_fully_developed_pm_height(u10):
    omega = np.linspace(1e-3, 40.0, 400001)
    hs = 4 * math.sqrt(_m0(spectra.pierson_moskowitz(omega, u10), omega))
    assert hs == pytest.approx(0.2202 * u10**2 / G, rel=0.03)
    assert spectra.significant_wave_height(
        spectra.pierson_moskowitz(omega, u10), omega
    ) == pytest.approx(hs, rel=1e-6)


def test_pm_peak_is_where_the_spectrum_peaks():
    p = OceanParams(spectrum="pierson_moskowitz", wind_speed=12.0)
    omega = np.linspace(0.2, 3.0, 200001)
    found = omega[np.argmax(spectra.pierson_moskowitz(omega, 12.0))]
    assert spectra.peak_frequency(p) == pytest.approx(found, rel=1e-4)


def _pm_peak(u10):
    """The Pierson–Moskowitz peak: dS/dω = 0 of ω⁻⁵·exp(−0.74·(g/(U19.5·ω))⁴), U19.5 = 1.026·U10,
    is at ω⁴ = 0.8·0.74·(g/U19.5)⁴."""
    return (0.8 * 0.74) ** 0.25 * G / (1.026 * u10)


def _energy_law_hs(u10, fetch):
    """JONSWAP's measured energy–fetch law: Hs = 0.0016·sqrt(gF/U²)·U²/g."""
    return 0.0016 * math.sqrt(G * fetch / u10**2) * u10**2 / G


def _printed_peak(u10, fetch):
    """JONSWAP's printed peak law f_p = 3.5·(g/U10)·x̃^−0.33, as ω_p = 2π·f_p."""
    return 2 * math.pi * 3.5 * G / u10 * (G * fetch / u10**2) ** -0.33


def _hs(S, omega):
    return 4 * math.sqrt(_m0(S, omega))


@pytest.mark.parametrize("u10, fetch", [(5.0, 2e3), (10.0, 1e4), (10.0, 1e5), (20.0, 3e5)])
def test_jonswap_follows_the_measured_energy_and_peak_laws(u10, fetch):
    wp = _printed_peak(u10, fetch)
    assert G * fetch / u10**2 < 1.8e4  # below full development
    omega = np.linspace(1e-3, 60 * wp, 600001)
    s = spectra.jonswap(omega, u10, fetch)
    hs = _hs(s, omega)
    print(f"U10 {u10}, F {fetch:g}: Hs {hs:.4f} m, energy law {_energy_law_hs(u10, fetch):.4f} m")
    assert hs == pytest.approx(_energy_law_hs(u10, fetch), rel=0.005)
    assert spectra.jonswap_parameters(u10, fetch)[1] == pytest.approx(wp, rel=1e-12)
    assert omega[np.argmax(s)] == pytest.approx(wp, rel=1e-4)
    p = OceanParams(spectrum="jonswap", wind_speed=u10, fetch=fetch)
    assert spectra.peak_frequency(p) == pytest.approx(wp, rel=1e-12)


def test_moderate_sea_height():
    omega = np.linspace(1e-3, 60.0, 600001)
    hs = _hs(spectra.jonswap(omega, 10.0, 100e3), omega)
    assert hs == pytest.approx(1.62, abs=0.01)


@pytest.mark.parametrize("u10", [8.0, 25.0])
def test_jonswap_stops_growing_at_full_development(u10):
    """The cap is the fetch where the printed peak law reaches the PM peak; there the energy
    law's Hs is within 0.5 % of PM's 0.2202·U10²/g, and longer fetches change nothing."""
    wp_pm = _pm_peak(u10)
    x_cap = (2 * math.pi * 3.5 * G / (u10 * wp_pm)) ** (1 / 0.33)
    cap = x_cap * u10**2 / G
    omega = np.linspace(1e-3, 60 * wp_pm, 600001)
    at_cap = spectra.jonswap(omega, u10, cap * (1 - 1e-13))
    for fetch in (2 * cap, 1e7):
        np.testing.assert_allclose(spectra.jonswap(omega, u10, fetch), at_cap, rtol=1e-9)
    hs = _hs(at_cap, omega)
    print(f"U10 {u10}: cap x = {x_cap:.0f}, Hs {hs:.3f} m, PM {0.2202 * u10**2 / G:.3f} m")
    assert hs == pytest.approx(_energy_law_hs(u10, cap), rel=0.005)
    assert hs == pytest.approx(0.2202 * u10**2 / G, rel=0.005)
    assert spectra.jonswap_parameters(u10, 1e7)[1] == pytest.approx(wp_pm, rel=1e-12)


@pytest.mark.parametrize("fetch", [5e3, 50e3, 1e7])
def test_alpha_fit_keeps_the_old_parameter_fits(fetch):
    """ "alpha_fit": α = 0.076·x̃^−0.22, ω_p = 22·(g²/(U10·F))^(1/3) (Horvath 2015), capped
    where that peak reaches PM's, and the JONSWAP shape written out here."""
    u = 10.0
    wp_pm = _pm_peak(u)
    fetch_cap = (22 * G / (u * wp_pm)) ** 3 * u**2 / G
    f = min(fetch, fetch_cap)
    alpha, wp = 0.076 * (G * f / u**2) ** -0.22, 22 * (G**2 / (u * f)) ** (1 / 3)
    got = spectra.jonswap_parameters(u, fetch, "alpha_fit")
    assert got == pytest.approx((alpha, wp), rel=1e-12)
    omega = np.linspace(0.05, 10.0, 2001)
    sigma = np.where(omega <= wp, 0.07, 0.09)
    expected = (
        alpha
        * G**2
        * omega**-5
        * np.exp(-1.25 * (wp / omega) ** 4)
        * 3.3 ** np.exp(-((omega - wp) ** 2) / (2 * sigma**2 * wp**2))
    )
    got = spectra.jonswap(omega, u, fetch, normalisation="alpha_fit")
    np.testing.assert_allclose(got, expected, rtol=1e-12)
    p = OceanParams(wind_speed=u, fetch=fetch, jonswap_normalisation="alpha_fit")
    np.testing.assert_array_equal(spectra.frequency_spectrum(p, omega), got)


def test_tma_scales_the_same_jonswap():
    omega = np.linspace(0.05, 10, 500)
    phi = spectra.kitaigorodskii(omega, 4.0)
    for norm in spectra.JONSWAP_NORMALISATIONS:
        j = spectra.jonswap(omega, 9.0, 30e3, normalisation=norm)
        np.testing.assert_array_equal(
            spectra.tma(omega, 9.0, 30e3, 4.0, normalisation=norm), j * phi
        )
        p = OceanParams(spectrum="tma", wind_speed=9.0, fetch=30e3, depth=4.0)
        p = OceanParams.from_dict({**p.to_dict(), "jonswap_normalisation": norm})
        np.testing.assert_array_equal(spectra.frequency_spectrum(p, omega), j * phi)


def test_bad_jonswap_arguments_are_refused():
    omega = np.linspace(0.1, 3, 5)
    with pytest.raises(ValueError, match=r"normalisation = 'alpha' is not one of energy_law"):
        spectra.jonswap(omega, 10.0, 1e5, normalisation="alpha")
    with pytest.raises(ValueError, match=r"gamma = 0.5 is outside the allowed range \[1, inf\)"):
        spectra.tma(omega, 0.0, 1e5, 5.0, gamma=0.5)
    with pytest.raises(ValueError, match=r"^jonswap_normalisation = 'fit' .*energy_law, alpha_fit"):
        OceanParams(jonswap_normalisation="fit")
    assert OceanParams().jonswap_normalisation == "energy_law"


@pytest.mark.parametrize("name", ["pierson_moskowitz", "jonswap", "phillips"])
def test_tail_is_omega_to_the_minus_five(name):
    p = OceanParams(spectrum=name, wind_speed=10.0, fetch=80e3)
    wp = spectra.peak_frequency(p)
    omega = np.geomspace(4 * wp, 20 * wp, 200)
    slope = np.polyfit(np.log(omega), np.log(spectra.frequency_spectrum(p, omega)), 1)[0]
    assert slope == pytest.approx(-5.0, abs=0.2)


def test_tma_tends_to_jonswap_in_deep_water_and_never_exceeds_it():
    omega = np.linspace(0.05, 10, 5000)
    u, fetch = 12.0, 60e3
    j = spectra.jonswap(omega, u, fetch)
    np.testing.assert_allclose(spectra.tma(omega, u, fetch, math.inf), j, rtol=0)
    deep = spectra.tma(omega, u, fetch, 1e4)
    deep_enough = omega > 4 * math.sqrt(G / 1e4)  # ω·sqrt(h/g) > 4: k·h > 16, 1 − Φ < 1e-12
    np.testing.assert_allclose(deep[deep_enough], j[deep_enough], rtol=1e-12)
    for depth in (0.3, 2.0, 10.0, 100.0):
        assert np.all(spectra.tma(omega, u, fetch, depth) <= j)
    shallow = [_m0(spectra.tma(omega, u, fetch, d), omega) for d in (1.0, 3.0, 10.0, 30.0)]
    assert np.all(np.diff(shallow) > 0)


def _kh_by_bisection(omega_h):
    """k·h solving ω_h² = kh·tanh(kh) (ω_h = ω·sqrt(h/g)), by bisection to full precision."""
    lo, hi = 0.0, max(omega_h, omega_h**2) + 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if mid * math.tanh(mid) < omega_h**2 else (lo, mid)
    return 0.5 * (lo + hi)


def _thompson_vincent(omega_h):
    """Thompson & Vincent's (1983) piecewise approximation of Kitaigorodskii's factor."""
    if omega_h <= 1.0:
        return 0.5 * omega_h**2
    return 1.0 - 0.5 * (2.0 - omega_h) ** 2 if omega_h < 2.0 else 1.0


@pytest.mark.parametrize("depth", [0.5, 5.0, 80.0])
def test_kitaigorodskii_factor_is_the_exact_one(depth):
    omega_h = np.array([0.01, 0.3, 0.8, 1.0, 1.07, 1.5, 2.0, 3.0, 6.0])
    omega = omega_h * math.sqrt(G / depth)
    want = []
    for wh in omega_h:
        kh = _kh_by_bisection(wh)
        want.append(math.tanh(kh) ** 2 / (1 + 2 * kh / math.sinh(2 * kh)))
    np.testing.assert_allclose(spectra.kitaigorodskii(omega, depth), want, rtol=1e-12)


def test_kitaigorodskii_factor_is_the_ratio_of_wavenumber_densities():
    # Kitaigorodskii's definition: Φ = k^−3 dk/dω / (k∞^−3 dk∞/dω), via the group velocity.
    from ocean_gerstner.core import dispersion

    h = 5.0
    omega = np.linspace(0.05, 3.0, 400)
    k = dispersion.wavenumber(omega, h)
    dk = 1.0 / dispersion.group_velocity(k, h)
    k_inf = omega**2 / G
    exact = k**-3 * dk / (k_inf**-3 * (2 * omega / G))
    np.testing.assert_allclose(spectra.kitaigorodskii(omega, h), exact, rtol=1e-9)


def test_kitaigorodskii_factor_limits():
    h = 3.0
    scale = math.sqrt(G / h)  # ω = ω_h · scale
    shallow = np.array([1e-6, 1e-4, 1e-3])
    np.testing.assert_allclose(
        spectra.kitaigorodskii(shallow * scale, h), 0.5 * shallow**2, rtol=1e-6
    )
    deep = np.array([4.0, 10.0, 100.0, 1e4])  # k·h ≈ ω_h² ≥ 16, up to where sinh overflows
    np.testing.assert_allclose(spectra.kitaigorodskii(deep * scale, h), 1.0, rtol=1e-12)
    assert np.all(spectra.kitaigorodskii(np.array([0.0, -2.0]), h) == 0.0)
    np.testing.assert_array_equal(spectra.kitaigorodskii(np.array([0.0, 1.0]), math.inf), 1.0)
    for depth in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match=rf"depth = {depth!r} is outside"):
            spectra.kitaigorodskii(np.ones(2), depth)


def test_thompson_vincent_approximation_is_within_its_known_error():
    omega_h = np.linspace(0.01, 3.0, 29901)
    exact = spectra.kitaigorodskii(omega_h * math.sqrt(G / 2.0), 2.0)
    rel = np.array([_thompson_vincent(w) for w in omega_h]) / exact - 1
    worst = np.argmax(np.abs(rel))
    print(f"piecewise Φ: worst relative error {rel[worst]:+.4f} at ω_h = {omega_h[worst]:.3f}")
    assert 0.035 < abs(rel[worst]) < 0.042
    assert 1.0 < omega_h[worst] < 1.15


def test_no_wind_is_a_flat_sea():
    omega = np.linspace(0, 5, 11)
    for name in ("pierson_moskowitz", "jonswap", "tma", "phillips"):
        p = OceanParams(spectrum=name, wind_speed=0.0, depth=5.0)
        s = spectra.frequency_spectrum(p, omega)
        assert np.all(s == 0) and np.all(np.isfinite(s))
        assert spectra.peak_frequency(p) == 0.0


@pytest.mark.parametrize("kind", spreading.SPREADINGS)
@pytest.mark.parametrize("swell", [0.0, 0.4, 1.0])
def test_spreading_integrates_to_one(kind, swell):
    theta = (np.arange(20000) + 0.5) / 20000 * 2 * np.pi - np.pi
    wp = 0.9
    for omega in (0.2, 0.6, 0.9, 1.4, 3.0, 9.0):
        d = spreading.directional_spreading(theta, omega, wp, kind, swell, 10.0)
        assert np.all(d >= 0)
        assert d.sum() * 2 * np.pi / theta.size == pytest.approx(1.0, abs=2e-4)


def test_spreading_peaks_downwind_and_swell_narrows_it():
    theta = np.linspace(-np.pi, np.pi, 3601)
    for kind in ("cos2s", "hasselmann", "donelan_banner"):
        widths = []
        for swell in (0.0, 0.5, 1.0):
            d = spreading.directional_spreading(theta, 1.0, 1.0, kind, swell, 10.0)
            assert theta[np.argmax(d)] == pytest.approx(0.0, abs=1e-3)
            np.testing.assert_allclose(d, d[::-1], rtol=1e-9)
            widths.append(np.sqrt(np.sum(d * theta**2) / np.sum(d)))
        assert widths[0] > widths[1] > widths[2]


def _donelan_banner_beta_printed(r):
    """β of Donelan, Hamilton & Hui (1985) and Banner (1990) as printed, one ratio at a time."""
    if r < 0.95:
        return 2.61 * r**1.3
    if r < 1.6:
        return 2.28 * r**-1.3
    return 10.0 ** (-0.4 + 0.8393 * math.exp(-0.567 * math.log(r**2)))


def test_donelan_banner_beta_is_the_printed_law():
    ratios = [0.3, 0.7, 0.94, 0.95, 1.0, 1.3, 1.59, 1.6, 2.0, 4.0, 10.0]
    got = spreading.donelan_banner_beta(np.array(ratios))
    want = [_donelan_banner_beta_printed(r) for r in ratios]
    print("beta(r):", dict(zip(ratios, np.round(got, 4), strict=True)))
    np.testing.assert_allclose(got, want, rtol=1e-12)


@pytest.mark.parametrize("joint", [0.95, 1.6])
def test_donelan_banner_beta_is_continuous_at_its_joints(joint):
    below, above = spreading.donelan_banner_beta(np.array([joint * (1 - 1e-9), joint]))
    print(f"beta at {joint}: {below:.4f} below, {above:.4f} above")
    assert below == pytest.approx(above, rel=0.01)


def test_log_gamma_matches_the_standard_library():
    z = np.array([0.0, 1e-6, 0.5, 1.0, 2.5, 11.3, 80.0, 400.0])
    expected = np.array([math.lgamma(v + 1) for v in z])
    np.testing.assert_allclose(spreading.log_gamma_plus1(z), expected, rtol=1e-12, atol=1e-13)


@pytest.mark.parametrize("name", ["jonswap", "tma"])
def test_wavevector_spectrum_integrates_to_m0(name):
    p = OceanParams(
        spectrum=name, wind_speed=10.0, fetch=100e3, depth=15.0, swell=0.3, wind_direction=0.8
    )
    m0 = spectra.spectral_moment_m0(p)
    k = np.linspace(-1.5, 1.5, 1501)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    total = spectra.wavevector_spectrum(p, kx, ky).sum() * (k[1] - k[0]) ** 2
    assert total == pytest.approx(m0, rel=0.01)
