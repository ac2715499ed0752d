"""Wave spectra S(ω) (one-sided, m²·s) and their conversion to wave-vector space S(k) (m⁴).

All frequency spectra share Phillips' saturation range α·g²·ω⁻⁵ above the peak; they differ in
how they shape the peak. Wind speed is U10; Pierson–Moskowitz was fitted to U19.5 = 1.026·U10.
"""

import functools
import math

import numpy as np

from . import dispersion, ranges, spreading
from .dispersion import GRAVITY

PM_ALPHA = 0.0081
PM_BETA = 0.74
U19_5_PER_U10 = 1.026
JONSWAP_GAMMA = 3.3
JONSWAP_NORMALISATIONS = ("energy_law", "alpha_fit")
_PM_PEAK = (0.8 * PM_BETA) ** 0.25  # ω_p·U19.5/g of the PM spectrum (dS/dω = 0)
# JONSWAP's fetch laws (Hasselmann et al. 1973) in x̃ = g·F/U10², as ω_p·U10/g = c·x̃^−e:
# "energy_law" takes their printed peak law f_p = 3.5·(g/U10)·x̃^−0.33 and energy law
# m0 = 1.6e-7·U10⁴·x̃/g², the shape scaled to that m0; "alpha_fit" is the form of Horvath (2015)
# and real-time engines, ω_p = 22·(g²/(U10·F))^(1/3) with α = 0.076·x̃^−0.22, whose integral
# gives 10–35 % more Hs than the measured law (30 % at full development).
_PEAK_LAWS = {"energy_law": (2.0 * math.pi * 3.5, 0.33), "alpha_fit": (22.0, 1.0 / 3.0)}
# Full development: a sea stops growing where its peak law reaches Pierson–Moskowitz's peak; x̃
# is capped there for the peak and the energy alike (one fetch, one sea). The energy law then
# gives Hs = 0.0016·sqrt(x̃)·U10²/g = 0.219·U10²/g, 0.4 % below PM's 0.2202 (where it would
# reach PM's Hs the peak law is 0.3 % below PM's peak): the laws meet PM together.
FULLY_DEVELOPED_FETCH = {
    name: (c * U19_5_PER_U10 / _PM_PEAK) ** (1.0 / e) for name, (c, e) in _PEAK_LAWS.items()
}  # ≈ 1.88e4 (energy_law), 1.70e4 (alpha_fit)
# Below this U10 (m/s) the sea is calm (S = 0): its Hs would be < 1e-13 m, and ω_p ∝ g/U and
# U² would overflow and underflow for the subnormal speeds the accepted range [0, 60] allows.
CALM_WIND = 1e-6


def _positive(omega):
    """ω as float64 and a mask of ω > 0 (every spectrum is 0 at and below ω = 0)."""
    omega = np.asarray(omega, dtype=np.float64)
    return omega, omega > 0


def _saturation_range(omega, alpha, shape_exponent):
    """α g² ω⁻⁵ · exp(−shape_exponent(ω)), computed only where ω > 0 (0 elsewhere)."""
    omega, pos = _positive(omega)
    w = np.where(pos, omega, 1.0)
    with np.errstate(over="ignore"):
        s = alpha * GRAVITY**2 * w**-5.0 * np.exp(-shape_exponent(w))
    return np.where(pos, s, 0.0)


def pierson_moskowitz(omega, wind_speed):
    """Fully developed sea (Pierson & Moskowitz 1964): α g² ω⁻⁵ exp(−β (g / (U19.5 ω))⁴)."""
    if wind_speed < CALM_WIND:
        return np.zeros_like(np.asarray(omega, dtype=np.float64))
    omega0 = GRAVITY / (U19_5_PER_U10 * wind_speed)
    return _saturation_range(omega, PM_ALPHA, lambda w: PM_BETA * (omega0 / w) ** 4)


def _check_jonswap(gamma, normalisation):
    if normalisation not in _PEAK_LAWS:
        raise ValueError(
            f"normalisation = {normalisation!r} is not one of {', '.join(JONSWAP_NORMALISATIONS)}"
        )
    ranges.check_number("gamma", gamma, 1.0, math.inf, allow_inf=False)


def _peak_shape(omega, omega_p, gamma):
    """γ^r, r = exp(−(ω−ω_p)²/(2σ²ω_p²)), σ = 0.07 at and below the peak, 0.09 above."""
    sigma = np.where(omega <= omega_p, 0.07, 0.09)
    return gamma ** np.exp(-((omega - omega_p) ** 2) / (2.0 * sigma**2 * omega_p**2))


@functools.lru_cache(maxsize=16)
def _shape_integral(gamma):
    """∫ x⁻⁵·exp(−5/4·x⁻⁴)·γ^r(x) dx over x = ω/ω_p > 0: m0 = α·g²·ω_p⁻⁴ times this. Trapezoid in
    ln x from 0.3 (the integrand < 1e-60 below) to 1e3 (the x⁻⁵ tail beyond holds < 1e-12),
    accurate to ~1e-8 (γ = 1 gives 1/5 exactly)."""
    x = np.geomspace(0.3, 1e3, 40001)
    f = x**-4.0 * np.exp(-1.25 * x**-4.0) * _peak_shape(x, 1.0, gamma)  # x·integrand: d(ln x)
    return float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(np.log(x))))


def jonswap_parameters(wind_speed, fetch, normalisation="energy_law", gamma=JONSWAP_GAMMA):
    """(α, ω_p) of JONSWAP for U10 (m/s, > 0) and fetch (m), x̃ = g·F/U10² capped at full
    development (see _PEAK_LAWS, FULLY_DEVELOPED_FETCH). "energy_law": ω_p = 2π·3.5·(g/U10)·
    x̃^−0.33 and α such that the spectrum's m0 is 1.6e-7·U10⁴·x̃/g²; "alpha_fit":
    ω_p = 22·(g/U10)·x̃^(−1/3), α = 0.076·x̃^−0.22."""
    _check_jonswap(gamma, normalisation)
    x = min(GRAVITY * fetch / wind_speed**2, FULLY_DEVELOPED_FETCH[normalisation])
    c, e = _PEAK_LAWS[normalisation]
    omega_p = c * GRAVITY / wind_speed * x**-e
    if normalisation == "alpha_fit":
        return 0.076 * x**-0.22, omega_p
    m0 = 1.6e-7 * wind_speed**4 * x / GRAVITY**2
    return m0 * omega_p**4 / (GRAVITY**2 * _shape_integral(float(gamma))), omega_p


def jonswap(omega, wind_speed, fetch, gamma=JONSWAP_GAMMA, normalisation="energy_law"):
    """JONSWAP: α g² ω⁻⁵ exp(−5/4 (ω_p/ω)⁴) · γ^r, r = exp(−(ω−ω_p)²/(2σ²ω_p²)),
    σ = 0.07 below the peak and 0.09 above; α and ω_p from jonswap_parameters."""
    omega = np.asarray(omega, dtype=np.float64)
    if wind_speed < CALM_WIND:
        _check_jonswap(gamma, normalisation)
        return np.zeros_like(omega)
    alpha, wp = jonswap_parameters(wind_speed, fetch, normalisation, gamma)
    base = _saturation_range(omega, alpha, lambda w: 1.25 * (wp / w) ** 4)
    return base * _peak_shape(omega, wp, gamma)


def kitaigorodskii(omega, depth):
    """Kitaigorodskii's depth factor of the TMA spectrum, exactly: Φ = tanh²(kh) / (1 + 2kh /
    sinh 2kh) with k(ω) from ω² = g·k·tanh(kh). It is 1 in deep water, ½ω_h² in the shallow
    limit (ω_h = ω·sqrt(h/g)) and 0 at ω ≤ 0. (Thompson & Vincent's piecewise fit of it is off
    by up to 4 %.) depth in metres, > 0 or inf."""
    omega = np.asarray(omega, dtype=np.float64)
    if not (depth > 0):
        raise ValueError(f"depth = {depth!r} is outside the allowed range (0, inf]")
    if not np.isfinite(depth):
        return np.ones_like(omega)
    kh = dispersion.wavenumber(omega, depth) * depth
    pos = kh > 0
    kh = np.where(pos, kh, 1.0)
    # 2kh/sinh 2kh = 4kh·e^(−2kh) / (1 − e^(−4kh)): no overflow for large kh, exact as kh → 0.
    ratio = 4.0 * kh * np.exp(-2.0 * kh) / -np.expm1(-4.0 * kh)
    return np.where(pos, np.tanh(kh) ** 2 / (1.0 + ratio), 0.0)


def tma(omega, wind_speed, fetch, depth, gamma=JONSWAP_GAMMA, normalisation="energy_law"):
    """TMA (Bouws et al. 1985): the deep-water JONSWAP × Kitaigorodskii's depth factor."""
    return jonswap(omega, wind_speed, fetch, gamma, normalisation) * kitaigorodskii(omega, depth)


def phillips(omega, wind_speed):
    """Tessendorf's Phillips spectrum exp(−1/(kL)²)/k⁴ (L = U²/g) as a deep-water frequency
    spectrum, its free amplitude set so its tail is Phillips' α g² ω⁻⁵: then it is
    α g² ω⁻⁵ exp(−(g/(U10 ω))⁴), a PM shape with β = 1 and U10."""
    if wind_speed < CALM_WIND:
        return np.zeros_like(np.asarray(omega, dtype=np.float64))
    omega0 = GRAVITY / wind_speed
    return _saturation_range(omega, PM_ALPHA, lambda w: (omega0 / w) ** 4)


def peak_frequency(params):
    """ω_p in rad/s of the frequency spectrum that `params` selects (0 for a calm)."""
    u = params.wind_speed
    if u < CALM_WIND:
        return 0.0
    if params.spectrum == "pierson_moskowitz":
        return _PM_PEAK * GRAVITY / (U19_5_PER_U10 * u)
    if params.spectrum == "phillips":
        return 0.8**0.25 * GRAVITY / u
    # jonswap; TMA keeps JONSWAP's peak
    return jonswap_parameters(u, params.fetch, params.jonswap_normalisation)[1]


def frequency_spectrum(params, omega):
    """S(ω) of the spectrum named by `params.spectrum`."""
    name, u = params.spectrum, params.wind_speed
    if name == "pierson_moskowitz":
        return pierson_moskowitz(omega, u)
    norm = params.jonswap_normalisation
    if name == "jonswap":
        return jonswap(omega, u, params.fetch, normalisation=norm)
    if name == "tma":
        return tma(omega, u, params.fetch, params.depth, normalisation=norm)
    return phillips(omega, u)


def significant_wave_height(S, omega):
    """Hs = 4·sqrt(m0), m0 = ∫S dω by the trapezoidal rule over the given samples."""
    S = np.asarray(S, dtype=np.float64)
    omega = np.asarray(omega, dtype=np.float64)
    m0 = np.sum(0.5 * (S[1:] + S[:-1]) * np.diff(omega))
    return 4.0 * np.sqrt(m0)


def cumulative_energy(params, omega):
    """∫ S dω from omega[0] to each of the (increasing) samples, by the trapezoidal rule."""
    omega = np.asarray(omega, dtype=np.float64)
    s = frequency_spectrum(params, omega)
    return np.concatenate([[0.0], np.cumsum(0.5 * (s[1:] + s[:-1]) * np.diff(omega))])


QUADRATURE_SAMPLES = 20000


def quadrature_grid(omega_p, upper=np.inf, samples=QUADRATURE_SAMPLES):
    """The log-spaced ω grid (rad/s) every ∫ S dω of the engine uses: from ω_p/20, below which
    every spectrum here holds < 1e-9 of m0, to 200·ω_p, past which the ω⁻⁵ tail holds < 1e-9
    of it (or to `upper` when that is lower)."""
    return np.geomspace(omega_p / 20.0, min(omega_p * 200.0, upper), samples)


def spectral_moment_m0(params, samples=QUADRATURE_SAMPLES):
    """m0 = ∫S(ω)dω of `params`' spectrum on the quadrature grid."""
    wp = peak_frequency(params)
    if wp <= 0:
        return 0.0
    omega = quadrature_grid(wp, samples=samples)
    return (significant_wave_height(frequency_spectrum(params, omega), omega) / 4.0) ** 2


def wavevector_spectrum(params, kx, ky):
    """S(k) on wave vectors (m⁴): S(ω(k))·D(θ; ω)·(dω/dk)/k, so that ∫∫S(k) dkx dky = m0.
    θ is measured from the wind direction; k = 0 carries no energy."""
    kx = np.asarray(kx, dtype=np.float64)
    ky = np.asarray(ky, dtype=np.float64)
    k = np.hypot(kx, ky)
    omega = dispersion.angular_frequency(k, params.depth)
    cg = dispersion.group_velocity(k, params.depth)
    theta = np.arctan2(ky, kx) - params.wind_direction
    d = spreading.directional_spreading(
        theta, omega, peak_frequency(params), params.spreading, params.swell, params.wind_speed
    )
    safe_k = np.where(k > 0, k, 1.0)
    return np.where(k > 0, frequency_spectrum(params, omega) * d * cg / safe_k, 0.0)
