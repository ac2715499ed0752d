"""A floating boat in tiny Cycles renders: the frame rendered alone is the frame rendered in
sequence, and renders pose it on the render engine's waves (not the viewport's)."""

import numpy as np
import pytest
from bpy_session import read_png

pytestmark = [pytest.mark.blender, pytest.mark.render]


def _scene():
    import bpy

    from ocean_gerstner import cli

    # Viewport and render meshes differ, so do their Gerstner sets (no wave below two spacings).
    assert bpy.ops.ocean_gerstner.add(
        model="GERSTNER", size=40.0, vertex_resolution=9, render_vertex_resolution=81,
        wave_count=32, add_horizon=False,
    ) == {"FINISHED"}  # fmt: skip
    ocean = bpy.context.object
    scene = bpy.context.scene
    bpy.ops.mesh.primitive_cube_add(size=1.0, location=(0.0, 0.0, 0.0))
    boat = bpy.context.object
    boat.scale = (4.0, 1.6, 1.0)
    for frame, x in ((1, -6.0), (8, 2.0)):
        boat.location = (x, 0.0, 0.0)
        boat.keyframe_insert("location", frame=frame)
    for o in scene.objects:
        o.select_set(o in (boat, ocean))
    bpy.context.view_layer.objects.active = ocean
    assert bpy.ops.ocean_gerstner.float(wake=True) == {"FINISHED"}
    boat.ocean_float.response_time = 0.2
    scene.camera.location = (0.0, -14.0, 6.0)
    scene.camera.rotation_euler = (1.15, 0.0, 0.0)
    cli.configure(scene, engine="CYCLES", size=(96, 54), samples=4, denoise=False)
    return scene, ocean, boat


def test_a_frame_renders_the_same_alone_and_in_sequence_on_the_render_waves(scene, tmp_path):
    import bpy

    from ocean_gerstner import cli
    from ocean_gerstner.blender import floating, runtime

    scene, ocean, boat = _scene()
    during = {}

    def record(sc, *_args):  # what the handler wrote for the render's depsgraph
        during[sc.frame_current] = np.array(boat.delta_location)

    bpy.app.handlers.render_post.append(record)
    try:
        scene.frame_start, scene.frame_end = 3, 5
        sequence = cli.render_frames(scene, tmp_path / "sequence", log=lambda line: None)
        runtime.clear()
        floating.on_load_post()  # nothing cached
        scene.frame_set(1)
        scene.frame_start = scene.frame_end = 4
        (alone,) = cli.render_frames(scene, tmp_path / "alone", log=lambda line: None)
    finally:
        bpy.app.handlers.render_post.remove(record)
    np.testing.assert_array_equal(read_png(alone), read_png(sequence[1]))
    runtime.flags.rendering = True
    try:
        (render_pose,) = floating.poses(boat, scene, [4])
    finally:
        runtime.flags.rendering = False
    (viewport_pose,) = floating.poses(boat, scene, [4])
    assert abs(render_pose.location[2] - viewport_pose.location[2]) > 1e-3
    np.testing.assert_allclose(
        during[4], render_pose.location - render_pose.own_location, atol=1e-6
    )
