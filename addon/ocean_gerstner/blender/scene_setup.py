"""Camera, sun, sky world and far sea that make an ocean renderable in one click."""

import math

import bpy
from mathutils import Euler, Vector

from . import floor, sun
from .nodes import inp, out

# 4.2 and 4.5 have no multiple-scattering sky and fall back to Nishita, whose hemisphere is 1.40×
# darker (cos-weighted luminance 0.555 against 0.779, measured): scaled to match 5.0's frames
# (means within 0.006); its hue stays a little warmer. In order of preference.
SKY_BRIGHTNESS = {"MULTIPLE_SCATTERING": 1.0, "SINGLE_SCATTERING": 1.42, "NISHITA": 1.40}
HORIZON_TAG = "ocean_gerstner_horizon"
HORIZON_SCALE = 60.0  # the far sea reaches this many plane sizes: past any camera's horizon


SEA_EYE_HEIGHT = 2.0  # m: the lowest camera over a sea, an eye on a small boat
FRAME_ELEVATION = math.radians(35.0)  # a small plane is seen from this far above its level


def add_camera(scene, collection, size):
    """A camera for a plane of side `size`. On a sea: at an eye height of max(2 m, 3 % of the
    plane) on the -Y side, looking across it slightly down. On a plane too small to stand in
    (that eye higher than a tenth of its side: under 20 m, like the report's 4-unit plane):
    outside it on the -Y side, FRAME_ELEVATION above its level, looking at its centre from
    just far enough for the whole plane to be in the scene's frame."""
    cam_data = bpy.data.cameras.new("Ocean Camera")
    cam_data.lens = 35.0
    cam_data.clip_end = max(1000.0, HORIZON_SCALE * size)  # sees the far sea's rim
    cam = bpy.data.objects.new("Ocean Camera", cam_data)
    height = max(SEA_EYE_HEIGHT, 0.03 * size)
    if height <= 0.1 * size:
        cam.location = (0.0, -0.4 * size, height)
        cam.rotation_euler = Euler((math.radians(78.0), 0.0, 0.0))
    else:
        # The near corners (±size/2, -size/2) bound the view: at distance d the near edge is
        # d - (size/2)·cos e deep, size/2 to the side and (size/2)·sin e below the centre.
        # The sensor's width spans the frame's (landscape frames, sensor fit AUTO).
        tan_x = 0.5 * cam_data.sensor_width / cam_data.lens
        tan_y = tan_x * scene.render.resolution_y / scene.render.resolution_x
        e = FRAME_ELEVATION
        distance = 1.05 * 0.5 * size * (math.cos(e) + max(math.sin(e) / tan_y, 1.0 / tan_x))
        cam.location = (0.0, -distance * math.cos(e), distance * math.sin(e))
        cam.rotation_euler = Euler((math.radians(90.0) - e, 0.0, 0.0))
    collection.objects.link(cam)
    scene.camera = cam
    return cam


def add_sun(collection, strength=4.0):
    """A sun lamp shining from sun.direction()."""
    light = bpy.data.lights.new("Ocean Sun", "SUN")
    light.energy = strength
    light.angle = math.radians(0.53)
    lamp = bpy.data.objects.new("Ocean Sun", light)
    # A sun lamp shines along its local -Z: rotate +Z onto the direction towards the sun.
    towards = Vector(sun.direction())
    lamp.rotation_euler = Vector((0.0, 0.0, 1.0)).rotation_difference(towards).to_euler()
    collection.objects.link(lamp)
    return lamp


def add_sky(scene, strength=0.15):
    """A physical sky world with the sun where the lamp is (its disc off: the lamp lights)."""
    world = bpy.data.worlds.new("Ocean Sky")
    if world.node_tree is None:  # Blender < 5.0 creates worlds without nodes
        world.use_nodes = True
    tree = world.node_tree
    tree.nodes.clear()
    sky = tree.nodes.new("ShaderNodeTexSky")
    offered = [item.identifier for item in sky.bl_rna.properties["sky_type"].enum_items]
    kind = next(k for k in SKY_BRIGHTNESS if k in offered)
    sky.sky_type = kind
    if hasattr(sky, "sun_elevation"):
        sky.sun_disc = False
        sky.sun_elevation = sun.ELEVATION
        # The sky measures the sun's rotation clockwise from +Y (checked by rendering: with
        # rotation 30° the sky is brightest at azimuth 60°).
        sky.sun_rotation = math.radians(90.0) - sun.AZIMUTH
    background = tree.nodes.new("ShaderNodeBackground")
    inp(background, "Strength").default_value = strength * SKY_BRIGHTNESS[kind]
    output = tree.nodes.new("ShaderNodeOutputWorld")
    tree.links.new(out(sky, "Color"), inp(background, "Color"))
    tree.links.new(out(background, "Background"), inp(output, "Surface"))
    # The disc is off, so the sky is smooth: a small importance map samples it well and saves
    # most of the per-render world preparation (1 s at the default size on 2 cores).
    world.cycles.sampling_method = "MANUAL"
    world.cycles.sample_map_resolution = 256
    scene.world = world
    return world


def add_horizon(ocean_obj, collection, material):
    """A flat ring of sea around the ocean plane, out to HORIZON_SCALE times its size, with
    the same water material (its mesh normal stands in for the engine's): without it the
    plane's edge and the sky's ground show as a grey band under the horizon. Distant water
    is seen at grazing angles, where Fresnel makes it a mirror of the sky, so flat is right."""
    size = ocean_obj.ocean_gerstner.size
    inner, outer = 0.5 * size, 0.5 * HORIZON_SCALE * size
    square = ((-1, -1), (1, -1), (1, 1), (-1, 1))
    verts = [(x * r, y * r, 0.0) for r in (inner, outer) for x, y in square]
    faces = [(i, (i + 1) % 4, 4 + (i + 1) % 4, 4 + i) for i in range(4)]
    mesh = bpy.data.meshes.new(f"{ocean_obj.name} Horizon")
    mesh.from_pydata(verts, [], faces)
    mesh.materials.append(material)
    horizon = bpy.data.objects.new(f"{ocean_obj.name} Horizon", mesh)
    horizon[HORIZON_TAG] = True
    horizon.parent = ocean_obj
    # It would shade the floor of lagoons from a low sun (where Cycles allows it: floor.py).
    horizon.visible_shadow = not floor.SHADOWLESS_WATER_OK
    collection.objects.link(horizon)
    return horizon
