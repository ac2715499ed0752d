"""The FFT ocean evaluated straight at a grid mesh's vertices (core.lattice), against the tile's
Fourier sum summed mode by mode at the same points (tests/fourier.py): exact to float32 rounding
for any vertex count, where sampling the tile bilinearly is off by percents of Hs."""

import math

import fourier
import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, GridSampler, foam, lattice, models, spectra

T = 37.25


def _sea(resolution, tile=200.0, chop=1.0, **kw):
    return fourier.jonswap_sea(resolution, tile, chop, seed=3, **kw)


def _hs(params):
    omega = np.linspace(0.02, 40.0, 200001)
    return spectra.significant_wave_height(spectra.frequency_spectrum(params, omega), omega)


def _errors(got, want):
    """(max |Δdisplacement| / Hs, max |Δnormal|, max |ΔJ|)."""
    d, n, j = want
    return (
        np.abs(got["displacement"] - d).max(),
        np.abs(got["normal"] - n).max(),
        np.abs(got["jacobian"] - j).max(),
    )


def test_the_reference_sums_the_tile_the_fft_makes():
    # At the tile's own nodes the FFT is exact: the two methods agree to float64 round-off.
    ocean = FFTOcean(_sea(32, tile=80.0))
    nodes = ocean.grid_points().reshape(-1, 2)
    grid = ocean.evaluate(T)
    d, n, j = fourier.fields(ocean, nodes, T)
    np.testing.assert_allclose(grid["displacement"].reshape(-1, 3), d, atol=1e-12)
    np.testing.assert_allclose(grid["normal"].reshape(-1, 3), n, atol=1e-12)
    np.testing.assert_allclose(grid["jacobian"].ravel(), j, atol=1e-12)


LATTICE_CASES = [
    (64, 200.0, 65, 64, 1),  # on the tile's nodes
    (62, 200.0, 64, 63, 1),  # 63 cells (3²·7), vertices half a node off the tile grid
    (48, 200.0, 50, 49, 1),  # 49 cells, 7²
    (36, 200.0, 38, 37, 1),  # a prime number of cells
    (32, 100.0, 33, 64, 1),  # half a tile, twice the tile's resolution
    (32, 400.0, 65, 32, 1),  # two tiles: every vertex row repeats one period on
    (32, 300.0, 65, 128, 3),  # 1.5 tiles, 64 cells: 3 tiles per lattice period
    (20, 150.0, 40, 52, 1),  # the operator test's mesh: FFT 50 → here 20, 3.85 m cells
]


@pytest.mark.parametrize(
    ("resolution", "size", "vertices", "lattice_points", "periods", "method"),
    # Matrix sums where the mesh spans a lattice period (core.matrix_sum), FFTs everywhere.
    [c + ("fft",) for c in LATTICE_CASES]
    + [c + ("matrix",) for c in LATTICE_CASES if c[2] >= c[3]],
)
def test_vertices_get_the_fourier_sum_exactly(
    resolution, size, vertices, lattice_points, periods, method
):
    p = _sea(resolution)
    ocean = FFTOcean(p)
    points = fourier.grid_points(size, vertices)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points), method=method)
    assert ev.lattice == (lattice_points,) * 2 and ev.periods == (periods,) * 2
    got = ev.evaluate(T, ("displacement", "normal", "jacobian"))
    assert all(v.dtype == np.float32 for v in got.values())
    want = fourier.fields(ocean, points, T)
    disp, normal, jac = _errors(got, want)
    hs = _hs(p)
    print(
        f"{vertices}² over {size} m, FFT {resolution}: disp {disp / hs:.1e} Hs, normal "
        f"{normal:.1e}, J {jac:.1e}"
    )
    assert disp < 2e-7 * hs  # float32 rounding of metre-sized values
    assert normal < 1e-6 and jac < 1e-6
    pos = ev.evaluate(T, ("displacement",), positions=True)["position"]
    np.testing.assert_allclose(pos[:, :2], points + want[0][:, :2], rtol=0, atol=3e-5)
    np.testing.assert_allclose(pos[:, 2], want[0][:, 2], rtol=0, atol=2e-7 * hs)


@pytest.mark.parametrize("chop", [0.0, 1.7])
def test_two_threads_and_no_choppiness_give_the_same_exact_sum(chop):
    # 130 vertices over 200 m: 129 cells (3·43) on a 128² tile, large enough for two threads.
    p = _sea(128, chop=chop)
    ocean = FFTOcean(p)
    points = fourier.grid_points(200.0, 130)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points), method="fft")
    assert ev._threaded
    got = ev.evaluate(T, ("displacement", "normal", "jacobian"))
    ev._threaded = False
    serial = ev.evaluate(T, ("displacement", "normal", "jacobian"), reuse=False)
    for name in got:
        np.testing.assert_array_equal(got[name], serial[name])
    pick = np.random.default_rng(0).choice(len(points), 600, replace=False)
    want = fourier.fields(ocean, points[pick], T)
    disp, normal, jac = _errors({k: v[pick] for k, v in got.items()}, want)
    assert disp < 2e-7 * _hs(p) and normal < 1e-6 and jac < 1e-6
    if not chop:
        assert np.all(got["displacement"][:, :2] == 0) and np.all(got["jacobian"] == 1)


def test_rectangular_grids_and_the_spectral_fields_alone():
    # 41 × 43 vertices, 2.5 m and 3 m apart, offset from the origin: lattices 32 (q = 1) and 80
    # (q = 3) per axis.
    ocean = FFTOcean(_sea(24, tile=80.0))
    xs, ys = 13.0 + 2.5 * np.arange(41), -7.0 + 3.0 * np.arange(43)
    x, y = np.meshgrid(xs, ys, indexing="ij")
    points = np.stack([x.ravel(), y.ravel()], axis=1)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points))
    assert ev.lattice == (32, 80) and ev.periods == (1, 3)
    want = fourier.fields(ocean, points, T)
    disp, normal, jac = _errors(ev.evaluate(T, ("displacement", "normal", "jacobian")), want)
    assert disp < 2e-7 * _hs(ocean.params) and normal < 1e-6 and jac < 1e-6
    f = ev.spectral_fields(T, ["h", "dx"])
    np.testing.assert_allclose(f["h"].ravel(), want[0][:, 2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(f["dx"].ravel(), want[0][:, 0], rtol=0, atol=1e-12)


def test_off_node_meshes_are_far_more_exact_than_sampling_the_tile():
    """256 vertices typed over a 200 m tile (FFT 250, the mesh's limit): the vertices sit half a
    cell off the tile's nodes. The tile sampled bilinearly (the previous per-frame path) against
    the vertices' exact Fourier sum, and the lattice against it."""
    detail = models.FFTModel.choose_detail(_sea(256), 200.0 / 255, 64)
    p = detail.params
    assert p.resolution == 250
    ocean = FFTOcean(p)
    points = fourier.grid_points(200.0, 256)
    pick = np.random.default_rng(1).choice(len(points), 1500, replace=False)
    want = fourier.fields(ocean, points[pick], T)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points))
    assert ev.lattice == (255, 255)
    exact = {k: v[pick] for k, v in ev.evaluate(T, ("displacement", "normal", "jacobian")).items()}
    tile = ocean.evaluate(T, dtype=np.float32)
    sampler = GridSampler(points[pick], p.tile_size, p.resolution)
    old = {name: sampler(value) for name, value in tile.items()}
    old["normal"] /= np.linalg.norm(old["normal"], axis=1, keepdims=True)
    hs = _hs(p)
    new_err, old_err = _errors(exact, want), _errors(old, want)
    tilt = [math.degrees(math.asin(min(e, 1.0))) for e in (new_err[1], old_err[1])]
    print(
        f"max |Δ displacement| / Hs: bilinear {old_err[0] / hs:.2e}, lattice {new_err[0] / hs:.2e};"
        f" normals: bilinear {tilt[1]:.2f}°, lattice {tilt[0]:.1e}°; J: bilinear "
        f"{old_err[2]:.2e}, lattice {new_err[2]:.1e}"
    )
    assert new_err[0] < 2e-7 * hs and new_err[1] < 1e-6 and new_err[2] < 1e-6
    assert old_err[0] > 1e-3 * hs and old_err[1] > 1e-2  # what the tile sampled gave instead


@pytest.mark.parametrize("method", ["fft", "matrix"])
def test_phases_are_wrapped_in_float64_at_a_million_seconds(method):
    t = 1e6
    p = _sea(48, chop=0.0)
    ocean = FFTOcean(p)
    points = fourier.grid_points(200.0, 50)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points), method=method)
    got = ev.evaluate(t, ("displacement",))["displacement"][:, 2]
    kx, ky, h0, h0m, omega = ocean.modes
    theta = np.remainder(omega.astype(np.longdouble) * np.longdouble(t), 2 * np.pi)
    rot = np.exp(-1j * theta.astype(np.float64))
    spec = h0 * rot + h0m * np.conj(rot)
    w = np.where(ky > 0, 2.0, 1.0) * spec
    e = np.exp(1j * (points[:, :1] * kx.ravel() + points[:, 1:] * ky.ravel()))
    want = (e @ w.ravel()).real
    assert np.abs(got - want).max() < 1e-5 * _hs(p)


def test_regular_grids_are_recognised_and_other_points_are_not():
    pts = fourier.grid_points(50.0, 7)
    g = lattice.regular_grid(pts)
    assert g.shape == (7, 7) and g.origin == (-25.0, -25.0)
    assert g.spacing == pytest.approx((50.0 / 6, 50.0 / 6))
    rect = np.stack(np.meshgrid(np.arange(4.0), 3.0 + 0.5 * np.arange(6), indexing="ij"), -1)
    assert lattice.regular_grid(rect.reshape(-1, 2)).shape == (4, 6)
    jittered = pts.copy()
    jittered[10, 1] += 1e-3
    assert lattice.regular_grid(jittered) is None
    assert lattice.regular_grid(pts[::-1]) is None  # decreasing
    assert lattice.regular_grid(np.random.default_rng(0).uniform(0, 9, (49, 2))) is None
    assert lattice.regular_grid(pts[:7]) is None  # one row


def test_lattice_sizes():
    assert lattice.lattice_size(200.0, 200.0 / 255, 256) == (255, 1)
    assert lattice.lattice_size(200.0, 300.0 / 64, 65) == (128, 3)
    assert lattice.lattice_size(200.0, 200.0 / math.pi, 100) is None  # no small period holds it
    assert lattice.lattice_size(200.0, 200.0 / 5000, 5001) is None  # over MAX_LATTICE


def test_a_tile_too_fine_for_the_mesh_is_refused_and_the_model_samples_it():
    # 41 vertices 10 m apart on a 200 m tile: a 20-point lattice holds only |m| < 10, the 32²
    # tile has |m| ≤ 15. (The add-on never builds this: the FFT is capped at what the mesh shows.)
    ocean = FFTOcean(_sea(32))
    points = fourier.grid_points(400.0, 41)
    with pytest.raises(ValueError, match="do not fit"):
        lattice.GridEvaluator(ocean, lattice.regular_grid(points))
    detail = models.Detail(ocean.params, 64, 20.0, 10.0, False)
    model = models.FFTModel(detail, 0.6)
    prepared = model.prepare(points)
    assert prepared.exact is None and prepared.sampler is not None
    out = model.evaluate(prepared, T, tile=False)
    assert out["position"].shape == (41 * 41, 3) and out["tile"] is None
    np.testing.assert_allclose(np.linalg.norm(out["normal"], axis=1), 1.0, atol=1e-5)


def test_a_tile_alone_is_the_fourier_sum_at_its_nodes_with_persistent_foam():
    """FFTModel.tile (what a bake of the tile stores, no mesh evaluated) against the mode-by-mode
    Fourier sum at the tile's nodes, and its persistent foam against foam's definition
    (core.foam): max over the lattice times t_k = (⌊t/Δ⌋ − k)·Δ within 3τ, and t itself, of
    c(J(t_k))·exp(−(t − t_k)/τ), with J from the same sum."""
    p = _sea(32, tile=80.0)
    model = models.FFTModel(models.Detail(p, 64, 3.0, 80.0 / 32, False), 0.6)
    threshold, tau = 0.9, 2.0
    tile = model.tile(T, model.tile_foam_history(threshold, tau), jacobian=True)
    assert sorted(tile) == ["displacement", "foam", "jacobian", "normal"]
    assert all(v.dtype == np.float32 and v.shape[:2] == (32, 32) for v in tile.values())
    nodes = model.ocean.grid_points().reshape(-1, 2)
    d, n, j = fourier.fields(model.ocean, nodes, T)
    errors = _errors({k: v.reshape(len(nodes), -1).squeeze() for k, v in tile.items()}, (d, n, j))
    assert errors[0] < 2e-7 * _hs(p) and errors[1] < 1e-6 and errors[2] < 1e-6

    def coverage(t):
        jt = j if t == T else fourier.fields(model.ocean, nodes, t)[2]
        return np.clip((threshold - jt) / foam.SOFTNESS, 0.0, 1.0)

    step = tau / 4
    last = math.floor(T / step)
    times = [T] + [(last - k) * step for k in range(math.ceil(3 * tau / step) + 1)]
    want = np.max([coverage(t) * math.exp(-(T - t) / tau) for t in times], axis=0)
    print(f"foam: max {want.max():.2f}, {np.mean(want > 0):.0%} of the nodes")
    assert want.max() > 0.2 and np.any(want == 0)  # foam on part of the tile only
    np.testing.assert_allclose(tile["foam"].ravel(), want, rtol=0, atol=1e-5)
    assert "foam" not in model.tile(T)  # no history, no foam


def test_the_model_writes_positions_foam_and_the_tile_of_a_mesh():
    """What the updater gets: rest point + exact displacement, J at the vertices for the foam,
    and the tile's node grid taken from the vertices where they include the nodes."""
    p = _sea(64, tile=100.0)
    model = models.FFTModel(models.Detail(p, 64, 3.0, 100.0 / 128, False), 0.6)
    points = fourier.grid_points(100.0, 129)  # twice the tile's resolution: nodes every 2nd
    prepared = model.prepare(points)
    assert prepared.exact.lattice == (128, 128)
    history = model.foam_history(prepared, 0.95, 0.0)
    out = model.evaluate(prepared, T, history, jacobian=True, tile=True)
    d, n, j = fourier.fields(model.ocean, points, T)
    np.testing.assert_allclose(out["position"], np.c_[points, np.zeros(len(points))] + d, atol=3e-5)
    np.testing.assert_allclose(out["jacobian"], j, atol=1e-6)
    want_foam = np.clip((0.95 - j) / 0.3, 0.0, 1.0)
    np.testing.assert_allclose(out["foam"], want_foam, atol=1e-5)
    tile = out["tile"]
    grid = model.ocean.evaluate(T, dtype=np.float32)
    for name in ("displacement", "normal", "jacobian"):
        assert tile[name].shape[:2] == (64, 64)
        np.testing.assert_allclose(tile[name], grid[name], atol=2e-5)
    np.testing.assert_allclose(
        tile["foam"], np.clip((0.95 - grid["jacobian"]) / 0.3, 0, 1), atol=1e-4
    )
    # A persistent history evaluates J alone at past times in between: the tile still gets the
    # displacement of this frame.
    persistent = model.foam_history(prepared, 0.95, 2.0)
    out = model.evaluate(prepared, T, persistent, tile=True)
    np.testing.assert_allclose(out["tile"]["displacement"], grid["displacement"], atol=2e-5)
    assert np.all(out["foam"] >= want_foam - 1e-6)
    # The frame handler's buffers are reused from frame to frame (reuse=True); by default every
    # call's arrays are the caller's to keep; J for the foam history comes fresh each time.
    first = model.evaluate(prepared, T, tile=False, reuse=True)
    again = model.evaluate(prepared, T + 1.0, tile=False, reuse=True)
    assert np.shares_memory(again["position"], first["position"])
    kept = model.evaluate(prepared, T + 2.0, tile=False)
    assert not np.shares_memory(kept["position"], again["position"])
    assert not np.shares_memory(prepared.jacobian(T), prepared.jacobian(T))
