"""Directional spreading functions D(θ; ω), each normalised so that ∫D dθ = 1 over (−π, π].

θ is the angle from the wind direction. "cos2s" and "hasselmann" are cos^2s(θ/2) with the
frequency-dependent s of Mitsuyasu (1975) and Hasselmann (1980); "donelan_banner" is the sech²
law of Donelan, Hamilton & Hui (1985) with Banner's (1990) high-frequency β; "none" is uniform.
Swell (0..1) narrows any of them by a factor cos^2s'(θ/2), s' = 16·tanh(ω_p/ω)·swell²
(Horvath 2015), renormalised.
"""

import math

import numpy as np

from .dispersion import GRAVITY

SPREADINGS = ("none", "cos2s", "hasselmann", "donelan_banner")

# Lanczos approximation (g = 7, 9 terms) of ln Γ(z + 1) for z ≥ 0: |error| < 1e-14, vectorised
# (math.lgamma is scalar-only, and an FFT grid asks for it at every wave vector).
_LANCZOS_G = 7.0
_LANCZOS = (
    0.99999999999980993,
    676.5203681218851,
    -1259.1392167224028,
    771.32342877765313,
    -176.61502916214059,
    12.507343278686905,
    -0.13857109526572012,
    9.9843695780195716e-6,
    1.5056327351493116e-7,
)


def log_gamma_plus1(z):
    """ln Γ(z + 1) for z ≥ 0, elementwise."""
    z = np.asarray(z, dtype=np.float64)
    series = np.full_like(z, _LANCZOS[0])
    for i, c in enumerate(_LANCZOS[1:], start=1):
        series += c / (z + i)
    t = z + _LANCZOS_G + 0.5
    return 0.5 * math.log(2.0 * math.pi) + (z + 0.5) * np.log(t) - t + np.log(series)


def cos2s_normalisation(s):
    """Q(s) with ∫ Q(s)·cos^2s(θ/2) dθ = 1 over (−π, π]: 2^(2s−1)·Γ(s+1)² / (π·Γ(2s+1))."""
    s = np.asarray(s, dtype=np.float64)
    log_q = (2.0 * s - 1.0) * math.log(2.0) - math.log(math.pi)
    log_q = log_q + 2.0 * log_gamma_plus1(s) - log_gamma_plus1(2.0 * s)
    return np.exp(log_q)


def mitsuyasu_s(ratio, omega_p, wind_speed):
    """s(ω) of Mitsuyasu et al. (1975): s_p·(ω/ω_p)^5 below the peak, s_p·(ω/ω_p)^−2.5 above,
    s_p = 11.5·(g/(ω_p·U10))^2.5."""
    s_p = 11.5 * (GRAVITY / (omega_p * wind_speed)) ** 2.5
    # Each branch sees only its own side of the peak: the other side's power may overflow.
    return s_p * np.where(
        ratio <= 1.0, np.minimum(ratio, 1.0) ** 5.0, np.maximum(ratio, 1.0) ** -2.5
    )


def hasselmann_s(ratio, omega_p, wind_speed):
    """s(ω) of Hasselmann et al. (1980): 6.97·(ω/ω_p)^4.06 below the peak,
    9.77·(ω/ω_p)^μ above, μ = −2.33 − 1.45·(U10·ω_p/g − 1.17)."""
    mu = -2.33 - 1.45 * (wind_speed * omega_p / GRAVITY - 1.17)
    return np.where(
        ratio <= 1.0, 6.97 * np.minimum(ratio, 1.0) ** 4.06, 9.77 * np.maximum(ratio, 1.0) ** mu
    )


def donelan_banner_beta(ratio):
    """β(ω/ω_p) of the sech²(βθ) law: Donelan et al. (1985) 2.61·r^1.3 below 0.95 and
    2.28·r^−1.3 up to 1.6, Banner (1990) 10^(−0.4 + 0.8393·exp(−0.567·ln r²)) above; the three
    meet within 0.2 % at both joints."""
    with np.errstate(divide="ignore", over="ignore"):  # the branch not taken may overflow
        high = 10.0 ** (-0.4 + 0.8393 * np.exp(-0.567 * np.log(ratio**2)))
    mid = np.where(ratio < 1.6, 2.28 * ratio**-1.3, high)
    return np.where(ratio < 0.95, 2.61 * ratio**1.3, mid)


def _donelan_banner(theta, beta):
    """β/(2·tanh(βπ))·sech²(βθ), normalised over (−π, π]; β → 0 gives the uniform 1/2π."""
    beta = np.maximum(beta, 1e-12)
    sech = 1.0 / np.cosh(np.minimum(beta * np.abs(theta), 350.0))  # capped: cosh overflows
    return beta / (2.0 * np.tanh(beta * np.pi)) * sech**2


def swell_s(ratio, swell):
    """Extra cos^2s exponent of swell (Horvath 2015): 16·tanh(ω_p/ω)·swell²."""
    with np.errstate(divide="ignore"):
        return 16.0 * np.tanh(1.0 / ratio) * swell**2


# Donelan–Banner with swell has no closed-form normalisation. Both β and s' depend on ω/ω_p
# alone, so ∫ sech²(βθ)·cos^2s'(θ/2) dθ is tabulated once in ln(ω/ω_p) and interpolated.
_TABLE_LOG_RATIO = np.linspace(np.log(1e-3), np.log(1e3), 1201)
_TABLE_THETA = (np.arange(4096) + 0.5) / 4096 * 2.0 * np.pi - np.pi
_db_swell_tables = {}


def _donelan_banner_swell_norm(ratio, swell):
    table = _db_swell_tables.get(swell)
    if table is None:
        r = np.exp(_TABLE_LOG_RATIO)[:, None]
        shape = _donelan_banner(_TABLE_THETA[None, :], donelan_banner_beta(r))
        shape = shape * np.cos(_TABLE_THETA[None, :] / 2.0) ** (2.0 * swell_s(r, swell))
        table = shape.sum(axis=1) * (2.0 * np.pi / _TABLE_THETA.size)
        _db_swell_tables[swell] = table
    x = np.clip(np.log(ratio), _TABLE_LOG_RATIO[0], _TABLE_LOG_RATIO[-1])
    return np.interp(x, _TABLE_LOG_RATIO, table)


def directional_spreading(theta, omega, omega_p, kind, swell=0.0, wind_speed=0.0):
    """D(θ; ω) in 1/rad for angle θ from the wind, at angular frequency ω (arrays broadcast).
    Where ω ≤ 0 or there is no wind (ω_p = 0) it is uniform: no direction is preferred."""
    theta = np.angle(np.exp(1j * np.asarray(theta, dtype=np.float64)))  # wrap to (−π, π]
    omega = np.asarray(omega, dtype=np.float64)
    theta, omega = np.broadcast_arrays(theta, omega)
    if omega_p <= 0:
        return np.full(theta.shape, 1.0 / (2.0 * np.pi))
    ratio = np.where(omega > 0, omega, omega_p) / omega_p
    s_swell = swell_s(ratio, swell)
    half_cos = np.cos(theta / 2.0)  # ≥ 0 on (−π, π]
    if kind == "donelan_banner":
        d = _donelan_banner(theta, donelan_banner_beta(ratio))
        if swell > 0:
            d = d * half_cos ** (2.0 * s_swell) / _donelan_banner_swell_norm(ratio, swell)
    else:
        if kind == "cos2s":
            s = mitsuyasu_s(ratio, omega_p, wind_speed)
        elif kind == "hasselmann":
            s = hasselmann_s(ratio, omega_p, wind_speed)
        else:  # "none"
            s = np.zeros_like(ratio)
        s = s + s_swell
        d = cos2s_normalisation(s) * half_cos ** (2.0 * s)
    return np.where(omega > 0, d, 1.0 / (2.0 * np.pi))
