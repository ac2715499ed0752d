"""Tiny Cycles (and one EEVEE) renders of ocean scenes: animated, plausible, reproducible."""

import numpy as np
import pytest
from bpy_session import read_png, run_python

pytestmark = [pytest.mark.blender, pytest.mark.render]

SIZE = (96, 54)


def _scene(preset="moderate_sea", **kwargs):
    import bpy

    from ocean_gerstner import cli

    assert bpy.ops.ocean_gerstner.add(preset=preset, **kwargs) == {"FINISHED"}
    scene = bpy.context.scene
    cli.configure(scene, engine="CYCLES", size=SIZE, samples=4, denoise=False)
    return scene


def _render(scene, frame, out):
    from ocean_gerstner import cli

    scene.frame_start = scene.frame_end = frame
    (path,) = cli.render_frames(scene, out, log=lambda line: None)
    return path


def test_two_frames_differ_and_look_like_a_lit_sea(scene, tmp_path):
    import bpy

    scene = _scene(vertex_resolution=48, render_vertex_resolution=96)
    obj = bpy.data.objects["Ocean"]
    seen = []

    def record(sc, *_args):
        seen.append(len(obj.data.vertices))

    bpy.app.handlers.render_post.append(record)
    try:
        a = read_png(_render(scene, 1, tmp_path / "a"))
        b = read_png(_render(scene, 24, tmp_path / "b"))
    finally:
        bpy.app.handlers.render_post.remove(record)
    assert seen == [96 * 96, 96 * 96]  # rendered at the render resolution...
    assert len(obj.data.vertices) == 48 * 48  # ...and back to the viewport's afterwards
    for img in (a, b):
        assert img.shape == (SIZE[1], SIZE[0], 3) and np.all(np.isfinite(img))
        assert 0.05 < img.mean() < 0.95
        water = img[: SIZE[1] // 2]  # rows start at the bottom: the lower half is sea
        assert water.std() > 0.01  # waves, not a flat colour
        assert water[..., 2].mean() > water[..., 0].mean()  # water reflects a blue sky
    assert np.abs(a - b)[: SIZE[1] // 2].mean() > 0.005  # the sea moved in one second


def test_saved_blend_renders_the_same_frame_in_a_fresh_process(scene, tmp_path):
    import bpy

    scene = _scene(preset="seed_report", vertex_resolution=32, render_vertex_resolution=64)
    here = _render(scene, 7, tmp_path / "here")
    blend = tmp_path / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    scene.frame_set(30)  # leave the live scene elsewhere: the file must not depend on it
    proc = run_python(
        [
            "-m",
            "ocean_gerstner",
            "render",
            "--blend",
            str(blend),
            "--frames",
            "7",
            "--out",
            str(tmp_path / "there"),
        ]
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "rendered 1 frames" in proc.stdout
    there = tmp_path / "there" / here.name
    np.testing.assert_array_equal(read_png(there), read_png(here))


def test_lagoon_floor_shows_through_the_water_in_cycles(scene, tmp_path):
    """The sandy floor 2.5 m down brightens the lagoon. On Blender 4.2 it stayed black in
    Cycles: shadow rays skipped the water (`visible_shadow` off) but stayed inside its
    volume, so neither sun nor sky reached the floor."""
    import bpy

    scene = _scene(preset="shallow_lagoon", vertex_resolution=48, render_vertex_resolution=48)
    s = bpy.data.objects["Ocean"].ocean_gerstner
    near = slice(0, SIZE[1] // 3)  # rows start at the bottom: water close under the camera
    with_floor = read_png(_render(scene, 12, tmp_path / "floor"))[near].mean()
    s.add_floor = False
    deep = read_png(_render(scene, 12, tmp_path / "deep"))[near].mean()
    print(f"lagoon near water: {with_floor:.3f} over the floor, {deep:.3f} without it")
    assert with_floor > deep + 0.1
