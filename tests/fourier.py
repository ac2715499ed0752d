"""An independent reference for the FFT ocean: its Fourier sum evaluated directly at arbitrary
points, mode by mode, from the waves `FFTOcean.modes` lists (no FFT, no lattice, no gather).

h̃(k, t) = h̃0·e^{−iωt} + conj(h̃0(−k))·e^{iωt} on the half spectrum ky ≥ 0; a real field with
multiplier m(k) is f(x) = Re Σ w·m(k)·h̃(k, t)·e^{ik·x}, w = 1 on the row ky = 0 (which holds
both k and −k) and 2 above it (the conjugate half below is implied).
"""

import numpy as np

from ocean_gerstner.core import OceanParams


def jonswap_sea(resolution, tile=200.0, chop=1.0, seed=3, **kw):
    """The wind sea the lattice tests sum: JONSWAP, 10 m/s at 100 km fetch."""
    return OceanParams(
        spectrum="jonswap",
        wind_speed=10.0,
        wind_direction=0.5,
        fetch=100e3,
        tile_size=tile,
        resolution=resolution,
        choppiness=chop,
        seed=seed,
        **kw,
    )


def sums(ocean, points_xy, t, chunk=2048):
    """{name: (M,) real Σ m(k)·h̃(k, t)·e^{ik·x}} at (M, 2) points for the eight spectral
    multipliers m(k) (h, dx, dy, h_x, h_y, dx_x, dy_y, dx_y; the D terms without λ), in float64."""
    kx, ky, h0, h0_mirror_conj, omega = (np.asarray(a) for a in ocean.modes)
    spectrum = h0 * np.exp(-1j * omega * t) + h0_mirror_conj * np.exp(1j * omega * t)
    live = spectrum != 0
    kx, ky, spectrum = kx[live], ky[live], spectrum[live]
    weight = np.where(ky > 0, 2.0, 1.0) * spectrum
    k = np.hypot(kx, ky)
    multipliers = {
        "h": np.ones_like(kx),
        "dx": 1j * kx / k,
        "dy": 1j * ky / k,
        "h_x": 1j * kx,
        "h_y": 1j * ky,
        "dx_x": -kx * kx / k,
        "dy_y": -ky * ky / k,
        "dx_y": -kx * ky / k,
    }
    table = np.stack([m * weight for m in multipliers.values()], axis=1)  # (modes, 8)
    pts = np.asarray(points_xy, dtype=np.float64)
    out = np.empty((len(pts), len(multipliers)))
    for lo in range(0, len(pts), chunk):
        p = pts[lo : lo + chunk]
        e = np.exp(1j * (p[:, :1] * kx[None, :] + p[:, 1:] * ky[None, :]))
        out[lo : lo + chunk] = (e @ table).real
    return dict(zip(multipliers, out.T, strict=True))


def fields(ocean, points_xy, t, chunk=2048):
    """(displacement (M, 3), unit normal (M, 3), Jacobian (M,)) of `ocean` at (M, 2) points."""
    s = sums(ocean, points_xy, t, chunk)
    lam = ocean.params.choppiness
    jxx, jyy, jxy = 1 + lam * s["dx_x"], 1 + lam * s["dy_y"], lam * s["dx_y"]
    jac = jxx * jyy - jxy * jxy
    hx, hy = s["h_x"], s["h_y"]
    normal = np.stack([jxy * hy - hx * jyy, hx * jxy - jxx * hy, jac], axis=1)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return np.stack([lam * s["dx"], lam * s["dy"], s["h"]], axis=1), normal, jac


def grid_points(size, n):
    """(n², 2) rest points of an n × n grid of side `size` centred on the origin, row-major
    (the add-on's mesh)."""
    axis = np.linspace(-size / 2, size / 2, n)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)
