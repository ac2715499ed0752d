"""Seamless loops in Blender: the loop period as seconds or frames, frames one loop apart
identical, a loop under 2 frames refused with the field named."""

import numpy as np
import pytest
from bpy_session import attribute, positions

pytestmark = pytest.mark.blender


@pytest.mark.parametrize("model", ["FFT", "GERSTNER", "SEED_REPORT"])
def test_frames_one_loop_apart_are_identical(scene, model):
    import bpy

    assert bpy.ops.ocean_gerstner.add(preset="calm_lake", model=model) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    s = obj.ocean_gerstner
    scene.render.fps, scene.render.fps_base = 25, 1.0
    s.time_speed = 0.5
    s.loop_frames = 100  # 100 frames at 25 fps and half speed: 2 ocean seconds
    assert s.loop_period == pytest.approx(2.0)
    assert s.loop_frames == 100
    assert s.last_error == ""
    shots = {}
    for frame in (7, 107, 207, 57):
        scene.frame_set(frame)
        shots[frame] = positions(obj), attribute(obj, "ocean_normal", 3)
    for frame in (107, 207):
        for a, b in zip(shots[7], shots[frame], strict=True):
            np.testing.assert_allclose(a, b, atol=2e-6)
    assert np.abs(shots[57][0] - shots[7][0]).max() > 1e-4  # half a loop on, the sea moved


def test_a_loop_under_two_frames_is_refused(scene):
    import bpy

    assert bpy.ops.ocean_gerstner.add(preset="calm_lake") == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    scene.render.fps = 24
    obj.ocean_gerstner.loop_period = 0.05
    assert "loop_period = 0.05 s is shorter than 2 frames" in obj.ocean_gerstner.last_error
    obj.ocean_gerstner.loop_period = 0.0
    assert obj.ocean_gerstner.last_error == ""
