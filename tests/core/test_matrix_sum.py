"""The lattice's sums by matrix products (core.matrix_sum) against the tile's Fourier sum summed
mode by mode (tests/fourier.py) in float64, against the FFT method on the same mesh, and the
cost model and memory estimate that choose between them."""

import fourier
import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, lattice, matrix_sum

T = 412.75


def _sea(resolution, tile=200.0, chop=1.0):
    return fourier.jonswap_sea(resolution, tile, chop, seed=5)


def _grid(xs, ys):
    x, y = np.meshgrid(xs, ys, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


CASES = {
    # name: (tile resolution, tile size, chop, vertex x coordinates, vertex y coordinates)
    "on the nodes, 64": (64, 200.0, 1.0, *(np.linspace(-100.0, 100.0, 65),) * 2),
    "prime 37": (36, 200.0, 0.7, *(np.linspace(-100.0, 100.0, 38),) * 2),
    "prime 199, the typed 200": (192, 200.0, 1.0, *(np.linspace(-100.0, 100.0, 200),) * 2),
    # 2.5 m and 3 m apart, off the origin: lattices 32 (q = 1) and 80 (q = 3), two x periods.
    "rectangular, q = 3": (24, 80.0, 1.3, 13.0 + 2.5 * np.arange(70), -7.0 + 3.0 * np.arange(81)),
    "no choppiness": (48, 200.0, 0.0, *(np.linspace(-100.0, 100.0, 50),) * 2),
}


@pytest.mark.parametrize("case", CASES)
def test_matrix_sums_are_the_fourier_sum_in_float64(case):
    resolution, tile, chop, xs, ys = CASES[case]
    ocean = FFTOcean(_sea(resolution, tile, chop))
    points = _grid(xs, ys)
    ev = lattice.GridEvaluator(ocean, lattice.regular_grid(points), method="matrix")
    names = ["h", "h_x", "h_y"] + (["dx", "dy", "dx_x", "dy_y", "dx_y"] if chop else [])
    got = ev.spectral_fields(T, names)
    pick = np.random.default_rng(2).choice(len(points), 700, replace=False)
    want = fourier.sums(ocean, points[pick], T)
    for name in names:
        scale = chop if name in ("dx", "dy") else 1.0  # spectral_fields scales D by λ
        w = scale * want[name]
        err = np.abs(got[name].ravel()[pick] - w).max() / np.abs(w).max()
        assert err < 1e-9, (name, err)


def test_the_two_methods_give_the_same_mesh():
    """199² cells (a prime lattice) by FFT and by matrix sums: every output the frame handler
    writes, and the Jacobian alone (the foam's), agree to float32 rounding."""
    ocean = FFTOcean(_sea(192))
    grid = lattice.regular_grid(fourier.grid_points(200.0, 200))
    by = {m: lattice.GridEvaluator(ocean, grid, method=m) for m in ("fft", "matrix")}
    fields = ("displacement", "normal", "jacobian")
    out = {m: ev.evaluate(T, fields, positions=True, reuse=False) for m, ev in by.items()}
    hs = 4.0 * np.std(out["fft"]["position"][:, 2])
    assert np.abs(out["matrix"]["position"] - out["fft"]["position"]).max() < 4e-5  # 100 m
    assert np.abs(out["matrix"]["normal"] - out["fft"]["normal"]).max() < 1e-6
    assert np.abs(out["matrix"]["jacobian"] - out["fft"]["jacobian"]).max() < 1e-6
    disp = {m: ev.last_displacement() for m, ev in by.items()}
    assert np.abs(disp["matrix"] - disp["fft"]).max() < 2e-7 * hs
    jac = {m: ev.evaluate(T + 1.0, ("jacobian",))["jacobian"] for m, ev in by.items()}
    assert np.abs(jac["matrix"] - jac["fft"]).max() < 1e-6


def test_pocketfft_cost_guess():
    # Smooth sizes: n·Σ prime factors (× 1.1 above 5); 199 is prime, so Bluestein on 2·199 − 1
    # padded to 400 = 2⁴·5², at 3× that guess; 255 = 3·5·17 has 17 > √255 but stays direct.
    assert lattice.fft_units(256) == 256 * 16
    assert lattice.fft_units(200) == 200 * (2 + 2 + 2 + 5 + 5)
    assert lattice.fft_units(199) == pytest.approx(3 * 400 * (4 * 2 + 5 + 5))
    assert lattice.fft_units(255) == pytest.approx(255 * (3 + 5 + 1.1 * 17))
    assert lattice.fft_units(47) == pytest.approx(47 * 1.1 * 47)  # below 50: always direct


@pytest.mark.parametrize(
    ("vertices", "resolution", "method"),
    [(200, 192, "matrix"), (150, 144, "matrix"), (257, 256, "fft"), (513, 512, "fft")],
)
def test_the_cheaper_method_is_chosen(vertices, resolution, method):
    ocean = FFTOcean(_sea(resolution))
    grid = lattice.regular_grid(fourier.grid_points(200.0, vertices))
    assert lattice.GridEvaluator(ocean, grid).method == method


def test_matrix_memory_is_estimated_and_budgeted():
    ocean = FFTOcean(_sea(192))
    grid = lattice.regular_grid(fourier.grid_points(200.0, 200))
    names = list(matrix_sum.TERMS)
    shape = matrix_sum.modes_shape(ocean)
    assert shape == (95, 96)  # |mx| ≤ N/2 − 1, 0 ≤ my ≤ N/2 − 1
    sums = matrix_sum.MatrixSum(ocean, (199, 199), (1, 1), grid.origin, 1.0)
    sums.write(T, names, np.empty((len(names), 199, 199)))

    def held(x):
        if isinstance(x, np.ndarray):
            return x.nbytes if x.base is None else 0
        if isinstance(x, dict):
            return sum(held(v) for v in x.values())
        if isinstance(x, list | tuple):
            return sum(held(v) for v in x)
        return 0

    actual = held(vars(sums))
    estimate = matrix_sum.memory((199, 199), shape, names)
    assert actual <= estimate < 1.5 * actual
    fft = lattice.GridEvaluator(ocean, grid, method="fft")
    fft_need = 199 * 199 * (lattice.BYTES_PER_POINT + 16 * 4)
    matrix_need = estimate + 2 * 4 * len(names) * 199 * 199  # and two float32 field buffers
    # A budget the FFT's tables fit and the matrices do not: the FFT it is.
    assert matrix_need > fft_need
    assert lattice.GridEvaluator(ocean, grid, memory_budget=fft_need).method == "fft"
    with pytest.raises(ValueError, match="over the budget"):
        lattice.GridEvaluator(ocean, grid, memory_budget=fft_need // 2)
    with pytest.raises(ValueError, match="not one of fft for this grid"):
        small = lattice.regular_grid(fourier.grid_points(150.0, 100))  # under one period of 132
        lattice.GridEvaluator(ocean, small, method="matrix")
    assert fft.method == "fft"


def test_the_products_run_on_one_blas_thread_and_restore_the_count():
    """Threaded OpenBLAS stalls next to other busy threads (core/blas.py): the sums run on one
    thread, and BLAS has as many as before afterwards. Without a controllable BLAS the cost
    model keeps to FFTs."""
    from ocean_gerstner.core import blas

    ocean = FFTOcean(_sea(192))
    grid = lattice.regular_grid(fourier.grid_points(200.0, 200))  # prime 199: matrix sums
    if not blas.controllable():
        assert lattice.GridEvaluator(ocean, grid).method == "fft"
        return
    get, _ = blas._openblas()
    before = get()
    with blas.one_thread():
        inside = get()
    assert inside == 1 and get() == before
    ev = lattice.GridEvaluator(ocean, grid)
    assert ev.method == "matrix"
    ev.spectral_fields(T, ["h", "h_x"])
    assert get() == before
