"""Operators: add an ocean (with camera, sun and sky), apply and save presets."""

import bpy
from bpy.props import BoolProperty, StringProperty

from .. import translate
from ..core import models
from . import floor, horizon_mesh, material, presets_io, scene_setup, shading, updater
from .oceans import active_ocean
from .properties import OceanSettings

# Operator arguments that override the preset's value of the same setting when given.
_OVERRIDES = (
    "model",
    "size",
    "vertex_resolution",
    "render_vertex_resolution",
    "resolution",
    "render_resolution",
    "wave_count",
    "wind_speed",
    "wind_direction",
    "seed",
    "tile_size",
    "choppiness",
    "cascade_count",
    "cascade_size",
    "horizon_distance",
    "foam_enabled",
    "add_floor",
)


def _preset_search(self, context, edit_text):
    return [name for name in sorted(presets_io.available()) if edit_text.lower() in name]


def _setting(name):
    """An operator property mirroring the setting `name` (same type, range, unit, tooltip)."""
    deferred = OceanSettings.__annotations__[name]
    keywords = {k: v for k, v in deferred.keywords.items() if k not in ("update", "options")}
    return deferred.function(**keywords, options={"SKIP_SAVE"})


class OCEAN_GERSTNER_OT_add(bpy.types.Operator):
    """Add an animated ocean plane (and a camera, sun and sky to render it)"""

    bl_idname = "ocean_gerstner.add"
    bl_label = "Ocean"
    bl_options = {"REGISTER", "UNDO"}

    preset: StringProperty(
        name="Preset",
        default="moderate_sea",
        search=_preset_search,
        description="Preset to start from (the arguments below override it)",
        options={"SKIP_SAVE"},
    )
    model: _setting("model")
    size: _setting("size")
    vertex_resolution: _setting("vertex_resolution")
    render_vertex_resolution: _setting("render_vertex_resolution")
    resolution: _setting("resolution")
    render_resolution: _setting("render_resolution")
    wave_count: _setting("wave_count")
    wind_speed: _setting("wind_speed")
    wind_direction: _setting("wind_direction")
    seed: _setting("seed")
    tile_size: _setting("tile_size")
    choppiness: _setting("choppiness")
    cascade_count: _setting("cascade_count")
    cascade_size: _setting("cascade_size")
    horizon_distance: _setting("horizon_distance")
    foam_enabled: _setting("foam_enabled")
    add_floor: _setting("add_floor")
    add_camera: BoolProperty(
        name="Camera",
        default=True,
        options={"SKIP_SAVE"},
        description="Add a camera looking across the sea",
    )
    add_sun: BoolProperty(
        name="Sun", default=True, options={"SKIP_SAVE"}, description="Add a sun lamp"
    )
    add_horizon: BoolProperty(
        name="Far Sea",
        default=True,
        options={"SKIP_SAVE"},
        description="Add flat sea around the plane, out to the horizon",
    )
    add_sky: BoolProperty(
        name="Sky",
        default=True,
        options={"SKIP_SAVE"},
        description="Give the scene a physical sky world",
    )

    def _values(self):
        """The new ocean's settings: the preset, then the arguments given; all validated."""
        path = presets_io.path_of(self.preset)
        values = presets_io.load(path, presets_io.default_values())
        where = "operator argument"
        for name in _OVERRIDES:
            if self.properties.is_property_set(name):
                values[name] = presets_io.check_value(name, getattr(self, name), where)
        presets_io.validate(values)
        return values

    def execute(self, context):
        try:
            values = self._values()
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        created = []
        scene = context.scene
        collection = context.collection or scene.collection
        world_before = scene.world
        camera_before = scene.camera
        try:
            obj = self._build(context, scene, collection, values, created)
        except Exception as exc:  # leave the scene as it was, whatever failed
            for block in reversed(created):
                _remove(block)
            scene.world = world_before
            scene.camera = camera_before
            self.report({"ERROR"}, f"could not add the ocean: {exc}")
            return {"CANCELLED"}
        summary = translate.engine_summary(obj.ocean_gerstner)
        self.report({"INFO"}, f"added {obj.name} ({summary}, preset {self.preset})")
        return {"FINISHED"}

    def _build(self, context, scene, collection, values, created):
        data = bpy.data.meshes.new("Ocean")
        created.append(data)
        obj = bpy.data.objects.new("Ocean", data)
        created.append(obj)
        obj.location = scene.cursor.location
        settings = obj.ocean_gerstner
        presets_io.apply_values(settings, values)
        settings.preset = self.preset
        settings.is_ocean = True
        group_existed = material.GROUP_NAME in bpy.data.node_groups
        mat = material.ensure_water_material(settings)  # new: the object has no material yet
        created.append(mat)
        if not group_existed:
            created.append(bpy.data.node_groups[material.GROUP_NAME])
        data.materials.append(mat)
        collection.objects.link(obj)
        if self.add_camera:
            cam = scene_setup.add_camera(scene, collection, values["size"])
            created += [cam.data, cam]
            horizon_mesh.fit_camera(cam, values["horizon_distance"])
        if self.add_sun:
            sun = scene_setup.add_sun(collection)
            created += [sun.data, sun]
        if self.add_sky:
            created.append(scene_setup.add_sky(scene))
        if self.add_horizon and not models.get(values["model"]).textured:  # it has its own
            horizon = scene_setup.add_horizon(obj, collection, mat)
            created += [horizon.data, horizon]
        scene.render.use_lock_interface = True  # renders read the mesh the handler writes
        shading.ensure(obj, scene, collection)
        sea_floor = floor.find_floor(obj)
        if sea_floor is not None:
            created += [
                sea_floor.data.materials[0],
                sea_floor.data,
                sea_floor,
                bpy.data.images[floor.caustic_image_name(obj)],
            ]
        updater.update_object(obj, scene, force=True, raise_errors=True)
        for other in context.view_layer.objects.selected:
            other.select_set(False)
        obj.select_set(True)
        context.view_layer.objects.active = obj
        return obj


def _remove(block):
    collection = {
        bpy.types.Object: bpy.data.objects,
        bpy.types.Mesh: bpy.data.meshes,
        bpy.types.Camera: bpy.data.cameras,
        bpy.types.Light: bpy.data.lights,
        bpy.types.World: bpy.data.worlds,
        bpy.types.Material: bpy.data.materials,
        bpy.types.Image: bpy.data.images,
        bpy.types.NodeTree: bpy.data.node_groups,
    }
    for kind, blocks in collection.items():
        if isinstance(block, kind):
            blocks.remove(block)
            return


class OCEAN_GERSTNER_OT_apply_preset(bpy.types.Operator):
    """Apply a preset to the active ocean"""

    bl_idname = "ocean_gerstner.apply_preset"
    bl_label = "Apply Ocean Preset"
    bl_options = {"REGISTER", "UNDO"}

    preset: StringProperty(name="Preset", search=_preset_search)

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def execute(self, context):
        obj = active_ocean(context)
        settings = obj.ocean_gerstner
        before, preset_before = presets_io.settings_values(settings), settings.preset
        try:
            presets_io.apply(settings, self.preset)
        except ValueError as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        try:
            shading.ensure(obj, context.scene)
        except Exception as exc:  # whatever failed, the ocean keeps the settings it had
            presets_io.apply_values(settings, before)
            settings.preset = preset_before
            self.report({"ERROR"}, f"could not apply preset {self.preset}: {exc}")
            return {"CANCELLED"}
        updater.update_object(obj, context.scene, force=True)
        self.report({"INFO"}, f"applied preset {self.preset} to {obj.name}")
        return {"FINISHED"}


class OCEAN_GERSTNER_OT_save_preset(bpy.types.Operator):
    """Save the active ocean's settings as a user preset"""

    bl_idname = "ocean_gerstner.save_preset"
    bl_label = "Save Ocean Preset"

    preset: StringProperty(
        name="Name", description="File name of the preset (letters, digits, _ -)"
    )
    description: StringProperty(name="Description")

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def invoke(self, context, event):
        return context.window_manager.invoke_props_dialog(self)

    def execute(self, context):
        obj = active_ocean(context)
        try:
            path = presets_io.save(obj.ocean_gerstner, self.preset, self.description)
        except (ValueError, OSError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        self.report({"INFO"}, f"saved preset {self.preset} to {path}")
        return {"FINISHED"}


def menu_add(self, context):
    self.layout.operator(OCEAN_GERSTNER_OT_add.bl_idname, text="Ocean", icon="MOD_OCEAN")


CLASSES = (OCEAN_GERSTNER_OT_add, OCEAN_GERSTNER_OT_apply_preset, OCEAN_GERSTNER_OT_save_preset)
