"""Bessel functions J0 and J1 of real arguments, numpy only (the core does not use scipy):
Abramowitz & Stegun 9.4.1-9.4.6, polynomial below x = 3 and the modulus-phase form above,
absolute error < 1e-7 for all x."""

import numpy as np

from . import phase

_J0_SMALL = (1.0, -2.2499997, 1.2656208, -0.3163866, 0.0444479, -0.0039444, 0.0002100)
_J0_MODULUS = (0.79788456, -0.00000077, -0.00552740, -0.00009512, 0.00137237, -0.00072805)
_J0_MODULUS += (0.00014476,)
_J0_PHASE = (-0.78539816, -0.04166397, -0.00003954, 0.00262573, -0.00054125, -0.00029333)
_J0_PHASE += (0.00013558,)
_J1_SMALL = (0.5, -0.56249985, 0.21093573, -0.03954289, 0.00443319, -0.00031761, 0.00001109)
_J1_MODULUS = (0.79788456, 0.00000156, 0.01659667, 0.00017105, -0.00249511, 0.00113653)
_J1_MODULUS += (-0.00020033,)
_J1_PHASE = (-2.35619449, 0.12499612, 0.00005650, -0.00637879, 0.00074348, 0.00079824)
_J1_PHASE += (-0.00029166,)


def _poly(coefficients, u):
    out = np.full_like(u, coefficients[-1])
    for c in coefficients[-2::-1]:
        out *= u
        out += c
    return out


def _bessel(x, small, modulus, phase_terms, odd):
    x = np.asarray(x, dtype=np.float64)
    ax = np.abs(x)
    out = np.empty_like(ax)
    low = ax < 3.0
    u = (ax[low] / 3.0) ** 2
    out[low] = _poly(small, u) * (ax[low] if odd else 1.0)
    high = ~low
    v = 3.0 / ax[high]
    theta = ax[high] + _poly(phase_terms, v)
    out[high] = _poly(modulus, v) * np.cos(phase.wrapped(theta)) / np.sqrt(ax[high])
    return np.where(x < 0, -out, out) if odd else out


def j0(x):
    """J0(x), elementwise."""
    return _bessel(x, _J0_SMALL, _J0_MODULUS, _J0_PHASE, odd=False)


def j1(x):
    """J1(x), elementwise (odd: J1(−x) = −J1(x))."""
    return _bessel(x, _J1_SMALL, _J1_MODULUS, _J1_PHASE, odd=True)
