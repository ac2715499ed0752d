"""The Python-driven geometry: persistent handlers that write each ocean's surface per frame.

update_object() is the one per-object step (frame change, render start/end, setting edits);
it never raises and never calls bpy.ops. Geometry depends only on (settings, time), never on
which frames came before, so any frame can be rendered alone.
"""

import bpy
import numpy as np

from .. import translate
from . import animation, floor, horizon_mesh, material, osl, runtime, sun, textures
from . import mesh as ocean_mesh
from .oceans import ocean_objects

# Extensions that add to an ocean's surface before it is written (wakes.py). Each is
# hook(obj, scene, t) -> None (nothing to add) or (key, add): `key` (hashable) is what the
# addition depends on besides t (a new key rewrites the frame); add(rest, positions, normals,
# foam) edits the float32 positions and normals (M, 3) in place and returns the foam (M,) to
# write (never editing the one it is given). Hooks never raise.
SURFACE_HOOKS = []


def rendering():
    """True between render_init and render_complete/cancel: use the render resolutions."""
    return runtime.flags.rendering


def _set_error(settings, message):
    if settings.last_error != message:  # writing only on change avoids needless depsgraph tags
        settings.last_error = message


def update_object(obj, scene, force=False, raise_errors=False):
    """Evaluate obj's engine at the scene time and write its mesh. Returns True if written.
    Errors (e.g. the core refusing a parameter) are stored in settings.last_error (and raised
    with raise_errors, for the operator to undo its work)."""
    settings = obj.ocean_gerstner
    try:
        written = _update(obj, scene, force)
    except (ValueError, RuntimeError, MemoryError) as exc:
        if raise_errors:
            raise
        _set_error(settings, f"{obj.name}: {exc}")
        print(f"ocean_gerstner: {obj.name}: {exc}")
        return False
    _set_error(settings, "")
    return written


def scene_time(scene, settings):
    """Ocean time in seconds at the scene's current (sub)frame."""
    fps = scene.render.fps / scene.render.fps_base
    return translate.ocean_time(scene.frame_current_final, fps, settings)


def _update(obj, scene, force):
    s = obj.ocean_gerstner
    if s.playback == "BAKED":  # Geometry Nodes play the bake (blender/playback.py)
        return False
    render = rendering()
    n = translate.vertex_count(s, render)
    size = s.size
    model = translate.model_of(s)
    state = runtime.of(obj.data)  # this ocean's engines, prepared points and last write
    engine_key, engine = state.engine(model, translate.engine_detail(s, render), s.steepness)
    state.shown = render, engine
    t = scene_time(scene, s)
    translate.check_loop(s, scene.render.fps / scene.render.fps_base)
    if model.textured:  # drawn from images on the horizon mesh
        return horizon_mesh.update(obj, scene, state, engine_key, engine, t, force, render)
    horizon_mesh.release(obj)
    data = obj.data
    foam_cfg = translate.foam_settings(s)
    caustics = floor.caustics_wanted(obj, render)
    # What the images depend on beyond (engine, t): the floor's depth and the sun's direction.
    sun_dir = sun.scene_sun(scene) if caustics else None
    caustic_cfg = (s.floor_depth, tuple(sun_dir)) if caustics else None
    foam_image = s.foam_image and foam_cfg is not None and model.tiled
    additions = [a for a in (hook(obj, scene, t) for hook in SURFACE_HOOKS) if a is not None]
    added = tuple(key for key, _ in additions)
    written = (engine_key, t, size, n, foam_cfg, caustic_cfg, foam_image, added)
    grid_changed = ocean_mesh.ensure_grid(data, size, n)
    if not (force or grid_changed) and state.written == written:
        return False
    prepared_key = (size, n, engine_key, foam_cfg)
    if grid_changed or state.prepared_key != prepared_key:
        state.prepare(prepared_key, engine, ocean_mesh.rest_xy(size, n), foam_cfg)

    result = engine.evaluate(
        state.prepared, t, state.foam, jacobian=caustics, tile=caustics or foam_image, reuse=True
    )
    if caustics:
        floor.update_caustics(obj, sun_dir, result, n)
    positions = result.get("position")
    if positions is None:  # a fresh float32 displacement: turn it into positions in place
        positions = np.add(result["displacement"], state.rest, out=result["displacement"])
    foam = result["foam"]
    for _, add in additions:
        foam = add(state.rest, positions, result["normal"], foam)  # wake foam needs the sea's
    if foam is None:  # no foam: zeros, written once per prepared mesh
        foam = None if state.foam_zeroed else state.no_foam
        state.foam_zeroed = True
    else:
        state.foam_zeroed = False
    ocean_mesh.write(data, positions, result["normal"], foam)
    if material.is_water_material(obj.active_material):
        osl.set_time(obj.active_material, t)
    if foam_image:
        textures.update_foam_image(textures.foam_image_name(obj), result["tile"]["foam"])
    state.written = written
    return True


def _visible(obj, render):
    """Objects hidden from what is being drawn are not updated for it."""
    if render:
        return not obj.hide_render
    try:
        return not obj.hide_viewport and obj.visible_get()
    except RuntimeError:  # no view layer to ask (e.g. during file load)
        return not obj.hide_viewport


def update_scene(scene, force=False):
    render = rendering()
    for obj in ocean_objects(scene):
        if _visible(obj, render):
            update_object(obj, scene, force)


def settings_changed(obj, scene):
    """Property update callback target: re-evaluate one object now (unless suspended)."""
    if runtime.flags.suspended or scene is None or not obj.ocean_gerstner.is_ocean:
        return
    update_object(obj, scene)


@bpy.app.handlers.persistent
def on_frame_change(scene, depsgraph=None):
    try:
        update_scene(scene)
    finally:  # the frame change's shared F-curve reads end with it (blender/animation.py)
        animation.end_frame()


@bpy.app.handlers.persistent
def on_depsgraph_update(scene, *_args):
    # Catches what no frame change announces (an ocean unhidden, a sun turned); cheap when
    # nothing changed, since update_object skips unchanged (settings, time) states.
    update_scene(scene)


@bpy.app.handlers.persistent
def on_load_post(*_args):
    # session_uids and data-blocks are new after a load: start afresh, and make sure renders
    # from the command line (blender -b file.blend -a) do not block the UI thread's data.
    runtime.clear()
    runtime.flags.rendering = False
    for scene in bpy.data.scenes:
        if ocean_objects(scene):
            scene.render.use_lock_interface = True
            update_scene(scene, force=True)


@bpy.app.handlers.persistent
def on_undo_redo(scene, *_args):
    # Undo restores older mesh data under the same session_uid: the skip record is stale.
    runtime.clear()
    update_scene(scene, force=True)


@bpy.app.handlers.persistent
def on_render_init(scene, *_args):
    runtime.flags.rendering = True
    # The engine or shading system may have changed since the material was last built.
    for obj in ocean_objects(scene):
        if material.is_water_material(obj.active_material):
            osl.apply(obj.active_material, obj.ocean_gerstner, scene)
    update_scene(scene)


@bpy.app.handlers.persistent
def on_render_end(scene, *_args):
    runtime.flags.rendering = False
    update_scene(scene)


HANDLERS = (
    ("frame_change_post", on_frame_change),
    ("depsgraph_update_post", on_depsgraph_update),
    ("load_post", on_load_post),
    ("undo_post", on_undo_redo),
    ("redo_post", on_undo_redo),
    ("render_init", on_render_init),
    ("render_complete", on_render_end),
    ("render_cancel", on_render_end),
)


def register():
    horizon_mesh.register(update_object)
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)


def unregister():
    horizon_mesh.unregister()
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while fn in handlers:
            handlers.remove(fn)
    runtime.clear()
