"""The ocean's grid mesh: topology, rest positions and the attributes the updater writes.

A plane of `size` metres centred on the object origin with n × n vertices; vertex
[i, j] (index i*n + j) rests at x = -size/2 + i*size/(n-1), y = -size/2 + j*size/(n-1).
"""

import numpy as np

from ..core.sampling import rest_xy

NORMAL_ATTR = "ocean_normal"  # FLOAT_VECTOR, POINT: object-space unit normal from the engine
FOAM_ATTR = "ocean_foam"  # FLOAT, POINT: foam coverage 0..1
REST_ATTR = "ocean_rest"  # FLOAT_VECTOR, POINT: undisplaced position (texture coordinates)
GRID_KEY = "ocean_gerstner_grid"  # mesh ID property: [size, n] of the grid it holds


def _quads(n):
    """Vertex indices of the (n-1)² quads, counter-clockwise seen from +Z."""
    idx = np.arange(n * n, dtype=np.int32).reshape(n, n)
    a = idx[:-1, :-1]
    quads = np.stack([a, idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], axis=-1)
    return quads.reshape(-1)


def build_grid(mesh, size, n):
    """Replace `mesh`'s geometry by the n × n grid (flat, at rest) with the ocean attributes."""
    xy = rest_xy(size, n)
    co = np.zeros((n * n, 3), dtype=np.float32)
    co[:, :2] = xy
    loops = _quads(n)
    mesh.clear_geometry()
    mesh.vertices.add(n * n)
    mesh.loops.add(loops.size)
    mesh.polygons.add((n - 1) ** 2)
    mesh.attributes["position"].data.foreach_set("vector", co.ravel())
    mesh.loops.foreach_set("vertex_index", loops)
    mesh.polygons.foreach_set("loop_start", np.arange(0, loops.size, 4, dtype=np.int32))
    mesh.update(calc_edges=True)
    mesh.shade_smooth()
    rest = mesh.attributes.new(REST_ATTR, "FLOAT_VECTOR", "POINT")
    rest.data.foreach_set("vector", co.ravel())
    normal = mesh.attributes.new(NORMAL_ATTR, "FLOAT_VECTOR", "POINT")
    up = np.zeros_like(co)
    up[:, 2] = 1.0
    normal.data.foreach_set("vector", up.ravel())
    mesh.attributes.new(FOAM_ATTR, "FLOAT", "POINT")


def ensure_grid(mesh, size, n):
    """Make `mesh` the n × n grid of side `size`; True when it had to change. The grid it holds
    is recorded on the mesh (saved with the file), so reloads and undo need no rebuild."""
    want = [float(size), int(n)]
    if list(mesh.get(GRID_KEY, ())) == want and len(mesh.vertices) == n * n:
        return False
    names = mesh.attributes.keys()
    if len(mesh.vertices) == n * n and all(a in names for a in (REST_ATTR, NORMAL_ATTR, FOAM_ATTR)):
        co = np.zeros((n * n, 3), dtype=np.float32)
        co[:, :2] = rest_xy(size, n)
        mesh.attributes[REST_ATTR].data.foreach_set("vector", co.ravel())
    else:
        build_grid(mesh, size, n)
    mesh[GRID_KEY] = want
    return True


def write(mesh, positions, normals, foam):
    """Write float32 positions (M, 3), normals (M, 3) and foam (M,) (None: leave it as it is)
    and tag the mesh. C-contiguous float32 input is passed as it is, without a copy."""
    attrs = mesh.attributes
    attrs["position"].data.foreach_set("vector", _f32(positions))
    attrs[NORMAL_ATTR].data.foreach_set("vector", _f32(normals))
    if foam is not None:
        attrs[FOAM_ATTR].data.foreach_set("value", _f32(foam))
    mesh.update()


def _f32(a):
    return np.ascontiguousarray(a, dtype=np.float32).ravel()
