"""Wakes: objects marked `ocean_float.wake` leave a Kelvin wake, bow wave and foam trail in their
ocean, added to the surface the updater writes (its SURFACE_HOOKS).

A source's wake is core.wake.KelvinWake built from its animation: its world position sampled at
every frame of its wake range (`wake_frame_start`..`wake_frame_end`, the scene's range when the
wake was switched on), started `wake_history` earlier so the first frame already shows the wake
of where it came from, and extended at both ends by the core's fade time so that no frame of the
range sees the path's ends fade in or out (and a steady crossing's frames are all steady, each a
gather from one boat-frame table), read from its F-curves (animation.Track), so any frame
renders alone. It is built once per change of the path or settings and kept. Each frame
evaluates it only at the vertices inside `wake.visible_bounds(t)`: the cost follows the wake
shown, not the sea.
"""

import bisect
import concurrent.futures
import math
from typing import NamedTuple

import bpy
import numpy as np

from .. import translate
from ..core import wake as core_wake
from . import animation, runtime, updater

_cache = {}  # source session_uid -> (what it was built from, build number, KelvinWake)
_builds = [0]


def sources(ocean, scene):
    return [o for o in scene.objects if o.ocean_float.wake and o.ocean_float.ocean == ocean]


def _set_error(obj, message):
    if obj.ocean_float.last_error != message:
        obj.ocean_float.last_error = message


def _path(obj, ocean, scene, depth):
    """(ocean times (T,), world xy (T, 2)) of obj's footprint centre, one sample per frame."""
    s, fs = ocean.ocean_gerstner, obj.ocean_float
    fps = animation.fps(scene)
    if s.time_speed <= 0:
        raise ValueError("wakes need the ocean's Time Speed > 0 (its waves run forward)")
    if fs.wake_frame_end <= fs.wake_frame_start:
        raise ValueError("the wake's frame range is empty (Wake Start must be before End)")
    # Frames per ocean second (history and fade are the wake's, in ocean time).
    per_second = fps / s.time_speed
    fade = core_wake.fade_time(fs.wake_radius, depth) * per_second
    start = fs.wake_frame_start - math.ceil(fs.wake_history * per_second + fade)
    frames = np.arange(start, fs.wake_frame_end + math.ceil(fade) + 1, dtype=np.float64)
    track = animation.track(obj)
    xy = np.empty((len(frames), 2))
    centre = np.array(fs.hull_centre)
    for i, frame in enumerate(frames):
        location, rotation = track.values(frame)
        xy[i] = location[:2] + animation.rotation_z(rotation[2])[:2, :2] @ centre
    return np.array([translate.ocean_time(f, fps, s) for f in frames]), xy


def wake_of(obj, ocean, scene):
    """(build number, KelvinWake) of source obj on ocean, rebuilt when what it depends on
    changed. Raises the core's ValueError on settings it refuses."""
    s, fs = ocean.ocean_gerstner, obj.ocean_float
    depth = float(s.depth) if s.use_finite_depth else math.inf
    foam_decay = float(s.foam_decay_time) if s.foam_enabled else 0.0
    settings = (fs.wake_radius, fs.wake_depth, fs.wake_history, tuple(fs.hull_centre))
    clock = (fs.wake_frame_start, fs.wake_frame_end, animation.fps(scene))
    clock += (s.time_speed, s.time_offset)
    key = (animation.track(obj).signature(), settings, clock, depth, foam_decay)
    cached = _cache.get(obj.session_uid)
    if cached is not None and cached[0] == key:
        return cached[1], cached[2]
    times, xy = _path(obj, ocean, scene, depth)
    built = core_wake.KelvinWake(
        times,
        xy,
        radius=fs.wake_radius,
        draft=fs.wake_depth,
        depth=depth,
        history=fs.wake_history,
        foam_decay=foam_decay,
    )
    _builds[0] += 1
    _cache[obj.session_uid] = (key, _builds[0], built)
    return _builds[0], built


def surface_hook(ocean, scene, t):
    """updater.SURFACE_HOOKS entry: the wakes of the ocean's sources at ocean time t."""
    wakes, keys = [], []
    for obj in sources(ocean, scene):
        try:
            number, built = wake_of(obj, ocean, scene)
        except (ValueError, RuntimeError, MemoryError) as exc:  # the sea is written regardless
            _set_error(obj, f"{obj.name}: wake: {exc}")
            continue
        if not obj.ocean_float.enabled:
            _set_error(obj, "")
        wakes.append(built)
        keys.append(number)
    if not wakes:
        return None
    matrix = np.array(ocean.matrix_world)
    # The wakes' fields need the mesh's rest points only: they are found on the wake thread
    # while the ocean evaluates (its transforms leave a core idle for part of it).
    rest = runtime.of(ocean.data).rest
    planned = _thread().submit(_fields, wakes, matrix, t, rest)
    return tuple(keys), lambda rest_now, pos, normals, foam: add(
        wakes, matrix, t, rest_now, pos, normals, foam, (rest, planned)
    )


_worker = []  # the wake thread: one, so one frame's fields at a time, in order


def _thread():
    if not _worker:
        _worker.append(
            concurrent.futures.ThreadPoolExecutor(max_workers=1, thread_name_prefix="ocean_wake")
        )
    return _worker[0]


def _times(m, v):
    """v (..., n) @ m.T by einsum: numpy's matmul hands these small products to OpenBLAS,
    whose threads cost more to wake than the product (several ms a frame on a busy machine)."""
    return np.einsum("ij,...j->...i", m, v)


_grid_memo = [None, None]  # [the rest array last seen, its grid axes or None]
_IDENTITY = np.eye(3).tolist()


class GridAxes(NamedTuple):
    """A mesh grid's axes: `x` (n,), `y` (n,) float64, their mean `steps` (Δx, Δy) (the same
    for every block: its world table's key) and the axes as lists (`x_list`, `y_list`, for
    bisect: no numpy call per bound)."""

    x: np.ndarray
    y: np.ndarray
    steps: tuple
    x_list: list
    y_list: list


def _grid_axes(rest):
    """GridAxes if `rest` (M, 3) is an n × n grid in the mesh's order (vertex i·n + j at
    (x_i, y_j), both increasing), else None. Remembered for the array the updater keeps
    between frames, so a wake's region is two index ranges, found by bisection."""
    if _grid_memo[0] is rest:
        return _grid_memo[1]
    n = math.isqrt(len(rest))
    axes = None
    if n >= 2 and n * n == len(rest):
        g = rest[:, :2].reshape(n, n, 2)
        x, y = g[:, 0, 0], g[0, :, 1]
        if (
            np.all(np.diff(x) > 0)
            and np.all(np.diff(y) > 0)
            and np.array_equal(g[..., 0], np.broadcast_to(x[:, None], (n, n)))
            and np.array_equal(g[..., 1], np.broadcast_to(y[None, :], (n, n)))
        ):
            x, y = x.astype(np.float64), y.astype(np.float64)
            steps = tuple(float(a[-1] - a[0]) / (n - 1) for a in (x, y))
            axes = GridAxes(x, y, steps, x.tolist(), y.tolist())
    _grid_memo[:] = rest, axes
    return axes


def add(wakes, matrix, t, rest, positions, normals, foam, planned=None):
    """Add the wakes at ocean time t to an ocean with object matrix `matrix` (upright): the
    displacement to the positions, the slopes to the normals, the foam as a maximum. Only the
    rest points inside each wake's visible bounds are evaluated and touched: on the mesh's grid
    a block of rows and columns (views, no gather), else the points selected one by one.
    `planned`: (rest points, future of their `_fields`) started by surface_hook, used if they
    are these; every `_fields` runs on the wake thread (never two at once)."""
    if planned is not None and planned[0] is rest:
        axes, parts = planned[1].result()
    else:
        axes, parts = _thread().submit(_fields, wakes, matrix, t, rest).result()
    if axes is None:
        pos_v, normals_v = positions, normals  # indexed by an index array
    else:
        n = len(axes.x)
        pos_v, normals_v = positions.reshape(n, n, 3), normals.reshape(n, n, 3)
    foam_out = None
    for inside, shift, grad, wake_foam in parts:
        pv, nv = pos_v[inside], normals_v[inside]  # views of a grid's block, else copies
        pv += shift  # laid out as the positions: one pass along the block's rows
        # Heights add, so slopes add: n ∝ (n_xy − n_z·∇η, n_z), ∇η in local axes and units;
        # in float32, as the normals are written. Component by component: numpy's loops then
        # run along a block's rows, where over the (..., 3) axis they run 3 elements at a time
        # (but for the length, one einsum: 12 % less than squares and sums on a block's
        # strided views, bit for bit the same). Unit normals in, so no length is zero.
        nx, ny, nz = (nv[..., c] for c in range(3))
        nx -= nz * grad[0]
        ny -= nz * grad[1]
        scale = np.einsum("...i,...i->...", nv, nv)
        np.sqrt(scale, out=scale)
        np.divide(1, scale, out=scale)
        for c in (nx, ny, nz):
            c *= scale
        if axes is None:  # gathered copies (the grid's block is a view, already written)
            pos_v[inside], normals_v[inside] = pv, nv
        if wake_foam is not None:
            if foam_out is None:
                foam_out = foam.copy()
            foam_v = foam_out if axes is None else foam_out.reshape(n, n)
            foam_v[inside] = np.maximum(foam_v[inside], wake_foam)
    return foam if foam_out is None else foam_out


def _fields(wakes, matrix, t, rest):
    """(`rest`'s grid axes or None, and per wake with anything to add at ocean time t: where
    (the grid's block of rows and columns, or point indices), displacement (..., 3) and slope
    (2, ...) float32 in the ocean's local axes and units, foam or None). Nothing when `rest`
    is None."""
    if rest is None:
        return None, []
    lin = matrix[:3, :3]
    a, b = lin[:2, :2], matrix[:2, 3]
    # An unrotated, unscaled ocean (the usual): world = local + offset, and the wake's vectors
    # need no product per vertex (they were a third of a steady wake's frame).
    plain = lin.tolist() == _IDENTITY
    lin_inv, a_inv = (None, None) if plain else (np.linalg.inv(lin), np.linalg.inv(a))
    axes = _grid_axes(rest)
    if axes is not None:
        n = len(axes.x)
        rest_v = rest.reshape(n, n, 3)
    parts = []
    for built in wakes:
        box = built.visible_bounds(t)
        if box is None:
            continue
        if plain:  # the box in the ocean's axes: moved
            lo, hi = (box[0] - b[0], box[1] - b[1]), (box[2] - b[0], box[3] - b[1])
        else:  # turned and scaled: the box of its corners
            corners = np.array(
                [[box[0], box[1]], [box[2], box[1]], [box[0], box[3]], [box[2], box[3]]]
            )
            local = _times(a_inv, corners - b)
            lo, hi = local.min(axis=0), local.max(axis=0)
        if axes is None:
            xy = rest[:, :2]
            inside = np.flatnonzero(
                (xy[:, 0] >= lo[0])
                & (xy[:, 0] <= hi[0])
                & (xy[:, 1] >= lo[1])
                & (xy[:, 1] <= hi[1])
            )
            if not inside.size:
                continue
            block = rest[inside]
        else:
            ax, ay = axes.x_list, axes.y_list
            (i0, j0), (i1, j1) = (
                (bisect.bisect_left(ax, lo[0]), bisect.bisect_left(ay, lo[1])),
                (
                    bisect.bisect_right(ax, hi[0]),
                    bisect.bisect_right(ay, hi[1]),
                ),
            )
            if i1 <= i0 or j1 <= j0:
                continue
            inside = slice(i0, i1), slice(j0, j1)
            block = rest_v[inside]
        fields = ("displacement", "gradient") + (("foam",) if built.foam_decay > 0 else ())
        if axes is not None and plain:  # a world grid: a block of its table, or its axes turned
            xs, ys = axes.x[inside[0]] + b[0], axes.y[inside[1]] + b[1]
            f = built.evaluate_grid(xs, ys, t, fields, spacing=axes.steps)
            shift, grad = f["displacement"], f["gradient"]  # float32 planes (c, rows, columns)
        else:
            xy, shape = block[..., :2].reshape(-1, 2), block.shape[:-1]
            f = built.evaluate((xy if plain else _times(a, xy)) + b, t, fields)
            shift, grad = f["displacement"], f["gradient"]
            if not plain:
                shift, grad = _times(lin_inv, shift), _times(a.T, grad) / lin[2, 2]
            shift, grad = (v.T.astype(np.float32).reshape(-1, *shape) for v in (shift, grad))
            if "foam" in f:
                f["foam"] = f["foam"].reshape(shape)
        # The displacement laid out as the positions, (..., 3), here on the wake thread: the
        # main thread then adds it in one pass (three component passes took 2.3× as long).
        parts.append((inside, np.ascontiguousarray(np.moveaxis(shift, 0, -1)), grad, f.get("foam")))
    return axes, parts


@bpy.app.handlers.persistent
def on_load_post(*_args):
    _cache.clear()  # session_uids are new after a load


def register():
    if surface_hook not in updater.SURFACE_HOOKS:
        updater.SURFACE_HOOKS.append(surface_hook)
    if on_load_post not in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.insert(0, on_load_post)  # before the updater rewrites


def unregister():
    while on_load_post in bpy.app.handlers.load_post:
        bpy.app.handlers.load_post.remove(on_load_post)
    while surface_hook in updater.SURFACE_HOOKS:
        updater.SURFACE_HOOKS.remove(surface_hook)
    _cache.clear()
    while _worker:
        _worker.pop().shutdown(wait=True)
