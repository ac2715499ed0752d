"""The Ocean panels: 3D View sidebar (N ▸ Ocean) and Object properties, same contents."""

import bpy

from .. import translate
from . import horizon_mesh, presets_io
from .oceans import active_ocean


class OCEAN_GERSTNER_MT_presets(bpy.types.Menu):
    bl_idname = "OCEAN_GERSTNER_MT_presets"
    bl_label = "Ocean Presets"

    def draw(self, context):
        layout = self.layout
        for name in sorted(presets_io.available()):
            layout.operator(
                "ocean_gerstner.apply_preset", text=name.replace("_", " ").title()
            ).preset = name
        layout.separator()
        layout.operator("ocean_gerstner.save_preset", icon="ADD")


class _Main:
    bl_label = "Ocean"

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        layout.use_property_decorate = False
        obj = active_ocean(context)
        if obj is None:
            layout.operator("ocean_gerstner.add", icon="MOD_OCEAN")
            return
        s = obj.ocean_gerstner
        if s.last_error:
            box = layout.box()
            box.alert = True
            box.label(text=s.last_error, icon="ERROR")
        layout.menu(OCEAN_GERSTNER_MT_presets.bl_idname, text=s.preset or "Presets", icon="PRESET")
        layout.prop(s, "model")
        reads = translate.model_of(s).settings
        col = layout.column()
        col.enabled = "spectrum" in reads  # the report's waves are fixed constants
        col.prop(s, "spectrum")
        col.prop(s, "wind_speed")
        col.prop(s, "wind_direction")
        sub = col.column()
        sub.enabled = s.spectrum in {"jonswap", "tma"}
        sub.prop(s, "fetch")
        sub.prop(s, "jonswap_normalisation")
        row = col.row(heading="Depth")
        row.prop(s, "use_finite_depth", text="")
        sub = row.row()
        sub.enabled = s.use_finite_depth
        sub.prop(s, "depth", text="")
        col.prop(s, "spreading")
        col.prop(s, "swell")
        col.prop(s, "seed")
        for name in ("choppiness", "tile_size", "cascade_count", "cascade_size"):
            if name in reads:
                col.prop(s, name)
        if "tolerance" in reads:
            row = col.row(heading="Auto Detail")
            row.prop(s, "use_tolerance", text="")
            sub = row.row()
            sub.enabled = s.use_tolerance
            sub.prop(s, "tolerance", text="")
        sub = col.column()
        sub.enabled = not s.use_tolerance  # Auto Detail chooses these
        if "resolution" in reads:
            sub.prop(s, "resolution", text="Resolution Viewport")
            row = sub.row()
            row.enabled = translate.model_of(s).finer_render  # FFT Cascades: the viewport's
            row.prop(s, "render_resolution", text="Render")
        if "wave_count" in reads:
            sub.prop(s, "wave_count")
        if "steepness" in reads:
            col.prop(s, "steepness")
        _draw_detail(col, s)
        if translate.model_of(s).textured:  # the horizon mesh replaces the plane
            col = layout.column(align=True)
            col.prop(s, "horizon_distance")
            note = horizon_mesh.follow_note(obj)
            if note:
                col.label(text=note, icon="VIEW_CAMERA")
        col = layout.column(align=True)
        col.prop(s, "size")
        col.prop(s, "vertex_resolution", text="Vertices Viewport")
        col.prop(s, "render_vertex_resolution", text="Render")
        col = layout.column(align=True)
        col.prop(s, "time_offset")
        col.prop(s, "time_speed")
        row = col.row(align=True)
        row.prop(s, "loop_period", text="Loop")
        row.prop(s, "loop_frames", text="Frames")


def _draw_detail(layout, settings):
    """What the engine evaluates after level of detail, for viewport and render."""
    model = translate.model_of(settings)
    for render, label in ((False, "Viewport"), (True, "Render")):
        try:
            text = model.describe(translate.engine_detail(settings, render))
        except ValueError:
            return  # the error box above says why
        if text:
            layout.label(text=f"{label}: {text}", icon="INFO")


class _Foam:
    bl_label = "Foam"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def draw_header(self, context):
        self.layout.prop(active_ocean(context).ocean_gerstner, "foam_enabled", text="")

    def draw(self, context):
        s = active_ocean(context).ocean_gerstner
        layout = self.layout
        layout.use_property_split = True
        layout.enabled = s.foam_enabled
        textured = translate.model_of(s).textured
        row = layout.row()
        row.enabled = not textured  # FFT Cascades take their threshold from the wind
        row.prop(s, "foam_threshold")
        if textured:
            layout.label(text="Threshold from the wind: Monahan's whitecap coverage")
        layout.prop(s, "foam_decay_time")
        col = layout.column()
        col.enabled = translate.model_of(s).tiled  # the tile's foam is what the image holds
        col.prop(s, "foam_image")


class _Shading:
    bl_label = "Shading"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def draw(self, context):
        s = active_ocean(context).ocean_gerstner
        layout = self.layout
        layout.use_property_split = True
        for name in (
            "water_color",
            "roughness",
            "fresnel_mode",
            "absorption_distance",
            "use_osl",
            "add_floor",
        ):
            layout.prop(s, name)
        col = layout.column()
        col.enabled = s.add_floor
        col.prop(s, "floor_depth")
        col.prop(s, "caustics_enabled")


class SidebarPanel:
    """Where every ocean panel appears twice: the 3D view's sidebar (its Ocean tab) ..."""

    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Ocean"


class PropertiesPanel:
    """... and the Properties editor's Object tab."""

    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "object"


class OCEAN_GERSTNER_PT_sidebar(SidebarPanel, _Main, bpy.types.Panel):
    bl_idname = "OCEAN_GERSTNER_PT_sidebar"


class OCEAN_GERSTNER_PT_sidebar_foam(SidebarPanel, _Foam, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_sidebar"


class OCEAN_GERSTNER_PT_sidebar_shading(SidebarPanel, _Shading, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_sidebar"


class OCEAN_GERSTNER_PT_object(PropertiesPanel, _Main, bpy.types.Panel):
    bl_idname = "OCEAN_GERSTNER_PT_object"

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None


class OCEAN_GERSTNER_PT_object_foam(PropertiesPanel, _Foam, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_object"


class OCEAN_GERSTNER_PT_object_shading(PropertiesPanel, _Shading, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_object"


CLASSES = (
    OCEAN_GERSTNER_MT_presets,
    OCEAN_GERSTNER_PT_sidebar,
    OCEAN_GERSTNER_PT_sidebar_foam,
    OCEAN_GERSTNER_PT_sidebar_shading,
    OCEAN_GERSTNER_PT_object,
    OCEAN_GERSTNER_PT_object_foam,
    OCEAN_GERSTNER_PT_object_shading,
)
