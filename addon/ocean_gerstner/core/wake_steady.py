"""A steady wake as a fixed pattern in its source's frame: tabulated once on a grid, gathered
bilinearly per frame.

A source that has moved in a straight line at a constant speed U for the whole history carries
a wake that only translates and turns with it. Its fields at boat-frame points (x' along the
heading, the source at the origin, y' to port) are tabulated once at grid nodes by the exact sum
(`fill`), over y' ≥ 0 only: the pattern is symmetric about the track, so the height, the x'
slope and the x' displacement are even in y' and their y' components odd.

Spacing. Bilinear interpolation of a wave of length λ on a grid of step h errs by at most
≈ (π·h/λ)²/2 of its amplitude. The patch's spectrum e^{−k²b²/4} sets the shortest wave that
matters: at k·b = 4 it is e^{−4} ≈ 1.8 % of its peak, so waves shorter than λ_s = π·b/2 carry
under 2 % of the pattern; at h = λ_s/`NODES_PER_WAVE` the interpolation errs by
(π/16)²/2 ≈ 1.9 % of a λ_s wave's (already small) amplitude and less for every longer one
(tests/core/test_wake.py measures at most 0.2–0.6 % of each field's peak, RMS ≤ 0.03 %).

Cost. Filling a table is one exact sum per node (0.25 M nodes and 0.6 s for an 8 s history at
radius 1.2 m, 0.8 M and 2 s for 15 s, single-threaded); tables over MAX_NODES are not built (the
caller sums the emissions instead). A frame's gather is 4 corners × the rows per point.

A mesh's grid. Its vertices sit at x0 + i·Δ: a `GridTable` resamples the pattern once per
heading and grid step into world axes at nodes Δ/m apart (m whole: the node step at most the
boat-frame one), by Catmull-Rom from the boat-frame table (its error, ~(π/16)⁴ of a λ_s wave,
is far under the bilinear one). The vertices then land on every m-th node at one sub-node offset
for the whole grid: a frame is four slices of the table, weighted, with no per-vertex index,
gather or turn (`GridTable.block`: a quarter to an eighth of the gather's time).
"""

import math

import numpy as np

NODES_PER_WAVE = 16  # grid nodes per shortest wave λ_s
MAX_NODES = 2**21  # a table's nodes: ≤ 48 MiB (6 float32 rows), ~10 s of exact sums to fill
_FILL_NODES = 2**16  # nodes per call of `fill`: bounds its temporaries
ODD_ROWS = (2, 4)  # rows odd in y': the y' slope, the y' displacement


def shortest_wave(radius):
    """λ_s (m): the shortest wave a patch of this radius makes with more than 2 % amplitude."""
    return math.pi * radius / 2.0


def node_counts(x_lo, x_hi, y_max, spacing):
    """(nx, ny): the nodes along x' and y' of a table over [x_lo, x_hi] × [0, y_max]."""
    return max(2, math.ceil((x_hi - x_lo) / spacing) + 1), max(2, math.ceil(y_max / spacing) + 1)


class BoatFrameTable:
    """Rows of a steady wake's fields tabulated at nodes x' = x_lo + i·h, y' = j·h covering
    [x_lo, x_hi] × [0, y_max]; `fill(nodes (P, 2))` returns them (R, P) in float64 (the exact
    sum), kept as float32. Outside the box every field is zero (the wake's exact support)."""

    def __init__(self, fill, x_lo, x_hi, y_max, spacing):
        # One node more on every open side: zeros (outside the support), onto which points
        # beyond the table clip, so a gather needs no mask.
        x_lo, x_hi, y_max = x_lo - spacing, x_hi + spacing, y_max + spacing
        self.h, self.x_lo = spacing, x_lo
        self.nx, self.ny = node_counts(x_lo, x_hi, y_max, spacing)
        ys = np.arange(self.ny) * spacing
        # Node-major (P, R): one take fetches every row of a corner. Filled in slabs of whole
        # x' columns (node i·ny + j), each a compact region for the sum's culling.
        slabs = []
        step = max(1, _FILL_NODES // self.ny)
        for i in range(0, self.nx, step):
            xs = x_lo + np.arange(i, min(i + step, self.nx)) * spacing
            nodes = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
            slabs.append(np.ascontiguousarray(fill(nodes).T, dtype=np.float32))
        self._table = np.concatenate(slabs)  # C order: a corner's rows side by side
        self.rows = self._table.shape[1]
        self.nbytes = self._table.nbytes
        self._offsets = np.array([0, self.ny, 1, self.ny + 1])
        self._mirrored = None  # the table with its mirrored columns, for `cubic`

    def support(self, floors, pairs):
        """(x_lo, x_hi, y_max): the boat-frame box outside which every row's gather stays below
        its floor, `floors` (R,): the box of the nodes where some row reaches its floor, one
        node wider (a bilinear gather is a convex combination of its 4 corner nodes, so it is
        below a floor where all 4 are). Rows in `pairs` ((x' row, y' row), ...) are vectors:
        their magnitude meets the floor (turning them to world axes keeps it). None if no node
        reaches a floor."""
        size = np.abs(self._table)
        for a, b in pairs:
            size[:, a] = size[:, b] = np.hypot(self._table[:, a], self._table[:, b])
        above = (size >= np.asarray(floors, dtype=np.float32)).any(axis=1)
        if not above.any():
            return None
        i, j = np.divmod(np.flatnonzero(above), self.ny)
        x_lo = self.x_lo + (i.min() - 1) * self.h
        return x_lo, self.x_lo + (i.max() + 1) * self.h, (j.max() + 1) * self.h

    def __call__(self, local):
        """(R, M) float32 fields at boat-frame points `local` (M, 2)."""
        return self._gather(local[:, 0], local[:, 1])

    def on_grid(self, along, across):
        """(R, nx, ny) float32 fields at the boat-frame points x' = along[0][i] + along[1][j],
        y' = across[0][i] + across[1][j]: a world grid's axes turned into the boat frame (the
        turn is affine, so two axes give every point; float32, ~1e-4 of a node spacing)."""
        x, y = (
            np.add.outer(*(np.asarray(a, np.float32) for a in pair)) for pair in (along, across)
        )
        return self._gather(x.ravel(), y.ravel()).reshape(self.rows, *x.shape)

    def _gather(self, x, y):
        """(R, M) float32 fields at boat-frame x', y' (M,), bilinear between nodes."""
        u = np.clip((x - self.x_lo) / self.h, 0, self.nx - 1)  # in x's precision (weak floats)
        v = np.minimum(np.abs(y) / self.h, self.ny - 1)
        i = np.minimum(np.floor(u), self.nx - 2)
        j = np.minimum(np.floor(v), self.ny - 2)
        fx, fy = (u - i).astype(np.float32), (v - j).astype(np.float32)
        gx, gy = 1 - fx, 1 - fy
        # Corner-major (4, M): numpy's loops then run over the points; laid out (M, 4) they run
        # 4 elements at a time, 5× slower (the index sum exact: nodes < 2^24, float32's limit).
        corners = self._offsets[:, None] + (i * self.ny + j).astype(np.intp)
        weights = np.stack([gx * gy, fx * gy, gx * fy, fx * fy])
        values = np.take(self._table, corners, axis=0)  # (4, M, R)
        # einsum, not matmul (no BLAS threads woken for a small product), in the table's
        # float32: mixed with float64 weights it runs ~4× slower.
        return self._signed(np.einsum("cm,cmr->rm", weights, values), y)

    def _signed(self, out, y):
        """`out` (R, M) gathered at |y'|, its odd rows turned to the sign of y' (in place)."""
        sign = np.where(np.asarray(y) < 0, np.float32(-1), np.float32(1))
        for row in ODD_ROWS:
            if row < self.rows:
                out[row] *= sign
        return out

    def cubic(self, x, y):
        """(R, M) float32 fields at boat-frame x', y' (M,) by Catmull-Rom between nodes (the
        4 × 4 nodes around each point; across y' = 0 the mirrored nodes, odd rows negated)."""
        if self._mirrored is None:
            # Two mirrored columns below y' = 0 and two zero ones past y_max: every tap exists.
            t = self._table.reshape(self.nx, self.ny, self.rows)
            flip = np.ones(self.rows, np.float32)
            flip[[r for r in ODD_ROWS if r < self.rows]] = -1
            ext = np.zeros((self.nx, self.ny + 4, self.rows), np.float32)
            ext[:, 2:-2] = t
            ext[:, 1], ext[:, 0] = t[:, 1] * flip, t[:, 2] * flip
            self._mirrored = ext.reshape(-1, self.rows)
        u = (np.asarray(x, np.float64) - self.x_lo) / self.h
        v = np.abs(np.asarray(y, np.float64)) / self.h
        i, j = np.floor(u), np.floor(v)
        wx, wy = _catmull_rom(u - i), _catmull_rom(v - j)
        # Taps i−1..i+2 clipped to the table (its last nodes are zeros), j−1..j+2 shifted by the
        # two mirrored columns.
        ii = np.clip(i.astype(np.intp)[None] + np.arange(-1, 3)[:, None], 0, self.nx - 1)
        jj = np.clip(j.astype(np.intp)[None] + np.arange(1, 5)[:, None], 0, self.ny + 3)
        index = (ii[:, None] * (self.ny + 4) + jj[None]).reshape(16, -1)
        weights = (wx[:, None] * wy[None]).reshape(16, -1).astype(np.float32)
        return self._signed(
            np.einsum("cm,cmr->rm", weights, np.take(self._mirrored, index, axis=0)), y
        )


def _catmull_rom(f):
    """(4, M) weights of the nodes i−1, i, i+1, i+2 at fractions f (M,) past node i."""
    f2, f3 = f * f, f * f * f
    return 0.5 * np.stack([-f3 + 2 * f2 - f, 3 * f3 - 5 * f2 + 2, -3 * f3 + 4 * f2 + f, f3 - f2])


class GridTable:
    """A steady wake's fields in world axes around its source, at nodes u = u_lo + k·hx,
    v = v_lo + l·hy (world offsets from the source), hx = Δx/mx, hy = Δy/my for a mesh grid of
    steps (Δx, Δy): rows dx, dy (× choppiness), height, x and y slopes, and the foam's unclipped
    sum if the wake has foam. Kept as mx·my sub-grids, one per offset (qx, qy) of the mesh
    within a node step: sub-grid (qx, qy) holds the nodes (i·mx + qx, j·my + qy), so that a
    grid block is four contiguous slices of them (`block`)."""

    def __init__(self, boat, heading, choppiness, support, steps, max_step):
        ex, ey = heading
        x_lo, x_hi, y_max = support
        # The support's rectangle turned to world axes, plus two mesh steps and a node all round.
        along = np.array([x_lo, x_hi, x_lo, x_hi])
        across = np.array([-y_max, -y_max, y_max, y_max])
        corners = np.stack([along * ex - across * ey, along * ey + across * ex])
        self.m = tuple(max(1, math.ceil(d / max_step)) for d in steps)
        self.h = tuple(d / m for d, m in zip(steps, self.m, strict=True))
        margin = [2 * d + h for d, h in zip(steps, self.h, strict=True)]
        self.lo = tuple(float(c.min() - e) for c, e in zip(corners, margin, strict=True))
        # Nodes per sub-grid along each axis (the whole table: m times as many).
        self.counts = tuple(
            math.ceil((c.max() + e - lo) / (h * m)) + 1
            for c, e, lo, h, m in zip(corners, margin, self.lo, self.h, self.m, strict=True)
        )
        self.nodes = math.prod(n * m for n, m in zip(self.counts, self.m, strict=True))
        rows = boat.rows + (2 if boat.rows < 5 else 0)  # dx, dy rows even at choppiness 0
        self.rows = rows
        self.nbytes = 4 * rows * self.nodes
        self._boat, self._turn, self._chop = boat, (ex, ey), np.float32(choppiness)
        self._sub = None  # filled on first use (`fill`)
        self._scratch = {}  # block shape -> work buffer (one thread evaluates a wake at a time)

    def fill(self):
        """Resample the boat-frame table at the nodes (Catmull-Rom), in slabs of x columns."""
        (nx, ny), (mx, my) = self.counts, self.m
        kx, ky = nx * mx, ny * my
        ex, ey = self._turn
        v = self.lo[1] + np.arange(ky) * self.h[1]
        full = np.empty((self.rows, kx, ky), np.float32)
        step = max(1, _FILL_NODES // ky)
        for s in range(0, kx, step):
            u = self.lo[0] + np.arange(s, min(s + step, kx))[:, None] * self.h[0]
            x, y = (u * ex + v * ey).ravel(), (v * ex - u * ey).ravel()
            rows = self._boat.cubic(x, y).reshape(self._boat.rows, -1, ky)
            out = full[:, s : s + rows.shape[1]]
            slope = turn(rows[1], rows[2], ex, ey)
            if self._boat.rows >= 5:  # horizontal rows: (x', y') → world, × choppiness
                out[0], out[1] = (self._chop * c for c in turn(rows[3], rows[4], ex, ey))
            else:
                out[:2] = 0
            out[2], out[3], out[4] = rows[0], slope[0], slope[1]
            if self.rows == 6:
                out[5] = rows[-1]
        # (rows, nx·mx, ny·my) → (mx, my, rows, nx, ny): sub-grid (qx, qy) contiguous.
        sub = np.ascontiguousarray(full.reshape(self.rows, nx, mx, ny, my).transpose(2, 4, 0, 1, 3))
        self._sub = [list(row) for row in sub]  # nested lists: a frame indexes them in Python

    def block(self, x0, y0, shape):
        """(rows, nx, ny) float32 fields at the grid block x0 + i·Δx, y0 + j·Δy (world offsets
        from the source, shape (nx, ny)), or None if the block leaves the table."""
        if self._sub is None:
            self.fill()
        corners = []
        for origin, lo, h, m, n, count in zip(
            (x0, y0), self.lo, self.h, self.m, shape, self.counts, strict=True
        ):
            q = (origin - lo) / h
            k = math.floor(q)
            (i0, q0), (i1, q1) = divmod(k, m), divmod(k + 1, m)
            if i0 < 0 or i1 + n > count:
                return None
            corners.append(((q0, slice(i0, i0 + n)), (q1, slice(i1, i1 + n)), q - k))
        (xa, xb, fx), (ya, yb, fy) = corners
        out = np.empty((self.rows, *shape), np.float32)  # the caller's
        tmp = self._scratch.get(shape)  # a frame's work buffer, kept for the block's shape
        if tmp is None:
            self._scratch.clear()
            tmp = self._scratch[shape] = np.empty_like(out)
        weighted = (
            (xa, ya, (1 - fx) * (1 - fy)),
            (xb, ya, fx * (1 - fy)),
            (xa, yb, (1 - fx) * fy),
            (xb, yb, fx * fy),
        )
        for c, ((qx, sx), (qy, sy), w) in enumerate(weighted):
            part = self._sub[qx][qy][:, sx, sy]
            if c == 0:
                np.multiply(part, np.float32(w), out=out)
            else:
                np.multiply(part, np.float32(w), out=tmp)
                out += tmp
        return out


def turn(along, across, ex, ey):
    """A boat-frame vector's (along, across) components in world axes, heading (ex, ey)."""
    return along * ex - across * ey, along * ey + across * ex
