"""Bake and playback in the UI: the Bake operator (with progress), the Live/Baked switch and
the Bake panel, which warns when the bake no longer matches the settings."""

import bpy

from .. import translate
from . import bake, playback
from .oceans import active_ocean
from .panels import PropertiesPanel, SidebarPanel


class OCEAN_GERSTNER_OT_bake(bpy.types.Operator):
    """Bake the active ocean's fields over the scene's frame range to OpenEXR sequences"""

    bl_idname = "ocean_gerstner.bake"
    bl_label = "Bake Ocean"
    bl_options = {"REGISTER"}

    overwrite: bpy.props.BoolProperty(
        name="Replace Stale Bake",
        description="Replace a bake made with other settings",
        default=False,
        options={"SKIP_SAVE"},
    )

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def invoke(self, context, event):
        obj = active_ocean(context)
        message = playback.stale_message(obj, context.scene)
        if message and "other settings" in message and not self.overwrite:
            self.overwrite = True
            return context.window_manager.invoke_confirm(self, event)
        return self.execute(context)

    def execute(self, context):
        obj, scene = active_ocean(context), context.scene
        s = obj.ocean_gerstner
        wm = context.window_manager
        total = scene.frame_end - scene.frame_start + 1
        wm.progress_begin(0, total)
        try:
            bake.bake(
                obj,
                scene,
                folder=s.bake_folder or None,
                precision="float" if s.bake_float32 else "half",
                overwrite=self.overwrite,
                progress=lambda done, _total, _frame: wm.progress_update(done),
            )
            if s.playback == "BAKED":  # show the new files
                playback.use_baked(obj, scene)
        except (bake.BakeError, ValueError, RuntimeError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
        self.report({"INFO"}, f"baked {obj.name} to {playback.folder_of(obj)}")
        return {"FINISHED"}


class OCEAN_GERSTNER_OT_playback(bpy.types.Operator):
    """Play the active ocean live (the add-on) or from its bake (Blender-native nodes)"""

    bl_idname = "ocean_gerstner.playback"
    bl_label = "Ocean Playback"
    bl_options = {"REGISTER", "UNDO"}

    mode: bpy.props.EnumProperty(
        items=(("LIVE", "Live", "Evaluate every frame"), ("BAKED", "Baked", "Play the bake"))
    )

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def execute(self, context):
        obj = active_ocean(context)
        try:
            if self.mode == "BAKED":
                playback.use_baked(obj, context.scene)
            else:
                playback.use_live(obj, context.scene)
        except (bake.BakeError, ValueError) as exc:
            self.report({"ERROR"}, str(exc))
            return {"CANCELLED"}
        return {"FINISHED"}


class _Bake:
    bl_label = "Bake"
    bl_options = {"DEFAULT_CLOSED"}

    @classmethod
    def poll(cls, context):
        return active_ocean(context) is not None

    def draw(self, context):
        obj = active_ocean(context)
        s = obj.ocean_gerstner
        layout = self.layout
        layout.use_property_split = True
        layout.prop(s, "bake_folder")
        layout.prop(s, "bake_float32")
        layout.operator(OCEAN_GERSTNER_OT_bake.bl_idname, icon="RENDER_ANIMATION")
        row = layout.row(align=True)
        for mode, text in (("LIVE", "Live"), ("BAKED", "Baked")):
            op = row.operator(
                OCEAN_GERSTNER_OT_playback.bl_idname, text=text, depress=s.playback == mode
            )
            op.mode = mode
        if s.playback == "BAKED" and translate.model_of(s).textured:
            # stock nodes cannot re-centre the horizon mesh (cascade_playback.py)
            col = layout.column(align=True)
            col.label(
                text="Horizon fixed where the camera was when Baked was switched on:", icon="INFO"
            )
            col.label(text="a camera travelling far needs Live or a re-bake")
        message = playback.stale_message(obj, context.scene)
        if message and (s.playback == "BAKED" or "other settings" in message):
            box = layout.box()
            box.alert = s.playback == "BAKED"
            box.label(text=message, icon="ERROR")
            op = box.operator(OCEAN_GERSTNER_OT_bake.bl_idname, text="Re-bake", icon="FILE_REFRESH")
            op.overwrite = True


class OCEAN_GERSTNER_PT_sidebar_bake(SidebarPanel, _Bake, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_sidebar"


class OCEAN_GERSTNER_PT_object_bake(PropertiesPanel, _Bake, bpy.types.Panel):
    bl_parent_id = "OCEAN_GERSTNER_PT_object"


CLASSES = (
    OCEAN_GERSTNER_OT_bake,
    OCEAN_GERSTNER_OT_playback,
    OCEAN_GERSTNER_PT_sidebar_bake,
    OCEAN_GERSTNER_PT_object_bake,
)
