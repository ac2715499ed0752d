"""The "Ocean Water" material in the renderer: its Fresnel weight against Fresnel's equations,
foam where the surface is compressed, and preset scenes with foam and a floor in EEVEE and
Cycles that look like water."""

import math

import numpy as np
import pytest
from bpy_session import attribute, read_png, run_python, water_fresnel

pytestmark = [pytest.mark.blender, pytest.mark.render]


def _schlick(cos_i, n=1.333):
    f0 = ((n - 1) / (n + 1)) ** 2
    return f0 + (1 - f0) * (1 - cos_i) ** 5


def _render_linear(scene, path):
    """Render one still to OpenEXR (linear, no view transform) and read its pixels."""
    import bpy

    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)


def _fresnel_probe_scene():
    """A flat plane whose emission is the water group's Fresnel output, a black world and a
    long-lens camera, so every pixel sees the plane at (nearly) the camera's own angle."""
    import bpy

    from ocean_gerstner.blender import material

    scene = bpy.context.scene
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 1
    scene.cycles.use_denoising = False
    scene.render.resolution_x = scene.render.resolution_y = 4
    scene.render.film_transparent = False
    scene.view_settings.view_transform = "Standard"
    bpy.ops.mesh.primitive_plane_add(size=1000.0)
    mat = bpy.data.materials.new("Fresnel probe")
    if mat.node_tree is None:  # Blender < 5.0 makes materials without nodes
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    group = tree.nodes.new("ShaderNodeGroup")
    group.node_tree = material.ensure_node_group()
    emit = tree.nodes.new("ShaderNodeEmission")
    out = tree.nodes.new("ShaderNodeOutputMaterial")
    tree.links.new(group.outputs["Fresnel"], emit.inputs["Color"])
    tree.links.new(emit.outputs[0], out.inputs["Surface"])
    bpy.context.object.data.materials.append(mat)
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.data.lens = 2000.0
    cam.data.clip_end = 1e5
    scene.collection.objects.link(cam)
    scene.camera = cam
    world = bpy.data.worlds.new("black")
    scene.world = world
    world.color = (0.0, 0.0, 0.0)
    return scene, cam, group


@pytest.mark.parametrize("mode", ["BLENDER", "SCHLICK"])
def test_reflectance_follows_fresnel_for_water_from_normal_to_grazing(scene, tmp_path, mode):
    scene, cam, group = _fresnel_probe_scene()
    group.inputs["Schlick"].default_value = 1.0 if mode == "SCHLICK" else 0.0
    expected = _schlick if mode == "SCHLICK" else water_fresnel
    got = []
    for degrees in (0.0, 30.0, 60.0, 75.0, 85.0):
        theta = math.radians(degrees)
        distance = 50.0
        cam.location = (0.0, -distance * math.sin(theta), distance * math.cos(theta))
        cam.rotation_euler = (theta, 0.0, 0.0)
        px = _render_linear(scene, tmp_path / f"{mode}_{degrees:.0f}.exr")
        value = float(px.mean())
        got.append(value)
        print(
            f"fresnel {mode} {degrees:.0f}°: rendered {value:.4f}, "
            f"formula {expected(math.cos(theta)):.4f}"
        )
        assert value == pytest.approx(expected(math.cos(theta)), abs=2e-3), degrees
    assert got[0] == pytest.approx(0.0204, abs=1e-3)  # ((n - 1)/(n + 1))² for n = 1.333
    assert all(a < b for a, b in zip(got, got[1:], strict=False)) and got[-1] > 0.3


def test_foam_shows_where_the_surface_is_compressed(scene, tmp_path):
    """Top view of a storm tile: pixels over foamy vertices are brighter than over clear water,
    and foam sits where the Jacobian is low."""
    import bpy

    from ocean_gerstner import cli

    n = 65
    assert bpy.ops.ocean_gerstner.add(
        preset="north_atlantic_storm",
        size=200.0,
        tile_size=200.0,
        vertex_resolution=n,
        render_vertex_resolution=n,
        resolution="64",
        render_resolution="64",
        add_camera=False,
    ) == {"FINISHED"}
    obj = bpy.data.objects["Ocean"]
    obj.ocean_gerstner.foam_decay_time = 0.0  # foam of this frame alone
    cam = bpy.data.objects.new("top", bpy.data.cameras.new("top"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 200.0  # one pixel per vertex: 64 px over 64 cells
    cam.location = (0.0, 0.0, 100.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    cli.configure(
        scene, engine="CYCLES", size=(n - 1, n - 1), samples=8, frames=(3, 3), denoise=False
    )
    (path,) = cli.render_frames(scene, tmp_path, log=lambda line: None)
    img = read_png(path).mean(axis=2)  # rows from the bottom (y up), columns x
    scene.frame_set(3)  # the animation render put the scene back on its first frame
    foam = attribute(obj, "ocean_foam", 1).reshape(n, n)[:-1, :-1].T  # [y, x] at pixel corners
    jac_low = foam > 0.5
    clear = foam == 0
    assert jac_low.mean() > 0.01 and clear.mean() > 0.3
    # Horizontal (choppy) displacement moves vertices by up to a few pixels: compare regions.
    print(
        f"foam: {jac_low.mean():.1%} of pixels foamy, brightness {img[jac_low].mean():.3f} "
        f"against {img[clear].mean():.3f} over clear water"
    )
    assert img[jac_low].mean() > 1.3 * img[clear].mean()

    from ocean_gerstner.core import FFTOcean
    from ocean_gerstner.translate import ocean_params

    s = obj.ocean_gerstner
    fps = scene.render.fps / scene.render.fps_base
    tile = FFTOcean(ocean_params(s, render=True))
    jac = tile.evaluate(3 / fps, fields=("jacobian",))["jacobian"]
    # Vertex i rests at x = -size/2 + i·L/N: tile node i - N/2 (the mesh is centred).
    jac = np.roll(jac, (n - 1) // 2, axis=(0, 1)).T
    assert jac[jac_low].max() < s.foam_threshold
    assert jac[clear].min() >= s.foam_threshold - 1e-6


_PRESET_SCENE = """
import sys, bpy
import ocean_gerstner
from ocean_gerstner import cli
bpy.ops.wm.read_factory_settings(use_empty=True)
ocean_gerstner.register()
assert bpy.ops.ocean_gerstner.add(preset="moderate_sea", add_floor=True, foam_enabled=True,
                                  vertex_resolution=48, render_vertex_resolution=96) \\
    == {"FINISHED"}
bpy.context.object.ocean_gerstner.floor_depth = 6.0
cli.configure(bpy.context.scene, size=(96, 54), samples=8, frames=(5, 5), denoise=False)
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
"""


@pytest.mark.parametrize("engine", ["CYCLES", "EEVEE"])
def test_preset_scene_with_foam_and_floor_renders_water_coloured(tmp_path, engine):
    """Built and saved in one process, rendered by the CLI in another (EEVEE's first render
    compiles its shaders in software: 12-80 s, within run_python's timeout)."""
    blend = tmp_path / "sea.blend"
    proc = run_python(["-c", _PRESET_SCENE, str(blend)])
    assert proc.returncode == 0, proc.stderr[-3000:]
    proc = run_python(
        [
            "-m",
            "ocean_gerstner",
            "render",
            "--blend",
            str(blend),
            "--engine",
            engine,
            "--out",
            str(tmp_path / "out"),
        ]
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "frame 5 (1/1)" in proc.stdout and "s/frame" in proc.stdout
    assert ("BLENDER_EEVEE" if engine == "EEVEE" else "CYCLES") in proc.stdout
    # software GL (no GPU render node here): llvmpipe's anisotropic filter is off for the render
    from ocean_gerstner import cli

    filtering_off = "anisotropic texture filtering off" in proc.stdout
    assert filtering_off == (engine == "EEVEE" and cli.software_gl()), proc.stdout
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["frame_0005.png"]
    img = read_png(tmp_path / "out" / "frame_0005.png")
    assert img.shape == (54, 96, 3) and np.all(np.isfinite(img))
    water = img[:18]  # rows start at the bottom: the lowest third looks down into deep water
    assert water.std() > 0.01 and 0.02 < water.mean() < 0.95
    r, g, b = water.reshape(-1, 3).mean(axis=0)
    assert b > r and g > r, (r, g, b)  # blue-green, not grey, not sand
