"""A textured model's ocean (models.WaveModel.textured): the horizon mesh of core.horizon
around the viewpoint, displaced from per-frame images and shaded from the same images per pixel.

Per frame Python fills the images (core.cascade_images.ImageFrames, one foreach_set per image)
and writes the vertex positions read from them (ImageDisplacement: a bilinear lookup per vertex
and cascade, ~5× cheaper than the same lookups in a Geometry Nodes field; bench/horizon.py);
the mesh's rest positions change only when the viewpoint leaves a ring's snap cell. The
viewpoint is the scene camera in renders; in the viewport, the first 3D view's eye (a timer
follows navigation, which no handler announces), else the scene camera, else the object origin.
"""

import bpy
import numpy as np
from mathutils import Vector

from ..core import cascade_images, cascades, horizon
from . import cascade_textures, runtime
from .mesh import GRID_KEY, REST_ATTR
from .oceans import ocean_objects
from .scene_setup import HORIZON_TAG

LEGACY_MODIFIER = "Ocean Cascades"
POLL_INTERVAL = 0.25  # s between viewport-navigation checks
FOLLOW_NOTES = {
    "view": "Horizon follows the viewport's view",
    "camera": "Horizon follows the scene camera (no 3D view)",
    "origin": "No camera or 3D view: the horizon is centred on the ocean's origin",
}


class HorizonState:
    """What one ocean's horizon mesh holds: the layout, ring centres, images' time, shading."""

    def __init__(self):
        self.layout_key = self.layout = self.centres = None
        self.shading_key = None
        self.image_key = None
        self.frames = self.displacement = self.rest = None
        self.follows = "origin"


def _view_eye():
    wm = getattr(bpy.context, "window_manager", None)
    for window in wm.windows if wm is not None else ():
        for area in window.screen.areas:
            if area.type == "VIEW_3D":
                r3d = area.spaces.active.region_3d
                if r3d is not None:
                    return r3d.view_matrix.inverted().translation
    return None


def viewpoint(obj, scene, render):
    """(object-space eye (x, y), height above the surface (m), what it follows)."""
    eye, follows = None, "origin"
    if not render:
        eye = _view_eye()
        follows = "view" if eye is not None else follows
    if eye is None and scene.camera is not None:
        eye, follows = scene.camera.matrix_world.translation, "camera"
    if eye is None:
        eye = obj.matrix_world.translation + Vector((0.0, 0.0, 10.0))
    local = obj.matrix_world.inverted() @ Vector(eye)
    return (local.x, local.y), local.z, follows


def finest_spacing(ocean):
    """The finest ring spacing: the last cascade's texel at the cascades' default grid (128²),
    whatever its own grid. Finer waves have centimetre heights; the shader draws their slopes
    per pixel, so a finer render grid costs the FFT, not four times the vertices."""
    return ocean.sizes[-1] / cascades.DEFAULT_RESOLUTION


def _quantised_reach(height, cap):
    # A reach rounded up to 2^(k/4) m: small height changes keep the topology.
    r = horizon.reach(height, cap)
    return min(float(cap), 2.0 ** (np.ceil(4.0 * np.log2(r)) / 4.0))


def _build_topology(mesh, layout):
    loops, starts, _ = layout.faces()
    mesh.clear_geometry()
    mesh.vertices.add(layout.vertex_count)
    mesh.loops.add(loops.size)
    mesh.polygons.add(starts.size)
    mesh.loops.foreach_set("vertex_index", loops)
    mesh.polygons.foreach_set("loop_start", starts)
    mesh.update(calc_edges=True)
    mesh.shade_smooth()
    if GRID_KEY in mesh:
        del mesh[GRID_KEY]  # an FFT grid must be rebuilt if the model changes back


def _vector_attr(mesh, name, values):
    attr = mesh.attributes.get(name)
    if attr is None or attr.data_type != "FLOAT_VECTOR" or attr.domain != "POINT":
        if attr is not None:
            mesh.attributes.remove(attr)
        attr = mesh.attributes.new(name, "FLOAT_VECTOR", "POINT")
    attr.data.foreach_set("vector", np.ascontiguousarray(values, dtype=np.float32).ravel())


def _write_rest(mesh, layout, centre_xy, ocean):
    """Rest positions, blend and mask attributes; returns (rest (V, 3), ImageDisplacement)."""
    xy = layout.rest_xy(centre_xy)
    co = np.zeros((xy.shape[0], 3), dtype=np.float32)
    co[:, :2] = xy
    _vector_attr(mesh, REST_ATTR, co)
    masks = horizon.cascade_masks(ocean.bands, layout.vertex_spacing())
    blend = horizon.blend_weights(ocean, xy)
    for c, (cw, sw, gx, gy) in blend.items():
        _vector_attr(mesh, cascade_textures.BLEND_ATTR.format(c), np.stack([cw, sw, masks[c]], -1))
        _vector_attr(mesh, cascade_textures.GRAD_ATTR.format(c), np.stack([gx, gy, 0 * gx], -1))
    return co, cascade_images.ImageDisplacement(ocean, xy, masks, blend)


def _drop_legacy_modifier(obj):
    """Files saved before the displacement moved to numpy carry the Geometry Nodes modifier that
    did it; kept, it would displace the surface a second time."""
    md = obj.modifiers.get(LEGACY_MODIFIER)
    if md is not None and md.type == "NODES":
        group = md.node_group
        obj.modifiers.remove(md)
        if group is not None and group.users == 0:
            bpy.data.node_groups.remove(group)


def _far_sea(obj, hidden):
    for child in obj.children:
        if child.get(HORIZON_TAG):
            child.hide_render = child.hide_viewport = hidden


def update(obj, scene, state, engine_key, engine, t, force, render):
    """Bring obj's horizon mesh, images and shading to time t. True if anything was written."""
    s = obj.ocean_gerstner
    h = getattr(state, "horizon", None)
    if h is None:
        h = state.horizon = HorizonState()
    ocean = engine.ocean
    eye_xy, height, h.follows = viewpoint(obj, scene, render)
    mesh = obj.data
    layout_key = (engine_key, _quantised_reach(height, s.horizon_distance))
    rebuilt = h.layout_key != layout_key or len(mesh.vertices) != (
        h.layout.vertex_count if h.layout else -1
    )
    if rebuilt:
        h.layout = horizon.Layout(finest_spacing(ocean), layout_key[1])
        _build_topology(mesh, h.layout)
        h.layout_key, h.centres = layout_key, None
    centres = h.layout.centres(eye_xy)
    moved = h.centres is None or not np.array_equal(centres, h.centres)
    if moved:
        h.rest, h.displacement = _write_rest(mesh, h.layout, eye_xy, ocean)
        h.centres = centres
    if h.frames is None or h.frames.ocean is not ocean:
        h.frames = cascade_images.ImageFrames(ocean)
    image_key = (engine_key, t)
    images = force or moved or h.image_key != image_key
    if images:
        frame = h.frames(t)
        cascade_textures.write_images(obj, frame, h.frames.detail)
        co = h.displacement(frame)
        co += h.rest
        mesh.attributes["position"].data.foreach_set("vector", co.reshape(-1))
        mesh.update()
        h.image_key = image_key
    width = scene.render.resolution_x * scene.render.resolution_percentage // 100
    shading_key = (engine_key, scene.camera, width, s.foam_enabled)
    shading = h.shading_key != shading_key or not cascade_textures.attached(obj)
    if shading:
        # Foam covers Monahan's whitecap fraction at the sea's wind (no fixed threshold can:
        # core.cascades.CascadeOcean.whitecap_threshold); without foam the value is unused.
        threshold = ocean.whitecap_threshold() if s.foam_enabled else s.foam_threshold
        cascade_textures.attach(obj, ocean, scene.camera, width, threshold)
        _drop_legacy_modifier(obj)
        _far_sea(obj, hidden=True)
        h.shading_key = shading_key
    changed = rebuilt or moved or images or shading
    if changed:  # only then: a tag re-runs the depsgraph handler, which lands here again
        obj.update_tag()
    return changed


def release(obj):
    """Back to a per-vertex model: drop the cascade shading (cheap when there is nothing to
    drop)."""
    state = runtime.of(obj.data)
    if getattr(state, "horizon", None) is None and not cascade_textures.attached(obj):
        return
    cascade_textures.detach(obj)
    _far_sea(obj, hidden=False)
    state.horizon = None


def fit_camera(camera, cap):
    """Clip the camera at the reach of the sea it sees (the surface ends there)."""
    if camera is not None and camera.type == "CAMERA":
        reach = horizon.reach(camera.matrix_world.translation.z, cap)
        camera.data.clip_end = max(camera.data.clip_end, 1.05 * reach)


def follow_note(obj):
    h = getattr(runtime.of(obj.data), "horizon", None)
    return FOLLOW_NOTES[h.follows] if h is not None else ""


_refresh = None  # the updater's update_object(obj, scene), given at register()


def _poll():
    """Timer: re-centre the horizon of textured oceans when the viewport's eye has left a
    ring's snap cell."""
    scene = getattr(bpy.context, "scene", None)
    if runtime.flags.rendering or scene is None or _refresh is None:
        return POLL_INTERVAL
    for obj in ocean_objects(scene):
        h = getattr(runtime.of(obj.data), "horizon", None)
        if h is None or h.layout is None:
            continue
        eye_xy, _, _ = viewpoint(obj, scene, render=False)
        if not np.array_equal(h.layout.centres(eye_xy), h.centres):
            _refresh(obj, scene)
    return POLL_INTERVAL


def register(refresh):
    global _refresh
    _refresh = refresh
    if not bpy.app.timers.is_registered(_poll):
        bpy.app.timers.register(_poll, first_interval=POLL_INTERVAL, persistent=True)


def unregister():
    if bpy.app.timers.is_registered(_poll):
        bpy.app.timers.unregister(_poll)
