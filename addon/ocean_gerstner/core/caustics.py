"""Caustics on a flat floor under a periodic water tile.

Every surface sample refracts the sun (Snell, vector form) and carries the flux its patch lets
through, E·(ŝ·n)·dA_surface·(1 − F), to the floor z = −depth, where it is splatted bilinearly
onto a periodic image and smoothed by a Gaussian (the sun's disc plus a sampling kernel). The
image is that flux per unit floor area divided by the sun's irradiance on a horizontal plane,
so a flat sea gives the uniform value 1 − F(θ_sun) and in general mean(image) = transmitted
fraction: the splat and the Gaussian (DC gain 1) conserve the sum exactly.
"""

import math

import numpy as np

from . import ranges

WATER_IOR = 1.333
SUN_ANGULAR_RADIUS = math.radians(0.2666)  # the sun's disc, seen from the Earth
MAX_RESOLUTION = 512  # a frame's caustic image is at most this wide


def fresnel_dielectric(cos_i, ior=WATER_IOR):
    """Unpolarised Fresnel reflectance from air into a medium of index `ior` (exact equations)."""
    c = np.clip(np.asarray(cos_i, dtype=np.float64), 0.0, 1.0)
    cos_t = np.sqrt(1.0 - (1.0 - c * c) / (ior * ior))
    rs = (c - ior * cos_t) / (c + ior * cos_t)
    rp = (cos_t - ior * c) / (cos_t + ior * c)
    return 0.5 * (rs * rs + rp * rp)


def refract(sun, normal, ior=WATER_IOR):
    """Directions (…, 3) of sunlight after entering the water through unit `normal`s (…, 3);
    `sun` is the unit vector towards the sun. Also returns cos θ_i = ŝ·n (clipped at 0)."""
    cos_i = np.clip(normal @ sun, 0.0, 1.0)
    eta = 1.0 / ior
    cos_t = np.sqrt(1.0 - eta * eta * (1.0 - cos_i * cos_i))
    # t = η·(−ŝ) + (η cos θi − cos θt)·n: from air into water there is no total reflection.
    # Component by component: broadcast over the (…, 3) axis, numpy's loops run 3 elements at
    # a time (7× slower at 256²).
    scale = eta * cos_i - cos_t
    t = np.empty(np.shape(normal), dtype=np.result_type(normal, sun, np.float64))
    for c in range(3):
        np.multiply(scale, normal[..., c], out=t[..., c])
        t[..., c] -= eta * sun[c]
    return t, cos_i


def _check(name, value, ok, allowed):
    """ValueError naming an argument whose shape or direction is not allowed."""
    if not ok:
        raise ValueError(f"{name} = {value!r} is not allowed: expected {allowed}")


def caustic_image(
    displacement,
    normal,
    tile_size,
    depth,
    sun_direction=(0.0, 0.0, 1.0),
    resolution=None,
    jacobian=None,
    ior=WATER_IOR,
    sample_blur=0.75,
    sun_radius=SUN_ANGULAR_RADIUS,
):
    """Caustic intensity (R, R) float64 on the floor `depth` metres below the mean surface.

    `displacement` (N, N, 3) and unit `normal` (N, N, 3) are the tile's fields with grid point
    [i, j] resting at (i, j)·L/N (FFTOcean.evaluate's layout); `jacobian` (N, N) is the area
    ratio of the horizontal map (None = 1, no choppiness); folded patches (J < 0) carry no
    flux. Pixel [a, b] covers x ∈ [a, a+1)·L/R, y ∈ [b, b+1)·L/R. `sample_blur` is the
    kernel's σ in surface-sample spacings, `sun_radius` the sun's angular radius (rad): its
    blur grows with depth, which is how deep caustics fade out.
    """
    d = np.asarray(displacement, dtype=np.float64)
    nrm = np.asarray(normal, dtype=np.float64)
    _check(
        "displacement.shape",
        d.shape,
        d.ndim == 3 and d.shape[0] == d.shape[1] and d.shape[2] == 3 and d.shape[0] >= 2,
        "(N, N, 3) with N >= 2",
    )
    n = d.shape[0]
    _check("normal.shape", nrm.shape, nrm.shape == d.shape, f"{d.shape} (as displacement)")
    ranges.check_positive("tile_size", tile_size)
    ranges.check_positive("depth", depth)
    ranges.check_number("ior", ior, 1.0, 3.0)
    ranges.check_number("sample_blur", sample_blur, 0.0, math.inf, allow_inf=False)
    ranges.check_number("sun_radius", sun_radius, 0.0, 0.5)
    res = n if resolution is None else resolution
    ranges.check_number("resolution", res, 2, 8192, integer=True)
    sun = np.asarray(sun_direction, dtype=np.float64)
    length = float(np.linalg.norm(sun)) if sun.shape == (3,) else 0.0
    _check(
        "sun_direction",
        tuple(sun.ravel()),
        length > 0 and sun[2] / length > 1e-3,
        "3-vectors above the horizon (z > 0)",
    )
    sun = sun / length

    nrm = nrm.reshape(-1, 3)
    t, cos_i = refract(sun, nrm, ior)
    # Flux through each patch per horizontal irradiance: (ŝ·n)·(J dA / n_z)·(1 − F) / ŝ_z.
    area = (tile_size / n) ** 2
    if jacobian is not None:
        j = np.asarray(jacobian, dtype=np.float64)
        _check("jacobian.shape", j.shape, j.shape == (n, n), f"({n}, {n})")
        area = area * np.maximum(j.reshape(-1), 0.0)
    flux = cos_i / np.maximum(nrm[:, 2], 1e-6) * area * (1.0 - fresnel_dielectric(cos_i, ior))
    flux /= sun[2]

    idx = np.arange(n) * (tile_size / n)
    pos = d.reshape(-1, 3).copy()
    pos[:, 0] += np.repeat(idx, n)
    pos[:, 1] += np.tile(idx, n)
    travel = (-depth - pos[:, 2]) / t[:, 2]  # t_z < 0: refracted light always goes down
    u = (pos[:, 0] + travel * t[:, 0]) * (res / tile_size) - 0.5  # pixel centres at a + 1/2
    v = (pos[:, 1] + travel * t[:, 1]) * (res / tile_size) - 0.5

    image = _splat(u, v, flux, res) / (tile_size / res) ** 2
    pixel = tile_size / res
    # Sun disc: a cone of half-angle r/ior under water spreads a point over radius depth·tan;
    # a Gaussian of σ = radius/2 stands in for the disc.
    sigma = math.hypot(sample_blur * tile_size / n, 0.5 * depth * math.tan(sun_radius / ior))
    return _gaussian_periodic(image, sigma / pixel)


def _splat(u, v, weight, res):
    """Bilinear, periodic splat of `weight` at fractional pixel coordinates (u, v)."""
    u0, v0 = np.floor(u), np.floor(v)
    fu, fv = u - u0, v - v0
    gu, gv = 1 - fu, 1 - fv
    i0, j0 = u0.astype(np.int64) % res, v0.astype(np.int64) % res
    i1, j1 = i0 + 1, j0 + 1
    i1[i1 == res] = 0
    j1[j1 == res] = 0
    i0 *= res
    i1 *= res
    # The four corners' indices and weights, corner after corner into one array each (the
    # order bincount sums them in), without a temporary per corner.
    n = len(weight)
    index, w = np.empty(4 * n, np.int64), np.empty(4 * n)
    for c, (i, j, a, b) in enumerate(
        ((i0, j0, gu, gv), (i1, j0, fu, gv), (i0, j1, gu, fv), (i1, j1, fu, fv))
    ):
        part = slice(c * n, (c + 1) * n)
        np.add(i, j, out=index[part])
        np.multiply(a, b, out=w[part])
        w[part] *= weight
    return np.bincount(index, weights=w, minlength=res * res).reshape(res, res)


def _gaussian_periodic(image, sigma_px):
    """Periodic Gaussian blur by FFT; the zero frequency is untouched, so the mean is kept."""
    if sigma_px <= 0:
        return image
    res = image.shape[0]
    f = np.fft.fftfreq(res)
    fr = np.fft.rfftfreq(res)
    kernel = np.exp(-2.0 * (np.pi * sigma_px) ** 2 * (f[:, None] ** 2 + fr[None, :] ** 2))
    return np.fft.irfft2(np.fft.rfft2(image) * kernel, s=image.shape)


def frame_field(result, grid_n, tile_size, size, floor_depth, local_sun):
    """(image (R, R) indexed [x, y], offset (x, y), period) of a floor's caustics for one
    frame's fields `result`, lit by `local_sun` (object space, unit). FFT: the periodic tile
    (its "tile" fields); Gerstner: the mesh's grid_n × grid_n vertices of a `size` plane, taken
    as one tile (light leaving one edge re-enters at the other, a small error at the plane's
    rim only)."""
    tile = result.get("tile")
    if tile is not None:
        disp, normal, jac = tile["displacement"], tile["normal"], tile["jacobian"]
        period, offset = tile_size, (0.0, 0.0)
    else:
        shape = (grid_n, grid_n)
        disp = result["displacement"].reshape(*shape, 3)
        normal = result["normal"].reshape(*shape, 3)
        jac = result["jacobian"].reshape(shape)
        period, offset = size * grid_n / (grid_n - 1), (-0.5 * size, -0.5 * size)
    res = min(disp.shape[0], MAX_RESOLUTION)
    if local_sun[2] <= 1e-3:  # the sun is down: no direct light reaches the floor
        image = np.zeros((res, res))
    else:
        image = caustic_image(
            disp, normal, period, floor_depth, local_sun, resolution=res, jacobian=jac
        )
    return image, offset, period
