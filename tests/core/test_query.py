"""Surface queries at world points: the adapters reproduce the models, the inverse of the choppy
map agrees with a brute-force search, velocities with finite differences, tiles repeat."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, query

CHOPPY = OceanParams(
    spectrum="jonswap", wind_speed=10.0, choppiness=1.5, resolution=128, tile_size=200.0, seed=4
)


def _fft_forward(ocean, t, k_max=math.inf):
    """D(x0) (K, 3) at arbitrary rest points, summed mode by mode from the ocean's public half
    spectrum h̃(k, t): Re Σ w·m·h̃·e^{ik·x0}, w = 2 off the ky = 0 column (the mirror modes);
    only the modes of |k| ≤ k_max."""
    kx, ky, *_ = ocean.modes
    ht = ocean.spectrum(t)
    k = np.hypot(kx, ky)
    w = np.where(ky > 0, 2.0, 1.0) * (k <= k_max)
    lam = ocean.params.choppiness
    inv = np.divide(1.0, k, out=np.zeros_like(k), where=k > 0)
    coef = np.stack([w * lam * 1j * kx * inv * ht, w * lam * 1j * ky * inv * ht, w * ht], -1)
    kx, ky, coef = kx.ravel(), ky.ravel(), coef.reshape(-1, 3)

    def forward(x0):
        return (np.exp(1j * (np.outer(x0[:, 0], kx) + np.outer(x0[:, 1], ky))) @ coef).real

    return forward


def _wave_forward(waves, t):
    return lambda x0: waves.evaluate(x0, t, ("displacement",))["displacement"]


def _brute_force(forward, points, radius, spacing=0.5):
    """For each world point p: every rest point x0 within `radius` of p with x0 + D_h(x0) = p,
    as local minima of the residual on a grid, each refined by compass search to 1e-8 m (all
    searches in lockstep, so that each step is one call of `forward`). Returns per point a list
    of (x0, D(x0))."""
    u = np.arange(-radius, radius + spacing / 2, spacing)
    offsets = np.stack(np.meshgrid(u, u, indexing="ij"), axis=-1).reshape(-1, 2)
    starts, owner = [], []
    for i, p in enumerate(points):
        grid = p + offsets
        res = np.linalg.norm(grid + forward(grid)[:, :2] - p, axis=1).reshape(len(u), len(u))
        pad = np.pad(res, 1, constant_values=np.inf)
        neighbours = [
            pad[1 + a : 1 + a + len(u), 1 + b : 1 + b + len(u)]
            for a in (-1, 0, 1)
            for b in (-1, 0, 1)
            if a or b
        ]
        minima = np.flatnonzero((res <= np.min(neighbours, axis=0)).ravel())
        starts += list(grid[minima])
        owner += [i] * len(minima)
    c, owner = np.array(starts), np.array(owner)
    target = np.asarray(points)[owner]
    h = np.full(len(c), spacing)
    compass = np.stack(np.meshgrid([-1, 0, 1], [-1, 0, 1], indexing="ij"), -1).reshape(-1, 2)
    while np.any(h > 1e-8):
        trial = c[:, None, :] + compass[None, :, :] * h[:, None, None]  # (S, 9, 2)
        flat = trial.reshape(-1, 2)
        r = np.linalg.norm(flat + forward(flat)[:, :2] - np.repeat(target, 9, axis=0), axis=1)
        best = np.argmin(r.reshape(-1, 9), axis=1)
        c = trial[np.arange(len(c)), best]
        h = np.where(best == 4, h / 2, h)  # the centre is best: shrink
    d = forward(c)
    found = [[] for _ in points]
    for x0, di, i in zip(c, d, owner, strict=True):
        if np.linalg.norm(x0 + di[:2] - points[i]) < 1e-7:
            if all(np.linalg.norm(x0 - x) > 1e-4 for x, _ in found[i]):
                found[i].append((x0, di))
    return found


def _check_against_brute_force(model, forward, points, t, radius):
    q = query.query(model, points, t)
    errors = []
    for i, solutions in enumerate(_brute_force(forward, points, radius)):
        assert len(solutions) == 1  # J > 0 everywhere here: one rest point per world point
        x0, d = solutions[0]
        errors.append(abs(q.height[i] - d[2]))
        assert np.linalg.norm(q.rest[i] - x0) < 1e-5
    print(
        f"height error vs brute force: max {max(errors) * 1e3:.2e} mm over {len(points)} points; "
        f"iterations {q.iterations.min()}..{q.iterations.max()} (mean {q.iterations.mean():.1f})"
    )
    assert max(errors) <= 1e-3
    assert np.all(q.converged) and q.iterations.max() <= 8
    return q


def test_fft_adapter_reproduces_the_tile_at_its_nodes():
    ocean = FFTOcean(CHOPPY)
    t = 13.7
    grid = ocean.evaluate(t)
    nodes = ocean.grid_points().reshape(-1, 2)
    pick = np.random.default_rng(0).choice(len(nodes), 300, replace=False)
    d, jac = query.FFTSurface(ocean).displacement_and_jacobian(nodes[pick], t)
    np.testing.assert_allclose(d, grid["displacement"].reshape(-1, 3)[pick], atol=1e-12)
    det = (1 + jac[:, 0, 0]) * (1 + jac[:, 1, 1]) - jac[:, 0, 1] * jac[:, 1, 0]
    np.testing.assert_allclose(det, grid["jacobian"].reshape(-1)[pick], atol=1e-12)
    q = query.query(ocean, nodes[pick] + d[:, :2], t)  # world points of those nodes
    np.testing.assert_allclose(q.rest, nodes[pick], atol=1e-6)
    np.testing.assert_allclose(q.normal, grid["normal"].reshape(-1, 3)[pick], atol=1e-6)


def test_wave_set_adapter_reproduces_evaluate():
    w = WaveSet.from_spectrum(CHOPPY, count=24, steepness=0.9)
    pts = np.random.default_rng(1).uniform(-300, 300, (400, 2))
    ref = w.evaluate(pts, 4.2)
    d, jac = query.WaveSetSurface(w).displacement_and_jacobian(pts, 4.2)
    np.testing.assert_allclose(d, ref["displacement"], atol=1e-12)
    tangent = np.stack([1 + jac[:, 0, 0], jac[:, 1, 0], jac[:, 2, 0]], axis=1)
    np.testing.assert_allclose(
        tangent / np.linalg.norm(tangent, axis=1)[:, None], ref["tangent"], atol=1e-12
    )
    det = (1 + jac[:, 0, 0]) * (1 + jac[:, 1, 1]) - jac[:, 0, 1] * jac[:, 1, 0]
    np.testing.assert_allclose(det, ref["jacobian"], atol=1e-12)


def test_choppy_fft_height_matches_brute_force():
    ocean = FFTOcean(CHOPPY)
    t = 21.0
    grid = ocean.evaluate(t)
    assert grid["jacobian"].min() > 0  # no folds at this choppiness: the inverse is unique
    reach = np.hypot(*grid["displacement"][..., :2].reshape(-1, 2).T).max()
    # Random points, plus the world point of the most compressed node (the sharpest crest).
    rng = np.random.default_rng(2)
    worst = np.unravel_index(np.argmin(grid["jacobian"]), grid["jacobian"].shape)
    sharp = ocean.grid_points()[worst] + grid["displacement"][worst][:2]
    points = np.vstack([rng.uniform(0, CHOPPY.tile_size, (5, 2)), sharp])
    _check_against_brute_force(ocean, _fft_forward(ocean, t), points, t, reach + 0.5)


def test_steep_gerstner_height_matches_brute_force():
    w = WaveSet.from_spectrum(CHOPPY, count=32, steepness=0.97)
    assert w.steepness_sum == pytest.approx(0.97)
    t = 8.0
    rng = np.random.default_rng(3)
    rest = rng.uniform(-50, 50, (20000, 2))
    jac = w.evaluate(rest, t, ("displacement", "jacobian"))
    i = int(np.argmin(jac["jacobian"]))
    sharp = rest[i] + jac["displacement"][i, :2]
    points = np.vstack([rng.uniform(-50, 50, (5, 2)), sharp])
    radius = w.max_displacement[0] + 0.5
    _check_against_brute_force(w, _wave_forward(w, t), points, t, radius)


@pytest.mark.parametrize("kind", ["fft", "gerstner"])
def test_velocity_is_the_time_derivative_of_the_displacement(kind):
    t, dt = 30.0, 1e-4
    if kind == "fft":
        ocean = FFTOcean(CHOPPY)
        nodes = ocean.grid_points().reshape(-1, 2)
        pick = np.random.default_rng(4).choice(len(nodes), 200, replace=False)
        rest = nodes[pick]

        def disp(time):
            return ocean.evaluate(time, ("displacement",))["displacement"].reshape(-1, 3)[pick]

        model = ocean
    else:
        model = WaveSet.from_spectrum(CHOPPY, count=24, steepness=0.9)
        rest = np.random.default_rng(4).uniform(-100, 100, (200, 2))

        def disp(time):
            return model.evaluate(rest, time, ("displacement",))["displacement"]

    fd = (disp(t + dt) - disp(t - dt)) / (2 * dt)
    world = rest + disp(t)[:, :2]
    q = query.query(model, world, t)
    np.testing.assert_allclose(q.rest, rest, atol=1e-6)
    scale = np.abs(fd).max()
    err = np.abs(q.velocity - fd).max()
    print(f"{kind}: velocity vs central difference: max error {err:.1e} m/s of {scale:.2f} m/s")
    assert err < 1e-5 * scale


def test_points_far_outside_the_tile_see_the_periodic_sea():
    ocean = FFTOcean(CHOPPY)
    size = CHOPPY.tile_size
    p = np.random.default_rng(5).uniform(0, size, (8, 2))
    base = query.query(ocean, p, 3.0)
    for shift in ((3 * size, -7 * size), (500 * size, 500 * size), (-size, 0.0)):
        far = query.query(ocean, p + shift, 3.0)
        np.testing.assert_allclose(far.height, base.height, atol=1e-9)
        np.testing.assert_allclose(far.normal, base.normal, atol=1e-9)
        np.testing.assert_allclose(far.rest - shift, base.rest, atol=1e-8)


def test_summed_surfaces_add():
    w = WaveSet.from_spectrum(CHOPPY, count=16, steepness=0.8)
    parts = [
        WaveSet(w.amplitude[s], w.wavevector[s], w.omega[s], w.phase[s], w.steepness[s])
        for s in (slice(0, 8), slice(8, 16))
    ]
    pts = np.random.default_rng(6).uniform(-40, 40, (50, 2))
    whole = query.query(w, pts, 2.0)
    summed = query.query(query.SurfaceSum(parts), pts, 2.0)
    np.testing.assert_allclose(summed.height, whole.height, atol=1e-9)
    np.testing.assert_allclose(summed.velocity, whole.velocity, atol=1e-9)


@pytest.mark.parametrize("wavelength", [4.0, 13.0])
def test_a_band_limited_fft_surface_is_the_sum_of_its_long_waves(wavelength):
    """Against the mode-by-mode sum of only the modes with |k| ≤ 2π/wavelength: displacement,
    and its derivatives by central differences of that sum; to 1 µm and 1e-6, as a band sums
    in single precision (hulls sample it to 0.1 mm)."""
    ocean = FFTOcean(CHOPPY)
    k_max = 2 * math.pi / wavelength
    band = query.band_limited(ocean, k_max)
    assert band is query.band_limited(ocean, k_max)  # kept for the next frame
    assert query.band_limited(ocean, 10.0) is query.as_surface(ocean)  # above the shortest wave
    forward = _fft_forward(ocean, 3.0, k_max)
    pts = np.random.default_rng(8).uniform(-300, 300, (40, 2))
    d, jac = band.displacement_and_jacobian(pts, 3.0)
    np.testing.assert_allclose(d, forward(pts), atol=1e-6)
    h = 1e-4
    for j, e in enumerate(np.eye(2) * h):
        slope = (forward(pts + e) - forward(pts - e)) / (2 * h)
        np.testing.assert_allclose(jac[:, :, j], slope, atol=1e-6)
    # the cut is real: the full sea differs by the short waves' centimetres
    full = query.as_surface(ocean).displacement_and_jacobian(pts, 3.0)[0]
    assert np.abs(full[:, 2] - d[:, 2]).max() > 1e-3


def test_a_band_limited_wave_set_keeps_its_long_waves():
    w = WaveSet.from_spectrum(CHOPPY, count=16, steepness=0.8)
    lengths = 2 * math.pi / np.hypot(*w.wavevector.T)
    cut = float(np.median(lengths))
    keep = lengths >= cut
    long = WaveSet(w.amplitude[keep], w.wavevector[keep], w.omega[keep], w.phase[keep],
                   w.steepness[keep])  # fmt: skip
    pts = np.random.default_rng(9).uniform(-40, 40, (30, 2))
    band = query.band_limited(w, 2 * math.pi / cut)
    np.testing.assert_allclose(
        query.heights(band, pts, 1.5), query.heights(long, pts, 1.5), atol=1e-9
    )
    assert query.band_limited(w, 2 * math.pi / lengths.min()) is query.as_surface(w)
    summed = query.band_limited(query.SurfaceSum([w, w]), 2 * math.pi / cut)
    np.testing.assert_allclose(
        query.heights(summed, pts, 1.5), query.heights(query.SurfaceSum([long, long]), pts, 1.5),
        atol=1e-9,
    )  # fmt: skip


@pytest.mark.parametrize("k_max", [0.0, -1.0, math.nan])
def test_a_band_limit_must_be_positive(k_max):
    with pytest.raises(ValueError, match="^k_max = "):
        query.band_limited(FFTOcean(OceanParams(resolution=16)), k_max)


def test_calm_sea_is_flat_and_still():
    ocean = FFTOcean(OceanParams(wind_speed=0.0, resolution=32))
    q = query.query(ocean, [[1.0, 2.0], [-50.0, 7.0]], 10.0)
    np.testing.assert_array_equal(q.height, 0.0)
    np.testing.assert_array_equal(q.normal, [[0, 0, 1], [0, 0, 1]])
    np.testing.assert_array_equal(q.velocity, 0.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"tolerance": 0.0}, "tolerance"),
        ({"tolerance": math.nan}, "tolerance"),
        ({"max_iterations": 1}, "max_iterations"),
        ({"points_xy": [[1.0, math.inf]]}, "points_xy"),
        ({"points_xy": [1.0, 2.0, 3.0]}, "points_xy"),
        ({"t": math.nan}, "t"),
        ({"model": "sea"}, "model"),
    ],
)
def test_bad_arguments_are_refused(kwargs, name):
    args = {"model": WaveSet.seed_report(), "points_xy": [[0.0, 0.0]], "t": 0.0, **kwargs}
    with pytest.raises(ValueError, match=f"{name} "):
        query.query(**args)


def test_folded_sea_stays_finite_and_says_where_it_did_not_converge():
    # Choppiness 6 folds ~3 % of this tile: several rest points reach one world point there.
    ocean = FFTOcean(OceanParams.from_dict({**CHOPPY.to_dict(), "choppiness": 6.0}))
    q = query.query(ocean, np.random.default_rng(7).uniform(0, 200, (300, 2)), 2.0)
    for value in (q.height, q.normal, q.velocity, q.residual):
        assert np.all(np.isfinite(value))
    assert q.converged.mean() > 0.95
    assert np.all(q.residual[~q.converged] > query.DEFAULT_TOLERANCE)
    assert np.all(q.residual[q.converged] <= query.DEFAULT_TOLERANCE)


def test_adapters_are_built_once_per_model_and_bounded_in_memory():
    ocean = FFTOcean(OceanParams(resolution=32))
    assert query.as_surface(ocean) is query.as_surface(ocean)
    with pytest.raises(ValueError, match="^resolution = 32 needs .* lower resolution"):
        query.FFTSurface(ocean, memory_budget=2**16)
