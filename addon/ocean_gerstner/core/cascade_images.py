"""A CascadeOcean's per-frame images and the horizon mesh's displacement read from them.

Images, per cascade c, float32 (N, N, 4) in Blender's pixel order (row j = y, column i = x;
texel [j, i] is the tile node at (i, j)·L/N): A = (λDx, λDy, h, λ∂Dx/∂y), B = (∂h/∂x, ∂h/∂y,
λ∂Dx/∂x, λ∂Dy/∂y); and one detail image D of the normals-only tiles past the last cascade
(core.detail: (∂h/∂x, ∂h/∂y) of level 0 in RG, of level 1 in BA). Each field goes from its
transform straight into its channel (FFTOcean.write_fields: no transposed copy, no frame-sized
temporaries kept alive) in buffers kept between frames, so a frame's upload is the foreach_set
of a contiguous buffer.

Displacement. The vertices are displaced on the CPU from image A's RGB, periodic bilinear like
a texture lookup at rest/L + ½ texel: per cascade (and per copy of a blended cascade) four
corner indices and weights per vertex, with the blend weight cos Φ or sin Φ and the vertex's
skipping mask folded in, built when the rest positions change. Per frame that is 4 takes and
4 multiply-adds per copy over the vertices that show the cascade: about 5× cheaper than the
same lookups in a Geometry Nodes field (bench/horizon.py).
"""

import numpy as np

from . import checks
from .cascades import BilinearGather, CascadeOcean

_A = ("dx", "dy", "h", "dx_y")
_B = ("h_x", "h_y", "dx_x", "dy_y")


class ImageFrames:
    """The kept A and B buffers of every cascade of `ocean`, and its detail image `detail`;
    call with t to fill them all."""

    def __init__(self, ocean):
        if not isinstance(ocean, CascadeOcean):
            raise ValueError(f"ocean must be a CascadeOcean, got {type(ocean).__name__}")
        self.ocean = ocean
        self.detail = ocean.detail.image
        self.buffers = [
            (np.empty((n, n, 4), np.float32), np.empty((n, n, 4), np.float32))
            for n in ocean.resolutions
        ]
        chop = ocean.params.choppiness
        # Each field straight into its channel, λ on the D terms; pairs of consecutive names
        # share a transform.
        self._targets = [
            {
                name: (image[..., ch], chop if name.startswith("d") else 1.0)
                for image, names in ((a, _A), (b, _B))
                for ch, name in enumerate(names)
            }
            for a, b in self.buffers
        ]

    def __call__(self, t):
        """[(A, B)] of every cascade at time t (s); the same arrays every call (`detail` is
        filled too)."""
        t = checks.time(t)
        for o, targets in zip(self.ocean.oceans, self._targets, strict=True):
            o.write_fields(t, targets)
        self.ocean.detail(t)
        return self.buffers


class ImageDisplacement:
    """Summed displacement (V, 3) float32 at fixed rest points `points_xy` (V, 2) from image
    A of each cascade. `masks` (C, V): each cascade's weight per point (1 shown, 0 skipped;
    core.horizon.cascade_masks); `blend` {c: (cos Φ, sin Φ, ...)} of the blended cascades
    (core.horizon.blend_weights)."""

    def __init__(self, ocean, points_xy, masks, blend):
        pts = checks.points(points_xy)
        self.count = pts.shape[0]
        masks = np.asarray(masks, dtype=np.float64)
        if masks.shape != (ocean.count, self.count):
            raise ValueError(
                f"masks has shape {masks.shape}, expected ({ocean.count}, {self.count})"
            )
        self._parts = []
        for c in range(ocean.count):
            idx = None if c == 0 else np.flatnonzero(masks[c] > 0)
            p = pts if idx is None else pts[idx]
            m = masks[c] if idx is None else masks[c][idx]
            b = ocean.blend_parameters(c)
            copies = (
                [(p, m)]
                if b is None
                else [
                    (p, m * blend[c][0][idx]),
                    (p + b["shift"], m * blend[c][1][idx]),
                ]
            )
            gathers = []
            for q, w in copies:
                g = BilinearGather(q, ocean.sizes[c], ocean.resolutions[c], rows_are_y=True)
                # (4, M, 4): each corner's weight repeated over the channels (a broadcast
                # multiply costs ~8× a contiguous one).
                weights = np.repeat((g.weights * w[:, None]).T[:, :, None], 4, axis=2)
                gathers.append((np.ascontiguousarray(g.index.T), weights.astype(np.float32)))
            m = p.shape[0]
            if idx is not None and np.array_equal(idx, np.arange(m)):
                idx = slice(0, m)  # the mesh's rings go outwards: a cascade shows on a prefix
            # Kept work arrays: no frame-sized allocations (their page faults cost more than
            # the gathers themselves).
            work = np.empty((m, 4), np.float32), np.empty((m, 4), np.float32)
            self._parts.append((idx, gathers) + work)
        self._out = np.empty((self.count, 3), np.float32)

    def __call__(self, images):
        """Displacement at the points from [(A, B)] (ImageFrames); a kept array."""
        out = self._out
        out.fill(0.0)
        for (idx, gathers, acc, term), (a, _) in zip(self._parts, images, strict=True):
            flat = a.reshape(-1, 4)
            acc.fill(0.0)
            for index, weights in gathers:
                for k in range(4):
                    np.take(flat, index[k], axis=0, out=term)
                    term *= weights[k]
                    acc += term
            if idx is None:
                out += acc[:, :3]
            else:
                out[idx] += acc[:, :3]
        return out
