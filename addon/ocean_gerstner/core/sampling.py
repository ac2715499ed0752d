"""Periodic bilinear sampling of FFT-tile fields at arbitrary points (for meshes whose vertices
do not sit on the tile's grid, or planes larger than one tile)."""

import numpy as np

from . import checks


def rest_xy(size, n):
    """(n*n, 2) float64 rest positions of an n × n grid over a `size` plane centred on 0, in
    vertex order: vertex i·n + j rests at (-size/2 + i·size/(n-1), -size/2 + j·size/(n-1))."""
    axis = np.linspace(-0.5 * size, 0.5 * size, n)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


class GridSampler:
    """Precomputed gather indices and weights for (M, 2) rest points on an N×N periodic tile of
    side L, where grid node [i, j] rests at (i·L/N, j·L/N). Build once per mesh; calling it on an
    (N, N, ...) field returns the (M, ...) values. Points on grid nodes are plain gathers."""

    def __init__(self, points_xy, tile_size, resolution):
        pts = checks.points(points_xy)
        n = resolution
        u = np.remainder(pts / tile_size * n, n)
        i0 = np.floor(u).astype(np.int64)
        frac = u - i0
        on_node = np.isclose(frac, 0.0, atol=1e-6) | np.isclose(frac, 1.0, atol=1e-6)
        self.on_grid = bool(np.all(on_node))
        self._rows = self._cols = self._blocks = None
        if self.on_grid:
            idx = np.rint(u).astype(np.int64) % n
            self._flat = idx[:, 0] * n + idx[:, 1]
            self._rows, self._cols = _product_grid(idx)
            if self._rows is not None:
                rows, cols = _periodic_runs(self._rows, n), _periodic_runs(self._cols, n)
                if rows and cols:
                    self._blocks = [(r, c) for r in rows for c in cols]
        else:
            i1 = (i0 + 1) % n
            fx, fy = frac[:, 0], frac[:, 1]
            self._corners = (
                i0[:, 0] * n + i0[:, 1],
                i1[:, 0] * n + i0[:, 1],
                i0[:, 0] * n + i1[:, 1],
                i1[:, 0] * n + i1[:, 1],
            )
            self._weights = ((1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy)
        self.resolution = n
        self.count = pts.shape[0]

    def __call__(self, field):
        n = self.resolution
        if field.shape[:2] != (n, n):
            raise ValueError(f"field has shape {field.shape}, expected ({n}, {n}, ...)")
        flat = field.reshape((n * n,) + field.shape[2:])
        if self._blocks is not None:
            # A mesh over whole periods of the tile: a few block copies (memcpy speed).
            out = np.empty((len(self._rows), len(self._cols)) + field.shape[2:], field.dtype)
            for (d0, s0, l0), (d1, s1, l1) in self._blocks:
                out[d0 : d0 + l0, d1 : d1 + l1] = field[s0 : s0 + l0, s1 : s1 + l1]
            return out.reshape((self.count,) + field.shape[2:])
        if self._rows is not None:
            # Two axis gathers, of whole rows and then of columns: 2-4× faster than one flat
            # fancy-index gather of every point.
            picked = np.take(np.take(field, self._rows, axis=0), self._cols, axis=1)
            return picked.reshape((self.count,) + field.shape[2:])
        if self.on_grid:
            return flat[self._flat]
        out = None
        for idx, w in zip(self._corners, self._weights, strict=True):
            term = flat[idx] * (w if flat.ndim == 1 else w[:, None]).astype(flat.dtype)
            out = term if out is None else out + term
        return out


def _product_grid(idx):
    """(rows, cols) if the (M, 2) node indices are the product rows × cols in row-major order (a
    mesh grid laid over the tile's nodes), else (None, None)."""
    m = idx.shape[0]
    if m == 0:
        return None, None
    change = np.flatnonzero(idx[:, 0] != idx[0, 0])
    cols_count = int(change[0]) if change.size else m
    if m % cols_count:
        return None, None
    ix = idx[:, 0].reshape(-1, cols_count)
    iy = idx[:, 1].reshape(-1, cols_count)
    if np.all(ix == ix[:, :1]) and np.all(iy == iy[:1, :]):
        return ix[:, 0].copy(), iy[0].copy()
    return None, None


def _periodic_runs(index, n):
    """[(dst_start, src_start, length)] copying node indices that step by +1 modulo n (a mesh
    row with vertices on consecutive nodes), or [] when they do not."""
    if index.size == 0 or np.any(np.diff(index) % n != 1):
        return []
    runs, done, src = [], 0, int(index[0])
    while done < index.size:
        length = min(index.size - done, n - src)
        runs.append((done, src, length))
        done, src = done + length, 0
    return runs
