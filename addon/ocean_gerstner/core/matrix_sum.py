"""The tile's Fourier sum at a p-point lattice by matrix products instead of FFTs (core.lattice):
for lattice sizes with a large prime factor, where pocketfft falls back to Bluestein (199: about
half the FFT's time), and on small lattices, where both cost about the same (the cost model in
core.lattice picks per mesh).

A real field f = Re Σ_{my ≥ 0} w·Σ_mx m(k)·h̃(k)·e^{ik·x} (w = 1 on the row ky = 0, 2 above it)
is summed along x, then along y. Every multiplier m(k) is s(k)·dx(kx)·dy(ky) with s ∈ {1, 1/k},
dx ∈ {1, ikx, −kx²}, dy ∈ {1, iky, −ky²}: the eight fields need five x sums ("combos" (s, dx)),
each followed by a real y sum per field. Both sums use the lattice's symmetry j ↔ p − j (cos
even, sin odd, the grid's origin folded into the modes' coefficients): the x sum of modes ±mx
takes their even and odd parts against p/2 cos and sin columns, the y sum p/2 columns of each.
All in float64: the same sum as the FFT to round-off.

Per frame, besides BLAS: the modes' coefficients a·cos ωt + b·sin ωt for every combo at once
(precomputed per-combo tables), and the even ± odd halves written into the fields' buffers.
The products run on one BLAS thread (core/blas.py): threaded, on a loaded machine or next to
Blender's own threads, OpenBLAS's hand-offs made the frame time erratic (5 to 140 ms at 199).
"""

import math

import numpy as np

from . import blas, phase

# Field: (s = 1 or 1/k, x factor, y factor); dx, dy are scaled by the choppiness λ here.
TERMS = {
    "h": ("1", "1", "1"),
    "h_x": ("1", "ikx", "1"),
    "h_y": ("1", "1", "iky"),
    "dx": ("1/k", "ikx", "1"),
    "dy": ("1/k", "1", "iky"),
    "dx_x": ("1/k", "-kx2", "1"),
    "dy_y": ("1/k", "1", "-ky2"),
    "dx_y": ("1/k", "ikx", "iky"),
}
_CHOPPED = ("dx", "dy")


def _half(p):
    """Lattice points 0 … p//2 computed; p − j (j = 1 … p − half) is their mirror."""
    return p // 2 + 1


def combos(names):
    """The distinct (s, x factor) x sums the named fields need, in a fixed order."""
    return sorted({TERMS[n][:2] for n in names})


def multiply_adds(lattice, modes_shape, names):
    """Float64 multiply–adds per frame for `names` on a (px, py) lattice with modes |mx| ≤ K,
    0 ≤ my < Mh (modes_shape = (K, Mh)): the cost model's count."""
    (px, py), (k, mh) = lattice, modes_shape
    width = 2 * mh * len(combos(names))
    return _half(px) * (2 * k + 1) * width + 2 * len(names) * px * mh * _half(py)


def memory(lattice, modes_shape, names):
    """Bytes the tables and per-frame work arrays of MatrixSum take."""
    (px, py), (k, mh) = lattice, modes_shape
    width = 2 * mh * len(combos(names))
    coefficients = 3 * (2 * k + 1) * width  # the cos and sin tables and this frame's
    x_sums = (2 * _half(px) + px) * width
    y_sums = 2 * len(names) * _half(py) * (mh + px)  # the matrices and the products
    return 8 * (coefficients + x_sums + y_sums + (2 * k + 1) * _half(px) + 2 * mh * _half(py))


def modes_shape(ocean):
    """(K, Mh): the ocean's live modes lie in |mx| ≤ K, 0 ≤ my < Mh."""
    mx, my, *_ = live_modes(ocean)
    return int(np.abs(mx).max()), int(my.max()) + 1


def live_modes(ocean):
    """The tile's modes with a nonzero amplitude: integer (mx, my), the a and b of
    h̃(k, t) = a·cos ωt + b·sin ωt, and ω (core.lattice's FFT tables start from them too)."""
    dk = 2.0 * math.pi / ocean.tile_size
    kx, ky, h0, h0_mirror_conj, omega = ocean.modes
    a = h0 + h0_mirror_conj  # h̃(k, t) = a·cos ωt + b·sin ωt (see FFTOcean)
    b = -1j * (h0 - h0_mirror_conj)
    live = (a != 0) | (b != 0)
    mx = np.rint(kx[live] / dk).astype(np.int64)
    my = np.rint(ky[live] / dk).astype(np.int64)
    return mx, my, a[live], b[live], omega[live]


def _twiddles(p, q, count):
    """cos and sin of 2π·(m·q·j mod p)/p, [j, m] for j = 0 … p//2 and m = 0 … count − 1: the
    phase reduced in integers, so exact for any m and j."""
    j = np.arange(_half(p))[:, None]
    m = np.arange(count)[None, :]
    angle = (2.0 * math.pi / p) * ((m * q * j) % p)
    return np.cos(angle), np.sin(angle)


class MatrixSum:
    """The named real fields of an FFTOcean at the points of a (px, py) lattice of periods
    (qx, qy), lattice point 0 at `origin`, by matrix products (see the module docstring)."""

    def __init__(self, ocean, lattice, periods, origin, choppiness):
        self.lattice = lattice
        dk = 2.0 * math.pi / ocean.tile_size
        mx, my, a, b, om = live_modes(ocean)
        k_max, mh = self.modes_shape = modes_shape(ocean)
        # The grid's first vertex is lattice point 0: shift every mode by e^{ik·x0} (x0 reduced
        # mod L), and weigh the rows ky > 0 by 2 (their conjugate mirrors are implied).
        x0, y0 = (float(np.remainder(o, ocean.tile_size)) for o in origin)
        shift = np.where(my > 0, 2.0, 1.0) * np.exp(1j * dk * (mx * x0 + my * y0))
        dense = np.zeros((2, 2 * k_max + 1, mh), np.complex128)  # [a or b, mx + K, my]
        dense[0, mx + k_max, my] = a * shift
        dense[1, mx + k_max, my] = b * shift
        # ω depends on |k| alone: modes ±mx share it, so one cos/sin per (|mx|, my).
        omega = np.zeros((k_max + 1, mh))
        omega[np.abs(mx), my] = om
        self._omega_unique, index = np.unique(omega, return_inverse=True)
        self._omega_index = index.reshape(omega.shape)
        m = np.arange(k_max + 1, dtype=np.float64)[:, None]
        kx = m * dk
        ky = np.arange(mh)[None, :] * dk
        k = np.hypot(kx, ky)
        self._dense, self._kx, self._inv_k = dense, kx, np.divide(1.0, k, out=k, where=k > 0)
        self._ky = ky.ravel()
        self._chop = float(choppiness)
        px, py = lattice
        qx, qy = periods
        self._cx, self._sx = _twiddles(px, qx, k_max + 1)
        self._sx = np.ascontiguousarray(self._sx[:, 1:])
        self._cy, self._sy = (np.ascontiguousarray(t.T) for t in _twiddles(py, qy, mh))
        self._plans = {}

    # --- per set of fields -------------------------------------------------------------------

    def _coefficient_tables(self, sums):
        """For each combo (s, dx): the x sum's cos coefficients A (|mx| = 0 … K) and sin
        coefficients B (|mx| = 1 … K) of the modes' a and b parts, as real tables
        [cos ωt or sin ωt part][|mx|, combo, re/im, my]."""
        k_max = self.modes_shape[0]
        dense = self._dense
        pos, neg = dense[:, k_max + 1 :], dense[:, k_max - 1 :: -1][:, :k_max]
        even = np.concatenate([dense[:, k_max : k_max + 1], pos + neg], axis=1)  # |mx| = 0 … K
        odd = np.concatenate([np.zeros_like(dense[:, :1]), pos - neg], axis=1)
        kx = self._kx
        a_tab = np.empty((2, k_max + 1, len(sums), 2, self.modes_shape[1]))
        b_tab = np.empty_like(a_tab)
        for c, (s, dx) in enumerate(sums):
            scale = self._inv_k if s == "1/k" else 1.0
            # Σ_±mx d(mx)·S(mx)·e^{i·mx·φ} = A·cos(mx·φ) + B·sin(mx·φ): d even keeps the
            # even part on cos, d odd moves it to sin.
            if dx == "1":
                cos_part, sin_part = even, 1j * odd
            elif dx == "ikx":
                cos_part, sin_part = 1j * kx * odd, -kx * even
            else:  # −kx²
                cos_part, sin_part = -kx * kx * even, -1j * kx * kx * odd
            for tab, part in ((a_tab, cos_part), (b_tab, sin_part)):
                part = part * scale
                tab[:, :, c, 0] = part.real
                tab[:, :, c, 1] = part.imag
        width = len(sums) * 2 * self.modes_shape[1]
        a_tab = a_tab.reshape(2, k_max + 1, width)
        b_tab = np.ascontiguousarray(b_tab.reshape(2, k_max + 1, width)[:, 1:])
        return a_tab, b_tab

    def _y_matrices(self, names, sums):
        """For the fields in order: which x sums' real or imaginary parts (blocks of the x sums'
        columns) their even parts in y come from, then their odd parts, and the matrices those
        multiply, (2F, Mh, py//2 + 1)."""
        ky = self._ky[:, None]
        blocks, even, odd = [], [], []
        for n in names:
            c = 2 * sums.index(TERMS[n][:2])
            scale = self._chop if n in _CHOPPED else 1.0
            # Re(y·G·e^{iθ}): y = α real gives α·(Gr·cos − Gi·sin), y = iβ gives
            # −β·(Gi·cos + Gr·sin).
            if TERMS[n][2] == "iky":
                beta = scale * ky
                blocks.append((c + 1, c))
                even.append(-beta * self._cy)
                odd.append(-beta * self._sy)
            else:
                alpha = scale * (-(ky * ky) if TERMS[n][2] == "-ky2" else 1.0)
                blocks.append((c, c + 1))
                even.append(alpha * self._cy)
                odd.append(-alpha * self._sy)
        index = [b[0] for b in blocks] + [b[1] for b in blocks]
        return index, np.stack(even + odd)

    def _plan(self, names):
        plan = self._plans.get(names)
        if plan is None:
            sums = combos(names)
            px, py = self.lattice
            a_tab, b_tab = self._coefficient_tables(sums)
            width = a_tab.shape[-1]
            index, y = self._y_matrices(names, sums)
            work = {
                "a": np.empty(a_tab.shape[1:]),
                "b": np.empty(b_tab.shape[1:]),
                "even": np.empty((_half(px), width)),
                "odd": np.empty((_half(px), width)),
                "x": np.empty((px, width)),
                "y": np.empty((len(index), px, _half(py))),
            }
            plan = self._plans[names] = (a_tab, b_tab, index, y, work)
        return plan

    # --- per frame ---------------------------------------------------------------------------

    def write(self, t, names, out):
        """The named fields at time t into out (F, ≥ px, ≥ py) float, field f at lattice point
        [i, j] in out[f, i, j]."""
        with blas.one_thread():
            self._write(t, names, out)

    def _write(self, t, names, out):
        a_tab, b_tab, index, y, work = self._plan(tuple(names))
        px, py = self.lattice
        mh = self.modes_shape[1]
        theta = phase.wrapped(self._omega_unique * t)
        c = np.take(np.cos(theta), self._omega_index)
        s = np.take(np.sin(theta), self._omega_index)
        n_blocks = a_tab.shape[-1] // mh
        coef_a, coef_b = work["a"], work["b"]
        for coef, tab, rows in ((coef_a, a_tab, slice(None)), (coef_b, b_tab, slice(1, None))):
            view = coef.reshape(-1, n_blocks, mh)
            np.multiply(tab[0].reshape(view.shape), c[rows, None, :], out=view)
            view += tab[1].reshape(view.shape) * s[rows, None, :]
        # x sums: lattice columns j ≤ px/2 from cos (even) and sin (odd) parts, then the mirror.
        even = np.matmul(self._cx, coef_a, out=work["even"])
        odd = np.matmul(self._sx, coef_b, out=work["odd"])
        g = work["x"]
        h = _half(px)
        np.add(even, odd, out=g[:h])
        np.subtract(even[1 : px - h + 1], odd[1 : px - h + 1], out=g[px - 1 : h - 1 : -1])
        # y sums: every field's even and odd parts (BLAS on the blocks in place: a gathered copy
        # and one batched product measured slower), then the mirror, all fields at once.
        blocks = g.reshape(px, n_blocks, mh).transpose(1, 0, 2)
        products = work["y"]
        for i, b in enumerate(index):
            np.matmul(blocks[b], y[i], out=products[i])
        f, h = len(names), _half(py)
        even, odd = products[:f], products[f:]
        np.add(even, odd, out=out[:f, :px, :h])
        np.subtract(
            even[..., 1 : py - h + 1],
            odd[..., 1 : py - h + 1],
            out=out[:f, :px, py - 1 : h - 1 : -1],
        )
