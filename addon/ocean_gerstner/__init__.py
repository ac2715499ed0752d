"""ocean_gerstner: physically calibrated Gerstner and Tessendorf FFT oceans for Blender.

Importing this package must not import bpy: the numerical engine in ``core`` is usable (and
tested) in any Python with numpy. Blender calls register()/unregister(), which load the bpy glue.

`sample` (api.py) answers the sea's height, normal and velocity at world points.
"""

from .api import sample

__all__ = ["register", "sample", "unregister"]


def register():
    from . import cli
    from .blender import register as _register

    _register()
    cli.register_command()


def unregister():
    from . import cli
    from .blender import unregister as _unregister

    cli.unregister_command()
    _unregister()
