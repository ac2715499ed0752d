"""An ocean object's sea at world points and scene times: the engine its frame handler
evaluates (same model, same level of detail), seen through the object's transform and clock.

The ocean must stand upright (rotated about z only, any translation and scale): the surface is
then a height field over the world's xy plane, and a world point's sea is the ocean-local query
at its local xy, mapped back. `ocean_gerstner.sample` is the public entry (api.py).
"""

import copy
import dataclasses

import bpy
import numpy as np

from .. import translate
from ..core import query
from . import animation, runtime, updater
from .oceans import is_ocean

# Extension point: functions (ocean object, render) -> a core query.Surface in the ocean's local
# coordinates and ocean time, or None. The first answer wins over the live engine: a baked ocean
# registers one that answers from its bake.
SURFACE_PROVIDERS = []

_UPRIGHT_TOLERANCE = 1e-6  # |z-coupling| of the object's 3×3 matrix relative to its scale
_WORLDS_KEPT = 2  # each holds its engine's surface (an FFT tile's: ~12 MB at 256²)
_BANDS_KEPT = 4  # band-limited copies per WorldSurface (one per hull length afloat)


def local_surface(obj, render=None):
    """The query.Surface of ocean `obj` in its local frame and ocean time: a provider's, or the
    engine the updater uses (the render engine while rendering, unless `render` says)."""
    render = updater.rendering() if render is None else render
    for provider in SURFACE_PROVIDERS:
        found = provider(obj, render)
        if found is not None:
            return found
    s = obj.ocean_gerstner
    detail = translate.engine_detail(s, render)
    _, engine = runtime.of(obj.data).engine(translate.model_of(s), detail, s.steepness)
    return query.as_surface(engine.surface())


def shown_surface(obj):
    """The local surface of the engine ocean `obj`'s last update evaluated, if that is the one
    local_surface would give now, else None. It is, while the ocean plays live with no provider
    and no error, for the drawing being updated (viewport or render): every settings edit
    updates the ocean at once (update callbacks, and after a batch of edits), and frame
    handlers read the settings a frame's evaluation left, as that update did. Saves a floating
    object's frame the settings' ~25 reads."""
    s = obj.ocean_gerstner
    shown = runtime.of(obj.data).shown
    if shown is None or SURFACE_PROVIDERS or s.playback != "LIVE" or s.last_error:
        return None
    render, engine = shown
    return query.as_surface(engine.surface()) if render == updater.rendering() else None


class WorldSurface:
    """A local Surface seen in world xy and scene seconds (a query.Surface itself): world
    rest = A·local + b, world vectors = L·local vectors (L the object's 3×3 matrix, A its xy
    block), ocean time = speed·t + offset. `base` is the world z of the mean sea level."""

    period = None  # the tile's lattice is rotated in the world: the local surface wraps itself

    def __init__(self, surface, matrix_world, speed, offset):
        m = np.array(matrix_world, dtype=np.float64)
        lin = m[:3, :3]
        scale = np.abs(lin).max()
        coupling = max(abs(lin[2, 0]), abs(lin[2, 1]), abs(lin[0, 2]), abs(lin[1, 2]))
        if not (coupling <= _UPRIGHT_TOLERANCE * scale and lin[2, 2] > 0):
            raise ValueError(
                "the ocean object is tilted: surface queries need an upright ocean (rotation "
                "about Z only, positive Z scale)"
            )
        self.surface, self.speed, self.offset = surface, float(speed), float(offset)
        self.linear = lin
        self._a_inv = np.linalg.inv(lin[:2, :2])
        self._b = m[:2, 3]
        self.base = float(m[2, 3])
        self._bands = {}
        # Unrotated, unscaled (the usual): local vectors are world vectors, no products per call.
        self._plain = np.array_equal(lin, np.eye(3))

    def band_limited(self, k_max):
        """This surface without its waves of world |k| > k_max (core.query.band_limited), kept
        for the next frame. A local wave vector k is Aᵀ⁻¹·k in the world: the local cut
        σ_max(A)·k_max keeps them all."""
        band = self._bands.get(k_max)
        if band is None:
            band = copy.copy(self)
            band.surface = query.band_limited(
                self.surface, k_max * np.linalg.norm(self.linear[:2, :2], 2)
            )
            band._bands = {}
            if len(self._bands) >= _BANDS_KEPT:
                self._bands.pop(next(iter(self._bands)))
            self._bands[k_max] = band
        return band

    def local(self, points_xy):
        """Local xy (M, 2) of world xy (M, 2)."""
        local = np.asarray(points_xy, dtype=np.float64) - self._b
        return local if self._plain else local @ self._a_inv.T

    def ocean_time(self, t):
        return self.speed * t + self.offset

    def displacement_and_jacobian(self, points_xy, t):
        d, g = self.surface.displacement_and_jacobian(self.local(points_xy), self.ocean_time(t))
        if self._plain:
            return d, g
        return d @ self.linear.T, np.einsum("ik,pkm,mj->pij", self.linear, g, self._a_inv)

    def velocity(self, points_xy, t):
        v = self.surface.velocity(self.local(points_xy), self.ocean_time(t))
        return (v if self._plain else v @ self.linear.T) * self.speed  # per scene second

    def at_times(self, times):
        """The surface at K scene times (core.query's Surface protocol, for heights_at)."""
        return _WorldTimes(self, query.at_times(self.surface, self.ocean_time(np.asarray(times))))


class _WorldTimes:
    """A WorldSurface's local surface at K times, seen in world xy: D_h = A·D_h local, the
    horizontal Jacobian A·J·A⁻¹ (the ocean is upright: its z axis is not coupled)."""

    def __init__(self, world, local):
        self._world, self._local = world, local

    def horizontal(self, points):
        d = self._local.horizontal(self._world.local(points))
        return d if self._world._plain else d @ self._world.linear[:2, :2].T

    def displacement_and_jacobian(self, points):
        w = self._world
        d, g = self._local.displacement_and_jacobian(w.local(points))
        if w._plain:
            return d, g
        a = w.linear[:2, :2]
        return d @ w.linear.T, np.einsum("ik,...kl,lj->...ij", a, g, w._a_inv)


_worlds = {}  # (local surface, transform, clock) -> its WorldSurface, the last few kept


def world_surface(obj, scene, render=None, local=None):
    """WorldSurface of ocean `obj` in `scene`, in scene seconds (frame / fps); the same object
    while the ocean's surface, transform and clock stay (frames reuse what it keeps). `local`:
    its local surface if the caller has it (shown_surface), else local_surface's."""
    s = obj.ocean_gerstner
    # ocean_time(frame) = frame/fps·speed + offset: linear in the scene time frame/fps.
    offset = translate.ocean_time(0.0, 1.0, s)
    speed = translate.ocean_time(1.0, 1.0, s) - offset
    local = local_surface(obj, render) if local is None else local
    matrix = np.array(obj.matrix_world)
    key = (id(local), matrix.tobytes(), speed, offset)
    world = _worlds.get(key)
    if world is None or world.surface is not local:
        if len(_worlds) >= _WORLDS_KEPT:
            _worlds.pop(next(iter(_worlds)))
        world = _worlds[key] = WorldSurface(local, matrix, speed, offset)
    return world


def forget():
    """Drop the kept WorldSurfaces (after a file load, at unregister)."""
    _worlds.clear()


@dataclasses.dataclass(frozen=True, eq=False)
class OceanSample:
    """The sea above M world points. `height` (M,): world z of the surface; `position` (M, 3)
    the surface point (x, y are the query's); `displacement` (M, 3) of that surface point from
    its rest point, `normal` (M, 3) unit, `velocity` (M, 3) the water particle's velocity there
    in world units per scene second (None if not asked), all in world axes; `jacobian` (M,)
    det of the horizontal map (< 0 where the surface folds); `converged` (M,) the solve met
    core.query's tolerance."""

    height: np.ndarray
    position: np.ndarray
    displacement: np.ndarray
    normal: np.ndarray
    velocity: np.ndarray | None
    jacobian: np.ndarray
    converged: np.ndarray


def sample(ocean_obj, points, frame=None, velocity=True, scene=None, render=None):
    """See ocean_gerstner.sample."""
    if not is_ocean(ocean_obj):
        name = getattr(ocean_obj, "name", repr(ocean_obj))
        raise ValueError(f"{name} is not an ocean of this add-on (Add ▸ Mesh ▸ Ocean)")
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise ValueError(f"points has shape {pts.shape}: it must be (M, 2) or (M, 3)")
    scene = scene or bpy.context.scene
    frame = scene.frame_current_final if frame is None else float(frame)
    world = world_surface(ocean_obj, scene, render)
    q = query.query(world, pts[:, :2], frame / animation.fps(scene), velocity=velocity)
    height = q.height + world.base
    return OceanSample(
        height=height,
        position=np.column_stack([pts[:, :2], height]),
        displacement=q.displacement,
        normal=q.normal,
        velocity=q.velocity,
        jacobian=q.jacobian,
        converged=q.converged,
    )
