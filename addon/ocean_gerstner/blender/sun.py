"""The sun's direction, in one place: from the default elevation and azimuth the scene is built
with, and from the sun lamp a scene renders with."""

import math

import numpy as np

ELEVATION = math.radians(22.0)
AZIMUTH = math.radians(60.0)  # direction towards the sun, counter-clockwise from +X
ZENITH = (0.0, 0.0, 1.0)


def direction(elevation=ELEVATION, azimuth=AZIMUTH):
    """Unit vector (x, y, z) from the scene towards the sun."""
    return (
        math.cos(elevation) * math.cos(azimuth),
        math.cos(elevation) * math.sin(azimuth),
        math.sin(elevation),
    )


def lamp_direction(sun_object):
    """Unit vector towards the light of a Sun lamp object (its local +z in world space)."""
    z = sun_object.matrix_world.to_3x3().col[2]
    return np.array(z.normalized(), dtype=np.float64)


def scene_sun_lamp(scene):
    """The scene's first rendered sun lamp object, or None."""
    for obj in scene.objects:
        if obj.type == "LIGHT" and obj.data.type == "SUN" and not obj.hide_render:
            return obj
    return None


def scene_sun(scene):
    """Unit vector towards the scene's first rendered sun lamp (the zenith if there is none)."""
    lamp = scene_sun_lamp(scene)
    return lamp_direction(lamp) if lamp is not None else np.array(ZENITH)
