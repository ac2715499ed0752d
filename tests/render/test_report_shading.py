"""The report's shading (its Listings 2-3) in the "Ocean Water" node group and in the OSL water
BSDF, per pixel, against a transcription of the printed formulas written out here.

A smooth sphere under an orthographic camera shows a different normal in every pixel (from
facing the camera to past the sun's terminator), with the view direction v and the sun l known.
The water material's emission is rendered to a float32 EXR; a second render with the same
sampling emits the normal each pixel saw. The sky seen in the reflected and refracted
directions is looked up without the add-on: the directions are computed here from the read-back
normals, written as per-face attributes of a grid with one face per pixel, and a Sky Texture
node set up here (with the world's explicit settings) is rendered at them.
"""

import types

import numpy as np
import pytest
from test_osl import _cycles, _emitter, _exr

pytestmark = [pytest.mark.blender, pytest.mark.render]

# The report's constants (SEED_REPORT.md): n = 1.333, F0 = ((n - 1)/(n + 1))² = 0.020373,
# refraction ratio 1/1.333.
N_WATER = 1.333
F0 = 0.020373
RES = 48
ROUGHNESS = 0.3
VIEW = np.array([0.25, -0.6, 0.76]) / np.linalg.norm([0.25, -0.6, 0.76])  # towards the camera
SUN = np.array([0.8, -0.2, 0.55]) / np.linalg.norm([0.8, -0.2, 0.55])  # towards the sun, 42° off
SUN_COLOR = np.array([1.0, 0.9, 0.8])
SUN_STRENGTH = 3.0
SKY = {  # the world's sky: explicit values, none of them Blender's defaults
    "sun_disc": False,
    "sun_elevation": 0.45,
    "sun_rotation": 1.1,
    "altitude": 300.0,
    "air_density": 1.3,
    "aerosol_density": 0.7,
    "ozone_density": 1.1,
}
SKY_STRENGTH = 0.4
FLAT_SKY = (np.array([0.2, 0.35, 0.5]), 1.7)  # a world without a Sky Texture: colour, strength


def _set_sky(node):
    """SKY on a Sky Texture node, of the add-on's preferred type this Blender offers (4.2 and
    4.5 have no multiple scattering: Nishita, which takes the same settings)."""
    from ocean_gerstner.blender.scene_setup import SKY_BRIGHTNESS

    offered = [i.identifier for i in node.bl_rna.properties["sky_type"].enum_items]
    node.sky_type = next(k for k in SKY_BRIGHTNESS if k in offered)
    for key, value in SKY.items():
        if key == "aerosol_density" and not hasattr(node, key):
            key = "dust_density"  # its name before 5.0
        setattr(node, key, value)


def _schlick(c):
    return F0 + (1.0 - F0) * (1.0 - np.maximum(c, 0.0)) ** 5


def _listing3(n, v, l):  # noqa: E741 (the report's names)
    """Cook-Torrance f = F·G·D/(4 (n·l)(n·v)): D = α²/(π((n·h)²(α² − 1) + 1)²), α = roughness²,
    G = G1(n·l)·G1(n·v), G1(x) = x/(x(1 − k) + k), k = α/2, F = F0 + (1 − F0)(1 − max(v·h, 0))⁵.
    Returns f, 0 where the sun or the viewer is below the local surface."""
    h = (l + v) / np.linalg.norm(l + v)
    nl, nv, nh, vh = n @ l, n @ v, n @ h, float(v @ h)
    alpha = ROUGHNESS**2
    d = alpha**2 / (np.pi * (nh**2 * (alpha**2 - 1.0) + 1.0) ** 2)
    k = alpha / 2.0
    lit = (nl > 0) & (nv > 0)
    nl, nv = np.where(lit, nl, 1.0), np.where(lit, nv, 1.0)
    g = nl / (nl * (1 - k) + k) * (nv / (nv * (1 - k) + k))
    return np.where(lit, _schlick(vh) * g * d / (4.0 * nl * nv), 0.0)


def _reflect(i, n):  # GLSL reflect(I, N): the Listing's mirror direction
    return i - 2.0 * np.sum(n * i, axis=-1, keepdims=True) * n


def _refract(i, n, eta):  # GLSL refract(I, N, eta)
    c = np.sum(n * i, axis=-1, keepdims=True)
    k = 1.0 - eta**2 * (1.0 - c**2)
    t = eta * i - (eta * c + np.sqrt(np.maximum(k, 0.0))) * n
    return np.where(k < 0, 0.0, t)


def _world(scene, flat):
    import bpy

    world = bpy.data.worlds.new("Test Sky")
    if world.node_tree is None:  # Blender < 5.0 creates worlds without nodes
        world.use_nodes = True
    tree = world.node_tree
    tree.nodes.clear()
    background = tree.nodes.new("ShaderNodeBackground")
    output = tree.nodes.new("ShaderNodeOutputWorld")
    tree.links.new(background.outputs["Background"], output.inputs["Surface"])
    if flat:
        background.inputs["Color"].default_value = (*FLAT_SKY[0], 1.0)
        background.inputs["Strength"].default_value = FLAT_SKY[1]
    else:
        sky = tree.nodes.new("ShaderNodeTexSky")
        _set_sky(sky)
        tree.links.new(sky.outputs["Color"], background.inputs["Color"])
        background.inputs["Strength"].default_value = SKY_STRENGTH
    scene.world = world


def _sun(scene):
    import bpy
    from mathutils import Vector

    light = bpy.data.lights.new("Sun", "SUN")
    light.energy = SUN_STRENGTH
    light.color = tuple(SUN_COLOR)
    lamp = bpy.data.objects.new("Sun", light)
    lamp.rotation_euler = Vector((0, 0, 1)).rotation_difference(Vector(tuple(SUN))).to_euler()
    scene.collection.objects.link(lamp)


def _ortho_camera(scene, direction, size, distance=10.0):
    """An orthographic camera at `distance` along `direction`, looking back at the origin."""
    import bpy
    from mathutils import Vector

    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = size
    cam.data.clip_end = 100.0
    cam.location = tuple(distance * np.asarray(direction))
    cam.rotation_euler = Vector((0, 0, 1)).rotation_difference(Vector(tuple(direction))).to_euler()
    scene.collection.objects.link(cam)
    scene.camera = cam
    return cam


def _sky_at(scene, directions, flat, tmp_path):
    """The world's sky (colour × strength) in each pixel's direction, looked up without the
    add-on: one grid face per pixel carries its direction, a Sky Texture set up here emits."""
    import bpy

    if flat:
        return np.broadcast_to(FLAT_SKY[0] * FLAT_SKY[1], directions.shape)
    from ocean_gerstner.blender import mesh as ocean_mesh

    size = 10.0

    def sky(b):
        attr = b.node("ShaderNodeAttribute", attribute_name="dir", attribute_type="GEOMETRY")
        node = b.node("ShaderNodeTexSky")
        _set_sky(node)
        b.link(attr.outputs["Vector"], node.inputs["Vector"])
        return node.outputs["Color"], 0.02

    mat, _ = _emitter("Sky probe", sky)
    data = bpy.data.meshes.new("Probe")
    ocean_mesh.build_grid(data, size, RES + 1)
    centres = np.empty(len(data.polygons) * 3, dtype=np.float32)
    data.polygons.foreach_get("center", centres)
    centres = centres.reshape(-1, 3)
    col = np.floor((centres[:, 0] + size / 2) / size * RES).astype(int)
    row = np.floor((centres[:, 1] + size / 2) / size * RES).astype(int)
    attr = data.attributes.new("dir", "FLOAT_VECTOR", "FACE")
    attr.data.foreach_set("vector", directions[row, col].astype(np.float32).ravel())
    data.materials.append(mat)
    probe = bpy.data.objects.new("Probe", data)
    probe.location = (0.0, 0.0, -50.0)  # below everything else, seen from straight above
    scene.collection.objects.link(probe)
    keep = scene.camera
    top = _ortho_camera(scene, (0.0, 0.0, 1.0), size, distance=-40.0)
    top.location = (0.0, 0.0, -40.0)
    top.rotation_euler = (0.0, 0.0, 0.0)
    hidden = [o for o in scene.objects if o.type == "MESH" and o is not probe]
    for o in hidden:
        o.hide_render = True
    try:
        got = (_exr(scene, tmp_path / "sky.exr") - 0.5) / 0.02
    finally:
        for o in hidden:
            o.hide_render = False
        scene.camera = keep
        bpy.data.objects.remove(probe)
    return got * SKY_STRENGTH


@pytest.mark.parametrize(
    "shading, flat", [("SVM", False), ("SVM", True), ("OSL", False)], ids=["nodes", "flat", "osl"]
)
def test_report_shading_matches_the_listing_per_pixel(scene, tmp_path, shading, flat):
    import bpy

    from ocean_gerstner.blender import material, osl

    _cycles(scene, (RES, RES), samples=1)
    scene.cycles.shading_system = shading == "OSL"
    scene.cycles.filter_width = 0.01  # each pixel samples its centre: the probe's face
    _world(scene, flat)
    _sun(scene)
    _ortho_camera(scene, VIEW, 1.3)
    bpy.ops.mesh.primitive_uv_sphere_add(segments=128, ring_count=64, radius=1.0)
    sphere = bpy.context.object
    bpy.ops.object.shade_smooth()

    water = material.ensure_water_material(None)
    node = water.node_tree.nodes[material.GROUP_NAME]
    node.inputs["Report"].default_value = 1.0
    node.inputs["Roughness"].default_value = ROUGHNESS
    if shading == "OSL":
        assert osl.apply(water, types.SimpleNamespace(use_osl=True), scene) is True
        bsdf = water.node_tree.nodes[osl.NODE_NAMES["water_bsdf"]]
        assert bsdf.inputs["Report"].default_value == 1
    else:
        material.apply_lighting(water, scene)
    sphere.data.materials.append(water)
    got = _exr(scene, tmp_path / "report.exr")

    normal_mat, _ = _emitter(
        "Normal", lambda b: (b.node("ShaderNodeNewGeometry").outputs["Normal"], 0.25)
    )
    sphere.data.materials[0] = normal_mat
    n = (_exr(scene, tmp_path / "normal.exr") - 0.5) / 0.25
    assert np.abs(np.linalg.norm(n, axis=-1) - 1.0).max() < 1e-5

    f = _listing3(n, VIEW, SUN)
    specular = (f * np.maximum(n @ SUN, 0.0))[..., None] * SUN_STRENGTH * SUN_COLOR
    incident = np.broadcast_to(-VIEW, n.shape)
    sky_r = _sky_at(scene, _reflect(incident, n), flat, tmp_path)
    sky_t = _sky_at(scene, _refract(incident, n, 1.0 / N_WATER), flat, tmp_path)
    fresnel = _schlick(n @ VIEW)[..., None]
    want = specular + (1.0 - fresnel) * sky_t + fresnel * sky_r

    err = np.abs(got - want)
    # float32 everywhere (~1e-6 of each value, a few operations deep). The shader's normal,
    # taken through two Vector Transforms and normalised, is off the read-back one by float32
    # rounding, δ(n·h) ≲ 1e-6, which the highlight's D amplifies by ∂ln D/∂(n·h) =
    # 4 (n·h)(1 − α²)/((n·h)²(α² − 1) + 1): up to ~500 at its peak for α = 0.09. The sky is a
    # table Cycles precomputes and interpolates, looked up at directions that differ by that
    # rounding: 1e-4 of each sky term covers its steepest part, the glow round the sun.
    alpha2 = ROUGHNESS**4
    h = (SUN + VIEW) / np.linalg.norm(SUN + VIEW)
    nh = n @ h
    dlog_d = 4.0 * nh * (1.0 - alpha2) / (nh**2 * (alpha2 - 1.0) + 1.0)
    skies = (1.0 - fresnel) * np.abs(sky_t) + fresnel * np.abs(sky_r)
    bound = 1e-5 * np.abs(want) + 1e-6 * specular * dlog_d[..., None] + 1e-4 * skies + 1e-7
    print(
        f"report shading ({shading}, {'flat' if flat else 'sky'} world): max |render - listing| "
        f"= {err.max():.2e}, largest share of its bound {(err / bound).max():.2f}; values "
        f"{want.min():.3f}..{want.max():.3f}"
    )
    # The scene really spans what the listing does: a highlight, grazing views, unlit normals,
    # and a sky that differs between the two directions.
    assert specular.max() > 0.3 and (n @ SUN < 0).any() and (n @ VIEW).min() < 0.45
    if not flat:
        assert np.abs(sky_r - sky_t).mean() > 0.1 * np.abs(sky_r).mean()
    assert np.all(err < bound)
