"""The bpy glue of ocean_gerstner: register()/unregister() of everything the add-on adds."""

import bpy

from . import bake_ui, operators, panels, properties, updater

_CLASSES = operators.CLASSES + panels.CLASSES + bake_ui.CLASSES


def register():
    properties.register()
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_mesh_add.append(operators.menu_add)
    updater.register()


def unregister():
    updater.unregister()
    bpy.types.VIEW3D_MT_mesh_add.remove(operators.menu_add)
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
    properties.unregister()
