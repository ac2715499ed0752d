"""The bpy glue of ocean_gerstner: register()/unregister() of everything the add-on adds."""

import bpy

from . import bake_ui, floating, operators, panels, properties, updater, wakes

_CLASSES = operators.CLASSES + panels.CLASSES + bake_ui.CLASSES + floating.CLASSES


def register():
    properties.register()
    floating.register()
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_mesh_add.append(operators.menu_add)
    updater.register()
    floating.register_handlers()
    wakes.register()


def unregister():
    wakes.unregister()
    floating.unregister_handlers()
    updater.unregister()
    bpy.types.VIEW3D_MT_mesh_add.remove(operators.menu_add)
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
    floating.unregister()
    properties.unregister()
