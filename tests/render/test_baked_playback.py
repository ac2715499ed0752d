"""Baked playback on stock Blender: a fresh Blender that never imports ocean_gerstner renders
the baked .blend like the live add-on; missing, corrupt or stale bakes are reported."""

import numpy as np
import pytest
from bpy_session import read_png, run_python

from ocean_gerstner import bake_files

pytestmark = [pytest.mark.blender, pytest.mark.render]

SHOTS = (1, 50, 100)


def _render_stock(blend, frames, out_dir):
    """Save the scene to `blend` and render `frames` of it in a fresh bpy that never imports
    ocean_gerstner, to out_dir/stock_####.png."""
    import bpy

    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    code = RENDER.format(blend=str(blend), frames=frames, out=str(out_dir))
    proc = run_python(code, env={"PYTHONPATH": ""}, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "ocean_gerstner modules: []" in proc.stdout


def _debug_material(surface):
    """A noise-free emission material showing (normal·½ + ½).xy and foam as RGB; `surface(b)`
    adds the nodes giving the (normal, foam) sockets to NodeBuilder b."""
    import bpy

    from ocean_gerstner.blender.nodes import NodeBuilder, inp, out

    mat = bpy.data.materials.new("debug")
    if bpy.app.version < (5, 0, 0):  # always on from 5.0, where setting it is deprecated
        mat.use_nodes = True
    mat.node_tree.nodes.clear()
    b = NodeBuilder(mat.node_tree)
    normal, foam = surface(b)
    half = b.node("ShaderNodeVectorMath", operation="MULTIPLY_ADD")
    b.link(normal, inp(half, "Vector"))
    inp(half, "Vector_001").default_value = inp(half, "Vector_002").default_value = (0.5,) * 3
    xyz = b.node("ShaderNodeSeparateXYZ")
    b.link(out(half, "Vector"), inp(xyz, "Vector"))
    rgb = b.node("ShaderNodeCombineXYZ")
    b.link(out(xyz, "X"), inp(rgb, "X"))
    b.link(out(xyz, "Y"), inp(rgb, "Y"))
    b.link(foam, inp(rgb, "Z"))
    emit = b.node("ShaderNodeEmission")
    b.link(out(rgb, "Vector"), inp(emit, "Color"))
    b.link(out(emit, "Emission"), inp(b.node("ShaderNodeOutputMaterial"), "Surface"))
    return mat


def _debug_scene(tmp_path):
    """moderate_sea (FFT, 64² vertices, foam) over frames 1-100 seen from straight above by an
    orthographic camera, shaded by an emission of (normal.xy/2 + 1/2, foam): flat, noise-free,
    and sensitive to the geometry, the normals and the foam."""
    import bpy

    from ocean_gerstner.blender.nodes import out

    kwargs = dict(preset="moderate_sea", vertex_resolution=64, render_vertex_resolution=64)
    assert bpy.ops.ocean_gerstner.add(**kwargs, add_camera=False, add_sky=False) == {"FINISHED"}
    obj = bpy.data.objects["Ocean"]
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 100

    def surface(b):
        normal = b.node("ShaderNodeAttribute", attribute_name="ocean_normal")
        foam = b.node("ShaderNodeAttribute", attribute_name="ocean_foam")
        return out(normal, "Vector"), out(foam, "Fac")

    mat = _debug_material(surface)
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    cam = bpy.data.objects.new("Top", bpy.data.cameras.new("Top"))
    scene.collection.objects.link(cam)
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 60.0
    cam.location = (3.0, -2.0, 40.0)
    scene.camera = cam
    scene.render.engine = "CYCLES"
    scene.cycles.device, scene.cycles.samples, scene.cycles.use_denoising = "CPU", 4, False
    scene.render.resolution_x = scene.render.resolution_y = 96
    scene.render.resolution_percentage = 100
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    return obj, scene


RENDER = """
import sys, bpy
bpy.ops.wm.open_mainfile(filepath={blend!r})
scene = bpy.context.scene
for frame in {frames!r}:
    scene.frame_set(frame)
    scene.render.filepath = {out!r} + f"/stock_{{frame:04d}}.png"
    bpy.ops.render.render(write_still=True)
print("ocean_gerstner modules:", [m for m in sys.modules if m.startswith("ocean_gerstner")])
"""


def _render_live(scene, tmp_path):
    import bpy

    paths = {}
    for frame in SHOTS:
        scene.frame_set(frame)
        scene.render.filepath = str(tmp_path / f"live_{frame:04d}.png")
        bpy.ops.render.render(write_still=True)
        paths[frame] = tmp_path / f"live_{frame:04d}.png"
    return paths


@pytest.mark.parametrize("precision", ["float", "half"])
def test_stock_blender_renders_the_bake_like_the_live_addon(scene, tmp_path, precision):
    import bpy

    from ocean_gerstner.blender import bake

    obj, scene = _debug_scene(tmp_path)
    obj.ocean_gerstner.bake_float32 = precision == "float"
    blend = tmp_path / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    live = _render_live(scene, tmp_path)
    bake.bake(obj, scene, precision=precision)
    assert bpy.ops.ocean_gerstner.playback(mode="BAKED") == {"FINISHED"}
    assert obj.modifiers[0].type == "NODES" and obj.ocean_gerstner.playback == "BAKED"
    _render_stock(blend, SHOTS, tmp_path)
    worst = []
    for frame in SHOTS:
        a = read_png(live[frame])
        b = read_png(tmp_path / f"stock_{frame:04d}.png")
        diff = np.abs(a - b).max() * 255
        worst.append(diff)
        assert a.std() > 0.02  # a textured picture, not a blank one
    print(f"{precision} bake, stock vs live: max pixel difference {worst} /255 at frames {SHOTS}")
    assert max(worst) <= 2.0
    # The frames differ from each other: the bake is animated, not one frame repeated.
    assert np.abs(read_png(live[1]) - read_png(live[50])).max() > 0.1


def test_missing_corrupt_and_stale_bakes_are_named(scene, tmp_path):
    import bpy

    from ocean_gerstner.blender import bake, playback

    obj, scene = _debug_scene(tmp_path)
    scene.frame_end = 6
    blend = tmp_path / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    with pytest.raises(RuntimeError, match="no bake of 'Ocean'"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    bake.bake(obj, scene)
    folder = tmp_path / "ocean_bake" / "Ocean"
    missing = folder / bake_files.field_file("normal", 4)
    missing.rename(tmp_path / "aside.exr")
    with pytest.raises(RuntimeError, match=r"normal_c0_0004\.exr' is missing"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    assert obj.ocean_gerstner.playback == "LIVE" and not obj.modifiers  # nothing changed
    (tmp_path / "aside.exr").rename(missing)
    corrupt = folder / bake_files.field_file("displacement", 6)
    corrupt.write_bytes(corrupt.read_bytes()[:200])
    with pytest.raises(RuntimeError, match=r"displacement_c0_0006\.exr' is corrupt"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    corrupt.unlink()
    bake.bake(obj, scene)  # resumes the one frame
    assert bpy.ops.ocean_gerstner.playback(mode="BAKED") == {"FINISHED"}
    assert playback.stale_message(obj, scene) is None
    obj.ocean_gerstner.wind_speed = 14.0
    message = playback.stale_message(obj, scene)
    print(message)
    assert "made with other settings" in message
    with pytest.raises(RuntimeError, match="made with other settings"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    assert bpy.ops.ocean_gerstner.bake(overwrite=True) == {"FINISHED"}  # the re-bake
    assert playback.stale_message(obj, scene) is None
    # Stock Blender with a frame missing: an empty image for it, never a crash.
    (folder / bake_files.field_file("displacement", 3)).unlink()
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    args = ["render", "--blend", str(blend), "--frames", "3-3", "--out", str(tmp_path / "r")]
    proc = run_python(["-m", "ocean_gerstner", *args], timeout=120)
    assert proc.returncode == 1 and "displacement_c0_0003.exr' is missing" in proc.stderr
    assert "Traceback" not in proc.stderr
    code = RENDER.format(blend=str(blend), frames=(3,), out=str(tmp_path))
    proc = run_python(code, env={"PYTHONPATH": ""}, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "stock_0003.png").is_file()


def _debug_cascades(tmp_path):
    """moderate_sea as FFT Cascades over frames 1-6, from straight above (orthographic), shaded
    by an emission of the Cascade Surface group's (normal.xy/2 + 1/2, foam): noise-free, and
    sensitive to the displacement (where each pixel's rest point lands), the normals and foam."""
    import bpy

    args = dict(preset="moderate_sea", model="CASCADES", add_camera=False, add_sky=False)
    assert bpy.ops.ocean_gerstner.add(**args) == {"FINISHED"}
    obj = bpy.data.objects["Ocean"]
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = 1, 6
    cam = bpy.data.objects.new("Top", bpy.data.cameras.new("Top"))
    scene.collection.objects.link(cam)
    cam.data.type, cam.data.ortho_scale = "ORTHO", 60.0
    cam.location = (3.0, -2.0, 40.0)
    scene.camera = cam
    scene.render.engine = "CYCLES"
    scene.cycles.device, scene.cycles.samples, scene.cycles.use_denoising = "CPU", 4, False
    scene.render.resolution_x = scene.render.resolution_y = 96  # before the shading: it
    scene.render.resolution_percentage = 100  # depends on the width (pixel footprint)
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "PNG"
    scene.frame_set(1)  # the horizon mesh centred under the camera, its shading attached
    _probe_cascades(obj)
    return obj, scene


def _probe_cascades(obj):
    """Replace obj's material by an emission of its Cascade Surface group's outputs."""

    from ocean_gerstner.blender import cascade_textures
    from ocean_gerstner.blender.nodes import group_output

    surface = obj.active_material.node_tree.nodes[cascade_textures.NODE].node_tree

    def cascade_surface(b):
        group = b.node("ShaderNodeGroup", node_tree=surface)
        group.name = cascade_textures.NODE  # the add-on keeps this shading: it is attached
        return group_output(group, "Normal"), group_output(group, "Foam")

    mat = _debug_material(cascade_surface)
    obj.data.materials[0] = mat


def test_stock_blender_renders_a_cascade_bake_like_the_live_addon(scene, tmp_path):
    import bpy

    from ocean_gerstner.blender import bake

    obj, scene = _debug_cascades(tmp_path)
    blend = tmp_path / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    shots = (1, 6)
    live = {}
    for frame in shots:
        scene.frame_set(frame)
        scene.render.filepath = str(tmp_path / f"live_{frame:04d}.png")
        bpy.ops.render.render(write_still=True)
        live[frame] = read_png(tmp_path / f"live_{frame:04d}.png")
    bake.bake(obj, scene)
    assert bpy.ops.ocean_gerstner.playback(mode="BAKED") == {"FINISHED"}
    _probe_cascades(obj)  # switching rebuilt the add-on's water material and its surface group
    _render_stock(blend, shots, tmp_path)
    worst = []
    for frame in shots:
        stock = read_png(tmp_path / f"stock_{frame:04d}.png")
        worst.append(np.abs(live[frame] - stock).max() * 255)
        assert live[frame].std() > 0.02  # a textured picture, not a blank one
    print(f"cascade bake (half), stock vs live: max pixel difference {worst} /255 at {shots}")
    assert max(worst) <= 2.0
    assert np.abs(live[1] - live[6]).max() > 0.1  # animated, not one frame repeated
