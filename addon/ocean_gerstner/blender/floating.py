"""Objects floating on an ocean: settings `obj.ocean_float`, the pose per frame, its handler.

A floating object keeps its own location and rotation (keyframed or not: they steer it); the sea
lifts and tilts it through its delta transform, which only this module writes. The pose at a
frame is core.buoyancy.float_poses of that frame's scene time, with the object's path read from
its F-curves (animation.Track), so a frame renders the same pose alone or in sequence; it is
set before the frame is evaluated (frame_change_pre). Whole frames are posed POSE_BLOCK at a
time and kept while what they depend on stays (`poses`): a frame of playback then mostly checks
that and writes the kept pose. Blender composes delta rotations after
the object's own (world = R_delta·R_own), so R_delta is the tilt the water gives:
R_delta = pose.matrix·Rz(heading)ᵀ.
"""

import functools
import math
import struct
from typing import NamedTuple

import bpy
import numpy as np
from bpy.props import (
    BoolProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    PointerProperty,
    StringProperty,
)
from mathutils import Euler, Matrix

from ..core import buoyancy
from . import animation, surface
from .oceans import is_ocean
from .panels import PropertiesPanel, SidebarPanel

RESPONSE_SAMPLES = 16  # lattice planes over the response's window (Δ = 8τ/16, whole frames)
POSE_BLOCK = 8  # whole frames posed together (aligned: frames b·8 .. b·8 + 7)
_CACHE_SIZE = 4096  # planes (3 floats) and poses (~0.4 kB) kept per floating object
# object session_uid -> [what its planes depend on, {lattice index: plane}, what its poses
# depend on besides, {frame: FloatFrame}]
_caches_of = {}
_FLOAT3 = struct.Struct("3f")
NO_OCEAN = "its ocean was deleted or is not set: not floating (pick an ocean)"


def _changed(self, context):
    if context is not None and context.scene is not None:
        apply(self.id_data, context.scene)


def _ocean_poll(self, obj):
    return is_ocean(obj)


class FloatSettings(bpy.types.PropertyGroup):
    enabled: BoolProperty(
        name="Float",
        description="Ride the ocean's surface (heave, pitch and roll) every frame",
        default=False,
        update=_changed,
    )
    ocean: PointerProperty(
        name="Ocean",
        type=bpy.types.Object,
        poll=_ocean_poll,
        update=_changed,
        description="The ocean this object floats on (and leaves its wake in)",
    )
    draft: FloatProperty(
        name="Draft",
        description="How far the object's origin sits below the water plane under it",
        default=0.0,
        min=-buoyancy.MAX_SIZE,
        max=buoyancy.MAX_SIZE,
        unit="LENGTH",
        update=_changed,
    )
    hull_size: FloatVectorProperty(
        name="Hull Footprint",
        description="Length (along local X) and width of the footprint sampled at its four "
        "corners and centre",
        size=2,
        default=(1.0, 1.0),
        min=1e-3,
        max=buoyancy.MAX_SIZE,
        unit="LENGTH",
        update=_changed,
    )
    hull_centre: FloatVectorProperty(
        name="Footprint Centre",
        description="Centre of the footprint in the object's local X, Y",
        size=2,
        default=(0.0, 0.0),
        min=-buoyancy.MAX_SIZE,
        max=buoyancy.MAX_SIZE,
        unit="LENGTH",
        update=_changed,
    )
    response_time: FloatProperty(
        name="Response",
        description="Time constant of a critically damped follow of the water (0 = rigidly "
        "on the surface; larger: slower, smaller heave, pitch and roll)",
        default=0.3,
        min=0.0,
        max=buoyancy.MAX_RESPONSE_TIME,
        unit="TIME_ABSOLUTE",
        update=_changed,
    )
    lock_heading: BoolProperty(
        name="Lock Heading",
        description="Keep the compass heading the object's own rotation gives (else it tilts "
        "by the shortest rotation, its heading drifting slightly)",
        default=True,
        update=_changed,
    )
    wake: BoolProperty(
        name="Wake",
        description="Leave a Kelvin wake, bow wave and foam trail in the ocean as it moves",
        default=False,
    )
    wake_radius: FloatProperty(
        name="Wake Radius",
        description="Radius of the pressure patch that makes the wake (about half the beam)",
        default=1.0,
        min=0.05,
        max=1e3,
        unit="LENGTH",
    )
    wake_depth: FloatProperty(
        name="Wake Depth",
        description="Depression the hull presses into the water (sets the wake's height)",
        default=0.3,
        min=0.0,
        max=10.0,
        unit="LENGTH",
    )
    wake_history: FloatProperty(
        name="Wake History",
        description="How long the wake behind the object lives (s): cost grows with it",
        default=8.0,
        min=1.0,
        max=120.0,
        unit="TIME_ABSOLUTE",
    )
    # The frames the wake's path covers (its history before the first), pinned when the wake is
    # switched on, not read from the scene's range: a render of a few frames sees the same wake.
    wake_frame_start: IntProperty(
        name="Wake Start",
        description="First frame of the path the wake is made from (the object has been under "
        "way for Wake History before it)",
        default=1,
    )
    wake_frame_end: IntProperty(
        name="End", description="Last frame of the path the wake is made from", default=250
    )
    last_error: StringProperty(name="Last Error", default="", options={"SKIP_SAVE"})


def floaters(scene):
    return [o for o in scene.objects if o.ocean_float.enabled]


def hull_of(settings):
    return _hull(*settings.hull_size, settings.draft, tuple(settings.hull_centre))


@functools.lru_cache(maxsize=64)  # a frame's hull is the last one's: checked once
def _hull(length, width, draft, centre):
    return buoyancy.Hull.box(length, width, draft, centre)


def footprint(obj):
    """(length, width, centre (x, y)) of obj's bounding-box footprint in scaled local units, or
    ValueError naming what is wrong."""
    if obj.type != "MESH" or len(obj.data.vertices) == 0:
        raise ValueError(f"{obj.name} has no mesh to float (its footprint is the mesh's)")
    box = np.array([tuple(c) for c in obj.bound_box]) * np.array(obj.scale)
    lo, hi = box.min(axis=0), box.max(axis=0)
    size = hi[:2] - lo[:2]
    if not np.all(size > 1e-6):
        raise ValueError(
            f"{obj.name} has a zero-size footprint ({size[0]:g} × {size[1]:g} m): nothing to "
            "rest on the water"
        )
    return float(size[0]), float(size[1]), tuple((lo[:2] + hi[:2]) / 2)


class FloatFrame(NamedTuple):
    """A floating object at one frame, world axes: `location` (3,) of its origin, `rotation`
    (3, 3) its orientation, `own_location` (3,) where its own transform puts it and `tilt`
    (3, 3) the rotation the water adds to its own (rotation = tilt·own rotation)."""

    location: np.ndarray
    rotation: np.ndarray
    own_location: np.ndarray
    tilt: np.ndarray


def poses(obj, scene, frames, shown=False):
    """FloatFrame of floating `obj` at each frame, as core.buoyancy.float_poses gives it.
    ValueError if it cannot float (no ocean, a tilted ocean, bad settings). Poses are kept
    while what they depend on stays; a whole frame not kept is posed with the rest of its
    aligned POSE_BLOCK (one solve for their planes): a frame's pose is its own either way.
    `shown`: on the sea the ocean's last update evaluated when it is the current one
    (surface.shown_surface: the frame handler's case)."""
    s = obj.ocean_float
    if s.ocean is None or not is_ocean(s.ocean):
        raise ValueError(NO_OCEAN)
    if obj.rotation_mode != "XYZ":
        raise ValueError(f"rotation mode {obj.rotation_mode}: floating needs XYZ Euler")
    if obj.parent is not None:
        raise ValueError("it has a parent: floating objects must be unparented")
    local = surface.shown_surface(s.ocean) if shown else None
    world = surface.world_surface(s.ocean, scene, local=local)
    fps = animation.fps(scene)
    track = animation.track(obj)
    tau, step = response(s.response_time, fps)
    planes, kept = _caches(obj, world, track, fps, step, tau)
    frames = [float(f) for f in frames]
    missing = set()
    for frame in frames:
        if frame not in kept:
            whole = frame.is_integer()
            block = math.floor(frame / POSE_BLOCK) * POSE_BLOCK if whole else None
            missing.update(range(block, block + POSE_BLOCK) if whole else [frame])
    if missing:
        todo = sorted(float(f) for f in missing)
        at = functools.lru_cache(maxsize=None)(lambda t: track.values(t * fps))  # both ask
        found = buoyancy.float_poses(
            world,
            hull_of(s),
            [f / fps for f in todo],
            position=lambda t: at(t)[0][:2],
            heading=lambda t: float(at(t)[1][2]),
            lock_heading=s.lock_heading,
            response_time=tau,
            time_step=step,
            plane_cache=planes,
        )
        for frame, pose in zip(todo, found, strict=True):
            own_location, own_euler = track.values(frame)
            own_rotation = np.array(Euler(tuple(own_euler), "XYZ").to_matrix())
            tilt = pose.matrix @ animation.rotation_z(own_euler[2]).T
            location = pose.location + np.array([0.0, 0.0, world.base])
            kept[frame] = FloatFrame(location, tilt @ own_rotation, own_location, tilt)
    return [kept[f] for f in frames]


def response(response_time, fps):
    """(response time τ, lattice step in seconds or None) of the convolution: its planes fitted
    every whole number of frames, about RESPONSE_SAMPLES of them over its window, so that
    consecutive frames share all but the newest (core.buoyancy.float_poses)."""
    if response_time == 0:
        return 0.0, None
    span = buoyancy.RESPONSE_WINDOW * response_time * fps  # frames the convolution covers
    return float(response_time), max(1, round(span / RESPONSE_SAMPLES)) / fps


def _caches(obj, world, track, fps, step, tau):
    """(planes {lattice index: plane}, poses {frame: FloatFrame}) of `obj`: the planes kept
    while its sea, path, footprint and step stay the same, the poses while those and its
    draft, heading lock and response do too (both emptied when they outgrow _CACHE_SIZE)."""
    s = obj.ocean_float
    planes_depend = (
        world,  # a new one for a new surface, transform or clock; held, so never reused
        fps,
        step,
        track.signature(),
        (tuple(s.hull_size), tuple(s.hull_centre)),
    )
    poses_depend = (s.draft, s.lock_heading, tau)
    entry = _caches_of.get(obj.session_uid)
    if entry is None or entry[0] != planes_depend or len(entry[1]) > _CACHE_SIZE:
        entry = _caches_of[obj.session_uid] = [planes_depend, {}, poses_depend, {}]
    if entry[2] != poses_depend or len(entry[3]) > _CACHE_SIZE:
        entry[2:] = [poses_depend, {}]
    return entry[1], entry[3]


def _euler(matrix, compatible=None):
    m = Matrix(np.asarray(matrix).tolist())
    return m.to_euler("XYZ", compatible) if compatible is not None else m.to_euler("XYZ")


def _write(obj, location, euler):
    """Set the delta transform where it differs (each write tags the depsgraph). Compared as
    the float32 Blender stores, in plain Python (a frame's few values: numpy calls cost more)."""
    new_loc = _FLOAT3.unpack(_FLOAT3.pack(*(float(v) for v in location)))
    new_rot = _FLOAT3.unpack(_FLOAT3.pack(*(float(v) for v in euler)))
    if tuple(obj.delta_location) != new_loc:
        obj.delta_location = new_loc
    if tuple(obj.delta_rotation_euler) != new_rot:
        obj.delta_rotation_euler = new_rot


def _set_error(settings, message):
    if settings.last_error != message:
        settings.last_error = message


def stop(obj):
    """Back to the object's own transform."""
    _write(obj, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def apply(obj, scene):
    """Pose `obj` for the scene's current frame (or return it to its own transform when it does
    not float). Errors stop the float and land in last_error."""
    s = obj.ocean_float
    if not s.enabled:
        stop(obj)
        _set_error(s, "")
        return
    try:
        (pose,) = poses(obj, scene, [scene.frame_current_final], shown=True)
    except (ValueError, RuntimeError, MemoryError, NotImplementedError) as exc:
        stop(obj)
        _set_error(s, f"{obj.name}: {exc}")
        return
    _write(obj, pose.location - pose.own_location, _euler(pose.tilt))
    _set_error(s, "")


def update_scene(scene):
    for obj in floaters(scene):
        try:
            apply(obj, scene)
        except Exception as exc:  # a handler must never raise: report it on the object
            _set_error(obj.ocean_float, f"{obj.name}: {exc}")
            print(f"ocean_gerstner: floating {obj.name}: {exc}")


@bpy.app.handlers.persistent
def on_frame_change(scene, depsgraph=None):
    # frame_change_pre: the pose needs nothing the frame's evaluation makes (the F-curves and the
    # engine are read directly), and set before it, the frame's depsgraph (a render's too) sees
    # it. Set in frame_change_post, the first render of a process drew the poses stale. The
    # frame's F-curve reads are shared with its wakes until the updater's handler ends it.
    animation.begin_frame()
    update_scene(scene)


@bpy.app.handlers.persistent
def on_load_post(*_args):
    # session_uids are new; a file may hold floaters whose ocean is gone: they stop, saying why.
    _caches_of.clear()
    surface.forget()
    for scene in bpy.data.scenes:
        update_scene(scene)


@bpy.app.handlers.persistent
def on_render_change(scene, *_args):
    # Renders evaluate the ocean's render engine (the updater switches first): pose on it.
    update_scene(scene)


HANDLERS = (
    ("frame_change_pre", on_frame_change),
    ("load_post", on_load_post),
    ("render_init", on_render_change),
    ("render_complete", on_render_change),
    ("render_cancel", on_render_change),
)


def _target_ocean(context):
    """The active object if it is an ocean, else the scene's only ocean, else None."""
    if is_ocean(context.object):
        return context.object
    oceans = [o for o in context.scene.objects if is_ocean(o)]
    return oceans[0] if len(oceans) == 1 else None


class OCEAN_GERSTNER_OT_float(bpy.types.Operator):
    """Make the selected objects float on the ocean (the active object if it is one, else the
    scene's ocean): their footprint rides the waves every frame"""

    bl_idname = "ocean_gerstner.float"
    bl_label = "Float on Ocean"
    bl_options = {"REGISTER", "UNDO"}

    wake: BoolProperty(
        name="Wake",
        default=False,
        description="Also leave a wake as they move",
        options={"SKIP_SAVE"},
    )

    def execute(self, context):
        ocean = _target_ocean(context)
        if ocean is None:
            self.report({"ERROR"}, "no ocean: make an ocean active, or have exactly one")
            return {"CANCELLED"}
        objs = [o for o in context.selected_objects if not is_ocean(o)]
        if not objs:
            self.report({"ERROR"}, "select the objects to float (besides the ocean)")
            return {"CANCELLED"}
        try:  # every object is checked before any is changed
            prints = {o.name: footprint(o) for o in objs}
            for o in objs:
                if o.rotation_mode != "XYZ" or o.parent is not None:
                    raise ValueError(f"{o.name}: floating needs XYZ Euler rotation, no parent")
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        for o in objs:
            length, width, centre = prints[o.name]
            s = o.ocean_float
            s.ocean = ocean
            s.hull_size, s.hull_centre = (length, width), centre
            s.wake_radius = width / 2
            s.wake_frame_start = context.scene.frame_start
            s.wake_frame_end = context.scene.frame_end
            s.wake = self.wake
            s.enabled = True
            apply(o, context.scene)
        self.report({"INFO"}, f"{len(objs)} object(s) float on {ocean.name}")
        return {"FINISHED"}


class OCEAN_GERSTNER_OT_float_bake(bpy.types.Operator):
    """Write the floating motion of the selected objects as location and rotation keyframes
    over the scene's frame range, and switch their live float off (renders with stock
    Blender)"""

    bl_idname = "ocean_gerstner.float_bake"
    bl_label = "Bake Float to Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        objs = [o for o in context.selected_objects if o.ocean_float.enabled]
        if not objs:
            self.report({"ERROR"}, "select floating objects to bake")
            return {"CANCELLED"}
        frames = range(scene.frame_start, scene.frame_end + 1)
        try:  # all poses first: a failure changes nothing
            motion = {o.name: poses(o, scene, frames) for o in objs}
        except (ValueError, RuntimeError, MemoryError) as exc:
            self.report({"ERROR"}, f"could not bake: {exc}")
            return {"CANCELLED"}
        for o in objs:
            o.ocean_float.enabled = False  # also zeroes the delta transform
            euler = None
            for frame, pose in zip(frames, motion[o.name], strict=True):
                euler = _euler(pose.rotation, euler)  # continuous angles: no flips between keys
                o.location, o.rotation_euler = pose.location.tolist(), euler
                o.keyframe_insert("location", frame=frame)
                o.keyframe_insert("rotation_euler", frame=frame)
        scene.frame_set(scene.frame_current)
        self.report({"INFO"}, f"baked {len(objs)} object(s) over frames {frames[0]}-{frames[-1]}")
        return {"FINISHED"}


class _FloatPanel:
    bl_label = "Floating"

    @classmethod
    def poll(cls, context):
        return context.object is not None and not is_ocean(context.object)

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        s = context.object.ocean_float
        if s.last_error:
            box = layout.box()
            box.alert = True
            box.label(text=s.last_error, icon="ERROR")
        if not s.enabled and s.ocean is None:
            layout.operator(OCEAN_GERSTNER_OT_float.bl_idname, icon="MOD_OCEAN")
            return
        layout.prop(s, "enabled")
        col = layout.column()
        col.prop(s, "ocean")
        col.prop(s, "draft")
        col.prop(s, "hull_size")
        col.prop(s, "hull_centre")
        col.prop(s, "response_time")
        col.prop(s, "lock_heading")
        layout.operator(OCEAN_GERSTNER_OT_float_bake.bl_idname, icon="KEYINGSET")
        layout.prop(s, "wake")
        col = layout.column()
        col.enabled = s.wake
        for name in ("wake_radius", "wake_depth", "wake_history"):
            col.prop(s, name)
        row = col.row(align=True)
        row.prop(s, "wake_frame_start")
        row.prop(s, "wake_frame_end")


class OCEAN_GERSTNER_PT_float_object(PropertiesPanel, _FloatPanel, bpy.types.Panel):
    bl_idname = "OCEAN_GERSTNER_PT_float_object"


class OCEAN_GERSTNER_PT_float_sidebar(SidebarPanel, _FloatPanel, bpy.types.Panel):
    bl_idname = "OCEAN_GERSTNER_PT_float_sidebar"


def menu_float(self, context):
    self.layout.operator(OCEAN_GERSTNER_OT_float.bl_idname, icon="MOD_OCEAN")


CLASSES = (
    OCEAN_GERSTNER_OT_float,
    OCEAN_GERSTNER_OT_float_bake,
    OCEAN_GERSTNER_PT_float_object,
    OCEAN_GERSTNER_PT_float_sidebar,
)


def register():
    """The settings and the Object menu entry (the classes are in CLASSES)."""
    bpy.utils.register_class(FloatSettings)
    bpy.types.Object.ocean_float = PointerProperty(type=FloatSettings)
    bpy.types.VIEW3D_MT_object.append(menu_float)


def unregister():
    _caches_of.clear()
    surface.forget()
    bpy.types.VIEW3D_MT_object.remove(menu_float)
    del bpy.types.Object.ocean_float
    bpy.utils.unregister_class(FloatSettings)


def register_handlers():
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        if fn not in handlers:
            handlers.append(fn)


def unregister_handlers():
    for name, fn in HANDLERS:
        handlers = getattr(bpy.app.handlers, name)
        while fn in handlers:
            handlers.remove(fn)
