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
        out = np.einsum("cm,cmr->rm", weights, values)
        sign = np.where(y < 0, np.float32(-1), np.float32(1))
        for row in ODD_ROWS:
            if row < self.rows:
                out[row] *= sign
        return out
