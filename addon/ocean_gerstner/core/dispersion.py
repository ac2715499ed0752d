"""Linear water-wave dispersion: ω(k) for deep, finite-depth and capillary-gravity waves."""

import numpy as np

GRAVITY = 9.80665  # m/s², standard gravity (the report's own model keeps its 9.81)
SURFACE_TENSION = 0.074  # N/m, clean water at about 20 °C
WATER_DENSITY = 1000.0  # kg/m³

# Beyond k·h = 20, tanh(k·h) = 1 to within 1e-17: treat as deep, and avoid overflow in cosh.
_DEEP_KH = 20.0


def _restoring(k, capillary):
    """g·k (+ σ/ρ·k³): the restoring term that tanh(k·h) multiplies in ω²."""
    if capillary:
        return GRAVITY * k + (SURFACE_TENSION / WATER_DENSITY) * k**3
    return GRAVITY * k


def angular_frequency(k, depth=float("inf"), capillary=False):
    """ω(k) in rad/s: ω² = (g·k + σk³/ρ)·tanh(k·h). k in rad/m (≥ 0), depth h in metres."""
    k = np.asarray(k, dtype=np.float64)
    omega2 = _restoring(k, capillary)
    if np.isfinite(depth):
        omega2 = omega2 * np.tanh(k * depth)
    return np.sqrt(omega2)


def group_velocity(k, depth=float("inf"), capillary=False):
    """dω/dk in m/s, analytically: (dω²/dk) / 2ω. At k = 0 in finite depth it is the
    shallow-water speed sqrt(g·h); in deep water it is 0 there (no such wave exists)."""
    k = np.asarray(k, dtype=np.float64)
    sigma_rho = SURFACE_TENSION / WATER_DENSITY if capillary else 0.0
    a = _restoring(k, capillary)
    da = GRAVITY + 3.0 * sigma_rho * k**2
    if np.isfinite(depth):
        kh = np.minimum(k * depth, _DEEP_KH)
        domega2 = da * np.tanh(kh) + a * depth / np.cosh(kh) ** 2
    else:
        domega2 = da
    omega = angular_frequency(k, depth, capillary)
    safe = np.where(omega > 0, omega, 1.0)
    cg = np.where(omega > 0, domega2 / (2.0 * safe), 0.0)
    if np.isfinite(depth):
        cg = np.where(k == 0, np.sqrt(GRAVITY * depth), cg)
    return cg


def wavenumber(omega, depth=float("inf")):
    """Inverse of gravity-wave dispersion: k(ω) with ω² = g·k·tanh(k·h), by Newton iteration
    from Fenton's explicit approximation (converges to machine precision in a few steps)."""
    omega = np.asarray(omega, dtype=np.float64)
    k_deep = omega**2 / GRAVITY
    if not np.isfinite(depth):
        return k_deep
    kh0 = k_deep * depth
    with np.errstate(divide="ignore", invalid="ignore"):
        # Fenton & McKee (1990): k·h ≈ kh0 · coth(kh0^(3/4))^(2/3)
        kh = kh0 / np.tanh(np.maximum(kh0, 1e-300) ** 0.75) ** (2.0 / 3.0)
        for _ in range(4):
            th = np.tanh(kh)
            f = kh * th - kh0
            df = th + kh * (1.0 - th**2)
            kh = kh - f / df
    return np.where(omega > 0, kh / depth, 0.0)
