"""Which objects are oceans of this add-on."""


def is_ocean(obj):
    return obj is not None and obj.type == "MESH" and obj.ocean_gerstner.is_ocean


def ocean_objects(scene):
    return [o for o in scene.objects if is_ocean(o)]


def active_ocean(context):
    """The active object if it is an ocean of this add-on, else None."""
    obj = context.object
    return obj if is_ocean(obj) else None
