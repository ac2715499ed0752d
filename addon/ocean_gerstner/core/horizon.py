"""The horizon surface: one polar grid around the viewpoint's ground point, dense near it and
sparse far away, out to the horizon.

Why polar. A single grid of closed rings (a centre vertex, then rings of SEGMENTS vertices,
quads between consecutive rings) has no T-junction anywhere, so nothing can crack, and its
spacing grows with distance like a pixel's footprint does. Rings: linear near the centre
(spacing h0, the finest cascade's texel), then geometric with square cells (Δr = r·2π/M), and
beyond FAR_RADIUS growing faster, Δr = r·2π/M·(1 + r/FAR_RADIUS): seen from a height h at
distance r a radial step is foreshortened by h/r, so far rings can be long. That bounds the ring
count whatever the reach: beyond FAR_RADIUS at most ≈ M/2π more rings reach infinity.

Snapping. Each ring has its own centre, the viewpoint snapped to a lattice of step
SNAP_FRACTION·(its radial spacing): a ring's vertices stay put in the world while the camera
moves inside one lattice cell, so nothing swims; they jump by one step when it leaves. Two
consecutive centres differ by at most ≈ 0.36 of the rings' gap, so rings never cross.

Skipping. A cascade whose waves are all shorter than twice a vertex's spacing is skipped there
(core.cascades.visible_cascades); the mask fades over one octave of spacing so no ring shows a
step.
"""

import math

import numpy as np

from . import checks, phase

EARTH_RADIUS = 6.371e6  # m
MIN_REACH = 20e3  # m: the surface reaches at least this far from any height (unless capped)
HORIZON_MARGIN = 1.5  # reach = margin × the geometric horizon distance sqrt(2·R·h)
SEGMENTS = 256  # vertices per ring
FAR_RADIUS = 400.0  # m: rings grow faster than square cells beyond about this
SNAP_FRACTION = 0.25
MIN_SPACING = 0.01  # m: the finest ring spacing (bounds the vertex count)


def reach(height, cap):
    """Radius (m) of the surface for a viewpoint `height` m above (or below) the sea: the
    horizon distance sqrt(2·R·|h|) times HORIZON_MARGIN, at least MIN_REACH, at most `cap`."""
    h = abs(float(height))
    return min(float(cap), max(MIN_REACH, HORIZON_MARGIN * math.sqrt(2.0 * EARTH_RADIUS * h)))


class Layout:
    """Ring radii (m), each ring's radial spacing and snap step, for finest spacing `h0` and
    radius `outer`. Vertex 0 is the centre, ring i holds vertices 1 + i·M ... 1 + (i+1)·M − 1."""

    def __init__(self, h0, outer, segments=SEGMENTS):
        h0 = max(float(h0), MIN_SPACING)
        if not (math.isfinite(outer) and outer > h0):
            raise ValueError(f"outer = {outer!r} is outside the allowed range ({h0:g}, inf) m")
        if not (isinstance(segments, int) and segments >= 8):
            raise ValueError(f"segments = {segments!r} must be an integer ≥ 8")
        step = 2.0 * math.pi / segments
        inner = max(1, math.ceil(1.0 / step))  # linear rings up to where cells turn square
        radii = [h0 * k for k in range(1, inner + 1)]
        while radii[-1] < outer:
            r = radii[-1]
            radii.append(r + max(h0, r * step * (1.0 + r / FAR_RADIUS)))
        if len(radii) >= 3 and outer - radii[-2] < 0.5 * (radii[-2] - radii[-3]):
            radii.pop(-2)  # a sliver of a last gap would snap on a lattice too fine
        radii[-1] = outer
        self.radii = np.asarray(radii)
        self.segments = segments
        gaps = np.diff(self.radii)
        self.radial = np.append(gaps, gaps[-1]) if gaps.size else np.array([h0])
        self.spacing = np.maximum(self.radial, self.radii * step)  # the coarser of the two axes
        self.snap = SNAP_FRACTION * self.radial
        self.vertex_count = 1 + self.radii.size * segments

    def centres(self, viewpoint_xy):
        """(R + 1, 2) snapped centres: the centre vertex's (= the first ring's), then each
        ring's."""
        p = np.asarray(viewpoint_xy, dtype=np.float64).reshape(2)
        steps = np.concatenate([self.snap[:1], self.snap])[:, None]
        return np.round(p / steps) * steps

    def rest_xy(self, viewpoint_xy):
        """(V, 2) rest positions for a viewpoint at `viewpoint_xy` (object space)."""
        c = self.centres(viewpoint_xy)
        theta = np.arange(self.segments) * (2.0 * math.pi / self.segments)
        ring = np.stack([np.cos(theta), np.sin(theta)], axis=-1)  # (M, 2)
        pts = c[1:, None, :] + self.radii[:, None, None] * ring[None]
        return np.concatenate([c[:1], pts.reshape(-1, 2)])

    def vertex_spacing(self):
        """(V,) each vertex's spacing (m): the coarser of its ring's radial and tangential."""
        return np.concatenate([self.spacing[:1], np.repeat(self.spacing, self.segments)])

    def faces(self):
        """(loops, loop_starts, sizes): a triangle fan around the centre, then quads between
        consecutive rings, counter-clockwise seen from +Z."""
        m, rings = self.segments, self.radii.size
        j = np.arange(m, dtype=np.int32)
        fan = np.stack([np.zeros(m, np.int32), 1 + j, 1 + (j + 1) % m], axis=-1).ravel()
        i = np.arange(rings - 1, dtype=np.int32)[:, None]
        a = 1 + i * m + j
        d = 1 + i * m + (j + 1) % m
        quads = np.stack([a, a + m, d + m, d], axis=-1).reshape(-1)
        loops = np.concatenate([fan, quads]).astype(np.int32)
        sizes = np.concatenate([np.full(m, 3), np.full((rings - 1) * m, 4)]).astype(np.int32)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.int32)
        return loops, starts, sizes


def cascade_masks(bands, spacing):
    """(C, V) weight of each cascade at vertices of these spacings (m): 1 where its longest
    wave 2π/k_min spans ≥ 4 spacings, 0 where < 2 (visible_cascades skips it), log-linear
    between; the largest cascade always 1."""
    s = np.asarray(spacing, dtype=np.float64)
    out = np.ones((len(bands), s.size))
    for c, (k_min, _) in enumerate(bands):
        if c:
            out[c] = np.clip(np.log2(math.pi / (s * k_min)), 0.0, 1.0)
    return out


def blend_weights(ocean, points_xy):
    """{cascade: (cos Φ, sin Φ, ∂Φ/∂x, ∂Φ/∂y)} (each (V,)) of every blended cascade at the
    points, from CascadeOcean.blend_parameters (static: a function of the rest position)."""
    pts = checks.points(points_xy)
    out = {}
    for c in range(ocean.count):
        b = ocean.blend_parameters(c)
        if b is None:
            continue
        arg = phase.wrapped(pts @ b["wavevectors"].T + b["phases"])
        phi = b["amplitude"] * np.sin(arg).sum(axis=1)
        grad = b["amplitude"] * np.cos(arg) @ b["wavevectors"]
        out[c] = (np.cos(phi), np.sin(phi), grad[:, 0], grad[:, 1])
    return out
