"""An FFT ocean evaluated straight at the vertices of a regular grid mesh: the tile's Fourier sum
at each vertex, exactly (float64 round-off), with no interpolation between tile nodes.

On an axis with vertex spacing s over a tile of side L, L/s = p/q in lowest terms puts the vertices
on a p-point lattice of period q·L: vertex i is lattice point i mod p, and the tile's mode m (wave
number 2πm/L) is the lattice's frequency m·q. One p-point inverse FFT per axis of the tile's modes,
placed at those frequencies and shifted to the grid's first vertex (a factor e^{ik·x0} folded into
the per-mesh tables), gives every vertex's value at once. For vertices on the tile's nodes (p = N,
q = 1) that is the tile itself; for any other vertex count, the band-limited surface the tile's
modes describe, where a bilinear blend of nodes would flatten crests and bend normals.

Per frame it costs what the tile costs at FFT size p instead of N: the spectrum h̃(k, t) once, then
⌈F/2⌉ complex transforms of p × p for F real fields (two real fields per complex transform), split
over two threads on large grids, and the positions, Jacobian and normals assembled in float32
straight into the mesh's vertex order (no gather). Sizes with only small prime factors are
fastest; pocketfft transforms any size, a prime one (Bluestein) about four times slower per point.
There, and on small lattices, the same sums by matrix products (core.matrix_sum) cost less: a
cost model (transform_costs) picks the method per mesh. The outputs are written into buffers
the evaluator keeps and reuses.

Only the way the sums are evaluated differs from FFTOcean: its modes, phases wrapped in float64,
the same float32 arithmetic for the Jacobian and normals. On the tile's nodes the mesh data are
the same to the byte as FFTOcean's grid (tests/blender/test_checksums.py).
"""

import dataclasses
import fractions
import math

import numpy as np

from . import blas, checks, matrix_sum, phase
from .fft_ocean import _executor, threaded, unit_vectors

FIELDS = ("displacement", "normal", "jacobian")
MAX_LATTICE = 4096  # points per axis
MAX_PERIODS = 64  # q: tiles per lattice period
BLOCK_VERTICES = 1 << 15  # vertex rows are finished in blocks of at least this many vertices
BYTES_PER_POINT = 6 * 16 + 16 + 8 + 16 + 2 * 4 * 16  # tables, spectrum, transforms in flight

# Real fields Σ m(k)·h̃(k, t)·e^{ik·x}, two per complex transform (real and imaginary part). The
# order makes the fields each output needs a prefix where it can: the Jacobian (foam) takes the
# first two transforms, displacement and normals all four.
_PAIRS_CHOPPY = (("dx_x", "dy_y"), ("dx_y", "h"), ("h_x", "h_y"), ("dx", "dy"))
_PAIRS_FLAT = (("h_x", "h_y"), ("h", None))


@dataclasses.dataclass(frozen=True)
class Grid:
    """Vertices [i, j] (index i·ny + j) at (x0 + i·sx, y0 + j·sy); `axes`, if given, holds the
    vertices' own coordinates along x and along y (what positions are offset from)."""

    origin: tuple
    spacing: tuple
    shape: tuple
    axes: tuple = dataclasses.field(default=None, compare=False, repr=False)

    @property
    def count(self):
        return self.shape[0] * self.shape[1]


def regular_grid(points_xy, rtol=1e-9):
    """The Grid the (M, 2) points form in row-major order (x along rows, y along columns, both
    increasing, each axis at least 2 points), or None if they form none."""
    pts = checks.points(points_xy)
    m = len(pts)
    if m < 4:
        return None
    tol = rtol * max(float(np.abs(pts).max()), 1e-300)
    x, y = pts[:, 0], pts[:, 1]
    change = np.flatnonzero(np.abs(x - x[0]) > tol)
    ny = int(change[0]) if change.size else m
    if ny < 2 or m % ny or m // ny < 2:
        return None
    nx = m // ny
    xs, ys = x[::ny].copy(), y[:ny].copy()
    sx, sy = (xs[-1] - xs[0]) / (nx - 1), (ys[-1] - ys[0]) / (ny - 1)
    if not (sx > 0 and sy > 0):
        return None
    tol = rtol * max(float(np.abs(pts).max()), sx * (nx - 1), sy * (ny - 1))
    ax = xs[0] + sx * np.arange(nx)
    ay = ys[0] + sy * np.arange(ny)
    if np.abs(x.reshape(nx, ny) - ax[:, None]).max() > tol:
        return None
    if np.abs(y.reshape(nx, ny) - ay[None, :]).max() > tol:
        return None
    return Grid((float(xs[0]), float(ys[0])), (float(sx), float(sy)), (nx, ny), (xs, ys))


def lattice_size(tile_size, spacing, count, max_points=MAX_LATTICE):
    """(p, q) with tile_size/spacing = p/q in lowest terms (to within 1e-9 of a spacing over the
    `count` vertices of the axis), q ≤ MAX_PERIODS and p ≤ max_points; None if there is none."""
    ratio = tile_size / spacing
    f = fractions.Fraction(ratio).limit_denominator(MAX_PERIODS)
    p, q = f.numerator, f.denominator
    if p < 1 or p > max_points:
        return None
    if abs(q * tile_size / p / spacing - 1.0) * max(count - 1, 1) > 1e-9:
        return None
    return p, q


class GridEvaluator:
    """An FFTOcean's fields at the vertices of a regular Grid (see the module docstring); raises
    ValueError when no lattice of at most MAX_LATTICE points per axis holds the grid with every
    mode of the tile at its own lattice frequency (then sample the tile instead)."""

    def __init__(self, ocean, grid, memory_budget=None, method=None):
        """`method`: "fft" or "matrix" (core.matrix_sum) for the lattice sums; None picks the
        cheaper by the cost model (transform_costs) among those within the memory budget."""
        self.grid = grid
        self.tile_size = ocean.tile_size
        nx, ny = grid.shape
        n_tile = ocean.resolution
        limit = [min(MAX_LATTICE, max(2 * (c - 1), 2 * n_tile, 64)) for c in (nx, ny)]
        axes = [
            lattice_size(ocean.tile_size, s, c, lim)
            for s, c, lim in zip(grid.spacing, grid.shape, limit, strict=True)
        ]
        if None in axes:
            raise ValueError(
                f"no lattice of at most {MAX_LATTICE} points holds vertex spacings {grid.spacing} "
                f"on a {ocean.tile_size} m tile"
            )
        (px, qx), (py, qy) = axes
        self.lattice = (px, py)
        self.periods = (qx, qy)
        chop = float(ocean.params.choppiness)
        self.choppiness = chop
        self._pairs = _PAIRS_CHOPPY if chop else _PAIRS_FLAT
        budget = memory_budget if memory_budget is not None else 4 * 2**30
        names = [n for pair in self._pairs for n in pair if n is not None]
        modes_shape = matrix_sum.modes_shape(ocean)
        costs = transform_costs(self.lattice, grid.shape, modes_shape, names)
        if method is None and not blas.controllable():  # threaded BLAS stalls (core/blas.py)
            costs.pop("matrix", None)
        need = {
            "fft": px * py * (BYTES_PER_POINT + 16 * len(self._pairs)),
            "matrix": matrix_sum.memory(self.lattice, modes_shape, names)
            + 8 * len(names) * px * py,  # its float32 fields, for evaluate() and spectral_fields()
        }
        if method is not None and method not in costs:
            raise ValueError(
                f"method = {method!r} is not one of {', '.join(costs)} for this grid (matrix "
                f"sums need one whole lattice period of vertices on each axis)"
            )
        fits = [m for m in costs if need[m] <= budget and m == (method or m)]
        if not fits:
            m = method or min(need, key=need.get)
            raise ValueError(
                f"a {px}×{py} lattice needs about {need[m] / 2**30:.2f} GiB, over the budget"
            )
        self.method = min(fits, key=costs.get)
        self._matrix = None
        if self.method == "matrix":
            self._matrix = matrix_sum.MatrixSum(
                ocean, self.lattice, self.periods, grid.origin, chop
            )
        else:
            self._build_tables(ocean, grid, chop)
        # Matrix sums stay on one thread: a split assembly measured no faster.
        self._threaded = threaded(px * py) and len(self._pairs) > 1 and self.method == "fft"
        axes = grid.axes or tuple(
            o + s * np.arange(c)
            for o, s, c in zip(grid.origin, grid.spacing, grid.shape, strict=True)
        )
        self._rest = tuple(np.asarray(a, np.float32) for a in axes)
        self._buffers = {}
        self._last = None  # the spectral fields' views of the last evaluate() with a displacement
        self._plans = {}  # (fields, positions) -> what evaluate() needs for them

    # --- per-mesh tables ------------------------------------------------------------------------

    def _build_tables(self, ocean, grid, chop):
        px, py = self.lattice
        qx, qy = self.periods
        mx, my, a, b, om = matrix_sum.live_modes(ocean)
        dk = 2.0 * math.pi / ocean.tile_size
        # Each half-spectrum mode (my ≥ 0) at its lattice frequency, and for my > 0 its mirror −k
        # with the conjugate coefficients: the full spectrum of a real field, laid out [ky, kx].
        mirror = my > 0
        mxa, mya = np.concatenate([mx, -mx[mirror]]), np.concatenate([my, -my[mirror]])
        bx, by = _bins(mxa, qx, px), _bins(mya, qy, py)
        flat = by * px + bx
        if np.bincount(flat, minlength=px * py).max() > 1:
            raise ValueError(
                f"the tile's modes do not fit a {px}×{py} lattice at distinct frequencies"
            )
        # Per frame only the rows ky ≤ py/2 are computed; the rest are their conjugate mirrors
        # (every real field's lattice spectrum is Hermitian: Z[−b] = conj Z[b]).
        half = py // 2 + 1
        self._half = half
        upper = np.flatnonzero(by < half)
        index = flat[upper]
        for name, coef in (("_a", a), ("_b", b)):
            table = np.zeros((half, px), np.complex128)
            table.reshape(-1)[index] = np.concatenate([coef, np.conj(coef[mirror])])[upper]
            setattr(self, name, table)
        # ω depends on |k| alone: cos/sin of the distinct values only, gathered per bin.
        self._omega_unique, inverse = np.unique(
            np.concatenate([om, om[mirror]])[upper], return_inverse=True
        )
        self._omega_index = np.zeros((half, px), np.intp)
        self._omega_index.reshape(-1)[index] = inverse.ravel()
        # A lattice frequency holds one wave number per axis: the multipliers are functions of
        # (kx of the column, ky of the row), built by broadcasting, each real or imaginary.
        kx_bin, ky_bin = np.zeros(px), np.zeros(py)
        kx_bin[bx], ky_bin[by] = mxa * dk, mya * dk
        kxl, kyl = kx_bin[None, :], ky_bin[:, None]
        k = np.hypot(kxl, kyl)
        inv_k = np.divide(1.0, k, out=k, where=k > 0)
        inv_k[0, 0] = 0.0  # no mode at k = 0
        real, imag = "re", "im"
        multipliers = {  # name: (i or 1, real factors to multiply)
            "h": (real, ()),
            "dx": (imag, (inv_k, chop * kxl)),
            "dy": (imag, (inv_k, chop * kyl)),
            "h_x": (imag, (kxl,)),
            "h_y": (imag, (kyl,)),
            # λ stays out of the derivatives: the Jacobian takes it in float32, as FFTOcean does.
            "dx_x": (real, (inv_k, -(kxl * kxl))),
            "dy_y": (real, (inv_k, -(kyl * kyl))),
            "dx_y": (real, (inv_k, -(kxl * kyl))),
        }
        stack = np.zeros((len(self._pairs), py, px), np.complex128)
        for i, pair in enumerate(self._pairs):
            for part, name in enumerate(pair):
                if name is None:
                    continue
                kind, factors = multipliers[name]
                # m_re + i·m_im with m = 1·r or i·r: r goes to the real part (1 in the real
                # slot, i in the imaginary slot negated) or to the imaginary part.
                to_real = (kind == real) == (part == 0)
                dst = stack[i].real if to_real else stack[i].imag
                sign = -1.0 if (kind == imag and part == 1) else 1.0
                value = sign
                for f in factors:
                    value = value * f
                dst += value
            # The grid's first vertex is lattice point 0: shift by e^{ik·x0} (x0 reduced mod L).
            x0, y0 = (float(np.remainder(o, ocean.tile_size)) for o in grid.origin)
            stack[i] *= np.exp(1j * ky_bin * y0)[:, None]
            stack[i] *= np.exp(1j * kx_bin * x0)[None, :]
        self._stack = stack
        self._where = {}
        for i, pair in enumerate(self._pairs):
            for part, name in enumerate(pair):
                if name is not None:
                    self._where[name] = (i, part)

    # --- per frame -------------------------------------------------------------------------------

    def spectrum(self, t, out=None):
        """h̃(k, t) at the lattice frequencies, (py, px) [ky, kx]; phases wrapped in float64."""
        px, py = self.lattice
        h = self._half
        theta = phase.wrapped(self._omega_unique * t)
        trig = np.cos(theta), np.sin(theta)
        if out is None:
            out = np.empty((py, px), np.complex128)
            work = np.empty((h, px)), np.empty((h, px), np.complex128)
        else:
            work = self._work("gathered", (h, px)), self._work("term", (h, px), True)
        self._spectrum_rows(trig, (0, h), out, work)
        return out

    def _spectrum_rows(self, trig, rows, out, work):
        """Rows lo..hi−1 of the half spectrum ky ≤ py/2 into `out`, and their mirror rows: row
        py − r (r = 1 … py − h) holds conj(row r) with kx reversed modulo px."""
        lo, hi = rows
        py = self.lattice[1]
        gathered, term = work[0][lo:hi], work[1][lo:hi]
        index = self._omega_index[lo:hi]
        s = np.multiply(self._a[lo:hi], np.take(trig[0], index, out=gathered), out=out[lo:hi])
        s += np.multiply(self._b[lo:hi], np.take(trig[1], index, out=gathered), out=term)
        a, b = max(lo, 1), min(hi, py - self._half + 1)
        if a < b:
            src = out[a:b][::-1]
            dst = out[py - b + 1 : py - a + 1]
            np.conjugate(src[:, :1], out=dst[:, :1])
            np.conjugate(src[:, :0:-1], out=dst[:, 1:])

    def _work(self, name, shape, complex_=False):
        """A float64 (or complex128) work array kept between frames."""
        buf = self._buffers.get(name)
        if buf is None:
            buf = self._buffers[name] = np.empty(shape, np.complex128 if complex_ else np.float64)
        return buf

    def _x_pass(self, spectrum, chunk):
        """The chunk's pairs transformed along kx: (len(chunk), py, px) [ky, x]."""
        lo, hi = chunk[0], chunk[-1] + 1
        m = self._stack[lo:hi] if hi - lo == len(chunk) else self._stack[chunk]
        # A kept buffer: a fresh 4 MB product per frame next to the transform's own output makes
        # the allocator hand pages back and fault them in again (about 1 ms at 256²).
        key = ("product", tuple(chunk))
        z = self._buffers.get(key)
        if z is None:
            z = self._buffers[key] = np.empty(m.shape, np.complex128)
        np.multiply(m, spectrum, out=z)
        return np.fft.ifft(z, axis=-1, norm="forward")

    def _y_pass(self, partial, rows, out):
        """Finish the transform along ky of `partial` (its _x_pass) for lattice rows `rows` (x) and
        write them, cast to out's type, into `out` (P, nx, ny) at every vertex row on those
        lattice rows (and every vertex column, repeating the lattice's)."""
        px, py = self.lattice
        nx, ny = out.shape[1:]
        ry = min(ny, py)
        # numpy transposes into a C-ordered buffer for this pass: its result, transposed, is
        # C-ordered [x, y].
        z = np.fft.ifft(partial[:, :, rows], axis=-2, norm="forward").transpose(0, 2, 1)
        for lo, hi in _row_runs(rows, px, nx):
            out[:, lo:hi, :ry] = z[:, : hi - lo, :ry]
            for c in range(ry, ny, ry):
                c_hi = min(c + ry, ny)
                out[:, lo:hi, c:c_hi] = out[:, lo:hi, : c_hi - c]

    def _fields_buffer(self, names, dtype, reuse):
        """(work, {name: (nx, ny) view}, buffer) for `names` in float `dtype`. FFT: the pair
        indices and a (P, nx, ny) complex buffer, a pair's fields its real and imaginary parts;
        matrix sums: the names in buffer order and a (F, nx, ny) real buffer."""
        if self._matrix is not None:
            names = [n for n in matrix_sum.TERMS if n in names]  # a fixed order: one buffer
            key = ("fields", tuple(names), dtype)
            buf = self._buffers.get(key) if reuse else None
            if buf is None:
                buf = np.empty((len(names),) + self.grid.shape, dtype)
            views = dict(zip(names, buf, strict=True))
            work = tuple(names)
        else:
            ctype = np.complex64 if np.dtype(dtype) == np.float32 else np.complex128
            work = sorted({self._where[n][0] for n in names})
            slots = {p: i for i, p in enumerate(work)}
            key = ("fields", tuple(work), ctype)
            buf = self._buffers.get(key) if reuse else None
            if buf is None:
                buf = np.empty((len(work),) + self.grid.shape, ctype)
            views = {}
            for n in names:
                i, part = self._where[n]
                views[n] = buf[slots[i]].imag if part else buf[slots[i]].real
        if reuse:
            self._buffers[key] = buf
        return work, views, buf

    def _run(self, t, pairs, buf, finish=None):
        """Transform `pairs` (_fields_buffer's work) into `buf` at the grid's vertices, then call
        `finish(rows)` on blocks of vertex rows. FFT with two threads: each transforms half the
        pairs; matrix sums: one BLAS thread (core/blas.py). Then with two threads each finishes
        half the rows."""
        if not pairs:
            return
        nx, ny = self.grid.shape
        f_step = max(1, BLOCK_VERTICES // ny)

        def finish_rows(lo, hi):
            for r in range(lo, hi, f_step):
                finish(slice(r, min(r + f_step, hi)))

        if self._matrix is not None:
            self._matrix.write(t, pairs, buf)
            _repeat_periods(buf, self.lattice)
        else:
            self._fft(t, pairs, buf)
        if finish is None:
            return
        if not (self._threaded and len(buf) > 1):
            finish_rows(0, nx)
            return
        split = (nx + 1) // 2
        for _ in _executor().map(finish_rows, (0, split), (split, nx)):
            pass

    def _fft(self, t, pairs, buf):
        """The FFT sums of `pairs` into `buf`; with two threads each transforms half the pairs."""
        spectrum = self.spectrum(t, self._work("spectrum", self.lattice[::-1], True))
        nx, ny = self.grid.shape
        rx = min(nx, self.lattice[0])
        # The ky passes go by blocks of about 1 MB of transforms: no transient is then large
        # enough to make the allocator hand its pages back and fault them in again every frame.
        # finish() goes by blocks of about 32k vertices: in cache, and few calls.
        y_step = max(8, (1 << 20) // (16 * len(pairs) * self.lattice[1]))

        def transform(chunk, out):
            partial = self._x_pass(spectrum, chunk)
            for lo in range(0, rx, y_step):
                self._y_pass(partial, slice(lo, min(lo + y_step, rx)), out)

        if not (self._threaded and len(pairs) > 1):
            transform(pairs, buf)
            return
        # Both halves run on the pool's two threads, the caller waits: large transients (the
        # transforms' outputs) allocated on Blender's main thread are paged in anew each frame.
        half = (len(pairs) + 1) // 2
        for _ in _executor().map(transform, (pairs[:half], pairs[half:]), (buf[:half], buf[half:])):
            pass

    def spectral_fields(self, t, names, dtype=np.float64):
        """{name: (nx, ny) real field at the grid's vertices} for the named spectral fields ("h",
        "dx", "dy", "h_x", "h_y", "dx_x", "dy_y", "dx_y" as in FFTOcean, the D terms here scaled
        by λ), fresh arrays."""
        sums, views, buf = self._fields_buffer(list(names), dtype, reuse=False)
        self._run(checks.time(t), sums, buf)
        return {n: v.copy() for n, v in views.items()}

    def _buffer(self, name, shape, reuse=True):
        if not reuse:
            return np.empty(shape, np.float32)
        buf = self._buffers.get(name)
        if buf is None:
            buf = self._buffers[name] = np.empty(shape, np.float32)
        return buf

    def _plan(self, fields, positions, reuse):
        """What evaluate() needs for these outputs, kept between frames when reuse is on: the
        spectral fields, their buffer and views, the output arrays and the block assembler."""
        key = (fields, positions)
        plan = self._plans.get(key) if reuse else None
        if plan is not None:
            return plan
        chop = self.choppiness
        want = {f: f in fields for f in FIELDS}
        names = []
        if want["displacement"]:
            names += ["h", "dx", "dy"] if chop else ["h"]
        if want["normal"]:
            names += ["h_x", "h_y"]
        if chop and (want["normal"] or want["jacobian"]):
            names += ["dx_x", "dy_y", "dx_y"]
        nx, ny = self.grid.shape
        disp_key = "position" if positions else "displacement"
        out = {}
        if want["displacement"]:
            out[disp_key] = self._buffer(disp_key, (nx, ny, 3), reuse)
        if want["normal"]:
            out["normal"] = self._buffer("normal", (nx, ny, 3), reuse)
        if want["jacobian"] or want["normal"]:
            # The Jacobian is the normal's z component before normalisation: one buffer.
            out["jacobian"] = self._buffer("jacobian", (nx, ny), reuse or not want["jacobian"])
        work = [self._buffer(f"work{i}", (nx, ny)) for i in range(5)]
        sums, views, buf = self._fields_buffer(names, np.float32, reuse=True)
        rest_x, rest_y = self._rest[0][:, None], self._rest[1][None, :]

        whole = (views, out, work, chop, rest_x, rest_y, positions)

        def finish(rows):
            if rows.start == 0 and rows.stop == nx:  # one block: no slicing
                _assemble(*whole)
                return
            _assemble(
                {n: v[rows] for n, v in views.items()},
                {k: v[rows] for k, v in out.items()},
                [w[rows] for w in work],
                chop,
                rest_x[rows],
                rest_y,
                positions,
            )

        result = {
            name: value.reshape((nx * ny,) + value.shape[2:])
            for name, value in out.items()
            if name != "jacobian" or want["jacobian"]
        }
        plan = (sums, views, buf, finish, result, want["displacement"])
        if reuse:
            self._plans[key] = plan
        return plan

    def evaluate(self, t, fields=("displacement", "normal"), positions=False, reuse=True):
        """float32 fields at the grid's vertices (vertex order) at time t: "displacement" (M, 3)
        metres ("position", the rest point plus displacement, instead with positions=True),
        "normal" (M, 3) unit normals of the displaced surface, "jacobian" (M,). With reuse=True
        the arrays are the evaluator's own buffers, overwritten by the next call."""
        sums, views, buf, finish, result, displaced = self._plan(
            checks.fields(fields, FIELDS), bool(positions), reuse
        )
        self._run(checks.time(t), sums, buf, finish)
        if displaced:
            self._last = views
        return dict(result)

    def last_displacement(self):
        """The displacement (M, 3) float32 of the last evaluate() that computed one (positions or
        not): a fresh array, without the rest points' float32 round trip."""
        nx, ny = self.grid.shape
        disp = np.empty((nx, ny, 3), np.float32)
        _displacement(self._last, disp, self.choppiness, False, None, None)
        return disp.reshape(nx * ny, 3)

    def tile_order(self, mesh_array, resolution):
        """A vertex-order (M, ...) array as the tile's resolution × resolution node grid ([a, b]
        at (a, b)·L/resolution), or None unless every such node is a vertex of the grid's first
        lattice period (the grid covers a whole tile and its vertices include the nodes)."""
        nx, ny = self.grid.shape
        if self.periods != (1, 1):
            return None
        index = []
        for origin, spacing, p, n in zip(
            self.grid.origin, self.grid.spacing, self.lattice, self.grid.shape, strict=True
        ):
            o = origin / spacing
            if p % resolution or n < p or abs(o - round(o)) > 1e-6:
                return None
            index.append((np.arange(resolution) * (p // resolution) - round(o)) % p)
        a = mesh_array.reshape((nx, ny) + mesh_array.shape[1:])
        return a[index[0]][:, index[1]]


def _bins(m, q, p):
    """Lattice frequencies (m·q) mod p of integer wave numbers m."""
    b = m * q
    if b.size and -p <= b.min() and b.max() < p:
        np.add(b, p, out=b, where=b < 0)
        return b
    return np.remainder(b, p)


# The cost model's seconds per unit, fitted to both methods' sums timed side by side on this
# project's 2-core machine (lattices 32 … 512, 19 sizes, medians of 3 runs; it picks the faster
# except at two near-ties, 63 and 299, within 20 %): a float64 multiply–add in BLAS's products
# (measured alone: 51–84 ps), a unit of pocketfft's cost guess, a lattice point per field of
# each method's memory-bound passes, and the matrix sums' fixed per-frame cost (Python calls).
MATRIX_SECONDS = 6.0e-11
FFT_SECONDS = 6.6e-10
PASS_SECONDS = {"fft": 6.9e-9, "matrix": 6.3e-9}
MATRIX_FRAME_SECONDS = 1.0e-4


def fft_units(n):
    """pocketfft's cost guess for a complex transform of length n: Σ of its prime factors
    (× 1.1 above 5) times n, or where that is more and n has a prime factor above √n, a
    Bluestein transform: 3× the guess at the smallest 2·3·5·7·11-smooth length ≥ 2n − 1
    (pocketfft's own choice of plan)."""

    def guess(m):
        total, rest, f = 0.0, m, 2
        while f * f <= rest:
            while rest % f == 0:
                total += f if f <= 5 else 1.1 * f
                rest //= f
            f += 1
        if rest > 1:
            total += rest if rest <= 5 else 1.1 * rest
        return total * m

    largest, rest, f = 1, n, 2
    while f * f <= rest:
        while rest % f == 0:
            largest, rest = f, rest // f
        f += 1
    largest = max(largest, rest)
    if n < 50 or largest * largest <= n:
        return guess(n)
    padded = 2 * n - 1
    while not _smooth(padded):
        padded += 1
    return min(guess(n), 3.0 * guess(padded))


def _smooth(m):
    for f in (2, 3, 5, 7, 11):
        while m % f == 0:
            m //= f
    return m == 1


def transform_costs(lattice, shape, modes_shape, names):
    """Estimated seconds per frame of the named fields' sums on a (px, py) lattice for a grid
    of `shape` vertices, by method: "fft" (⌈F/2⌉ complex transforms of px × py) and, where the
    grid spans a whole lattice period on both axes, "matrix" (core.matrix_sum's products)."""
    px, py = lattice
    points = px * py * len(names)
    pairs = (len(names) + 1) // 2
    threads = 2 if threaded(px * py) and pairs > 1 else 1  # as GridEvaluator splits
    fft = FFT_SECONDS * pairs * (py * fft_units(px) + px * fft_units(py))
    costs = {"fft": (fft + PASS_SECONDS["fft"] * points) / threads}
    if shape[0] >= px and shape[1] >= py:
        costs["matrix"] = (
            MATRIX_SECONDS * matrix_sum.multiply_adds(lattice, modes_shape, names)
            + PASS_SECONDS["matrix"] * points
            + MATRIX_FRAME_SECONDS
        )
    return costs


def _repeat_periods(buf, lattice):
    """Fill (F, nx, ny) beyond its first lattice period (px, py) with copies of it: vertex i is
    lattice point i mod p."""
    px, py = lattice
    nx, ny = buf.shape[1:]
    for c in range(py, ny, py):
        buf[:, :px, c : c + py] = buf[:, :px, : min(py, ny - c)]
    for r in range(px, nx, px):
        buf[:, r : r + px] = buf[:, : min(px, nx - r)]


def _row_runs(rows, period, count):
    """[(lo, hi)]: the vertex rows lo..hi−1 on the lattice rows `rows` (a slice within one
    period), once per period within `count` rows; the first is `rows` itself."""
    runs = []
    for base in range(0, count, period):
        lo, hi = base + rows.start, min(base + rows.stop, count)
        if lo < hi:
            runs.append((lo, hi))
    return runs


_TINY = float(np.finfo(np.float32).tiny)


def _displacement(f, pos, chop, positions, rest_x, rest_y):
    """Displacement (or rest point + displacement) of some vertex rows into pos (rows, ny, 3)."""
    if chop and positions:
        np.add(f["dx"], rest_x, out=pos[..., 0])
        np.add(f["dy"], rest_y, out=pos[..., 1])
    elif chop:
        pos[..., 0], pos[..., 1] = f["dx"], f["dy"]
    elif positions:
        pos[..., 0], pos[..., 1] = rest_x, rest_y
    else:
        pos[..., :2] = 0.0
    pos[..., 2] = f["h"]


def _assemble(f, out, work, chop, rest_x, rest_y, positions):
    """The output fields of some vertex rows from their spectral fields (float32 arrays)."""
    pos = out.get("position" if positions else "displacement")
    if pos is not None:
        _displacement(f, pos, chop, positions, rest_x, rest_y)
    jac = out.get("jacobian")
    if jac is None:
        return
    w0, w1, w2, w3, w4 = work
    if chop:
        if chop == 1.0:
            jxx = np.add(f["dx_x"], 1.0, out=w0)
            jyy = np.add(f["dy_y"], 1.0, out=w1)
            jxy = f["dx_y"]
        else:
            lam = np.float32(chop)
            jxx = np.multiply(f["dx_x"], lam, out=w0)
            jxx += 1.0
            jyy = np.multiply(f["dy_y"], lam, out=w1)
            jyy += 1.0
            jxy = np.multiply(f["dx_y"], lam, out=w4)
        np.multiply(jxx, jyy, out=jac)
        jac -= np.multiply(jxy, jxy, out=w2)
    else:
        jac[...] = 1.0
    normal = out.get("normal")
    if normal is None:
        return
    hx, hy = f["h_x"], f["h_y"]
    # n = ∂r/∂x × ∂r/∂y with r = (x + λDx, y + λDy, h); its z component is J. Planar work
    # arrays (contiguous), scaled into the interleaved output once.
    if chop:
        nx = np.multiply(jxy, hy, out=w2)
        nx -= np.multiply(hx, jyy, out=w3)
        ny = np.multiply(hx, jxy, out=w3)
        ny -= np.multiply(jxx, hy, out=w1)  # jyy is no longer needed
    else:
        nx = np.negative(hx, out=w2)
        ny = np.negative(hy, out=w3)
    length = np.multiply(nx, nx, out=w0)  # jxx is no longer needed
    length += np.square(ny, out=w1)
    length += np.square(jac, out=w1)
    np.sqrt(length, out=length)
    if np.minimum.reduce(length, axis=None) < _TINY:  # a zero vector becomes +z
        unit_vectors(nx, ny, jac, np.float32, out=normal)
        return
    inverse = np.divide(1.0, length, out=length)
    np.multiply(nx, inverse, out=normal[..., 0])
    np.multiply(ny, inverse, out=normal[..., 1])
    np.multiply(jac, inverse, out=normal[..., 2])
