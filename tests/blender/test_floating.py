"""Float on Ocean through Blender: the operator, the frame handler's poses against the analytic
sine wave, determinism, baking to keyframes, bad input and a deleted ocean (also across a save
and reload)."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.blender


def _sine_ocean():
    """A Gerstner ocean of one wave without steepness: the sine A cos(k·x − ωt + φ)."""
    import bpy

    assert bpy.ops.ocean_gerstner.add(
        model="GERSTNER",
        wave_count=1,
        size=100.0,
        vertex_resolution=33,
        add_camera=False,
        add_sun=False,
        add_sky=False,
        add_horizon=False,
    ) == {"FINISHED"}
    ocean = bpy.context.object
    ocean.ocean_gerstner.steepness = 0.0
    return ocean


def _boat(location=(10.0, 5.0, 0.0), size=(2.0, 1.0, 0.6), heading=0.0):
    import bpy

    bpy.ops.mesh.primitive_cube_add(size=1.0, location=location)
    boat = bpy.context.object
    boat.scale = size
    boat.rotation_euler = (0.0, 0.0, heading)
    return boat


def _float(boats, ocean, **kwargs):
    import bpy

    for o in bpy.context.view_layer.objects:
        o.select_set(o in boats or o == ocean)
    bpy.context.view_layer.objects.active = ocean
    return bpy.ops.ocean_gerstner.float(**kwargs)


def _wave(ocean):
    from ocean_gerstner.blender import surface

    w = surface.local_surface(ocean).waves
    return w.amplitude[0], w.wavevector[0], w.omega[0], w.phase[0]


def test_heave_and_pitch_on_a_sine_wave_follow_the_wave(scene):
    """A hull short against the wave (1 m on a 30 m wave) rides it: heave A cos θ within 1 % of
    A and pitch and roll the slope angles atan(−A k̂·k sin θ) within 1°."""
    ocean = _sine_ocean()
    boat = _boat(size=(1.0, 0.5, 0.3), heading=0.4)
    assert _float([boat], ocean) == {"FINISHED"}
    boat.ocean_float.response_time = 0.0
    a, k, w, phi = _wave(ocean)
    assert 2 * math.pi / np.linalg.norm(k) > 20 * 1.0 and a > 0.1
    fps = scene.render.fps / scene.render.fps_base
    heave_err, pitch_err, roll_err = [], [], []
    for frame in range(1, 97, 5):
        scene.frame_set(frame)
        m = np.array(boat.matrix_world)
        theta = k @ m[:2, 3] - w * frame / fps + phi
        heave_err.append(m[2, 3] - a * math.cos(theta))
        grad = -a * k * math.sin(theta)
        forward = np.array([math.cos(0.4), math.sin(0.4)])
        port = np.array([-forward[1], forward[0]])
        x_axis, y_axis = m[:3, 0] / np.linalg.norm(m[:3, 0]), m[:3, 1] / np.linalg.norm(m[:3, 1])
        pitch_err.append(math.asin(x_axis[2]) - math.atan(grad @ forward))
        roll_err.append(math.asin(y_axis[2]) - math.atan(grad @ port))
        np.testing.assert_allclose(m[:2, 3], (10.0, 5.0), atol=1e-6)  # it only heaves
    print(
        f"sine wave A = {a:.3f} m: heave error max {np.abs(heave_err).max() / a:.2%} of A, "
        f"pitch {np.degrees(np.abs(pitch_err).max()):.3f}°, "
        f"roll {np.degrees(np.abs(roll_err).max()):.3f}°"
    )
    assert np.abs(heave_err).max() < 0.01 * a
    assert np.degrees(np.abs(pitch_err).max()) < 1.0
    assert np.degrees(np.abs(roll_err).max()) < 1.0


def _moving_boat(scene):
    ocean = _sine_ocean()
    boat = _boat(location=(0.0, 0.0, 0.0), size=(4.0, 1.5, 1.0))
    for frame, x, yaw in ((1, -20.0, 0.0), (60, 25.0, 0.5)):
        boat.location = (x, 0.3 * x, 0.0)
        boat.rotation_euler = (0.0, 0.0, yaw)
        boat.keyframe_insert("location", frame=frame)
        boat.keyframe_insert("rotation_euler", frame=frame)
    assert _float([boat], ocean) == {"FINISHED"}
    boat.ocean_float.response_time = 0.6
    boat.ocean_float.lock_heading = False
    scene.frame_start, scene.frame_end = 1, 60
    return ocean, boat


def test_a_pose_depends_on_its_frame_alone(scene):
    from ocean_gerstner.blender import runtime

    _, boat = _moving_boat(scene)
    scene.frame_set(33)
    alone = np.array(boat.matrix_world)
    for frame in list(range(1, 33)) + [50, 2]:
        scene.frame_set(frame)
    runtime.clear()
    scene.frame_set(33)
    np.testing.assert_array_equal(np.array(boat.matrix_world), alone)
    # the water moves it: away from its own transform, following its keys in x, y
    assert abs(boat.delta_location[2]) > 1e-4 and np.abs(boat.delta_rotation_euler[:2]).max() > 0


def test_kept_poses_follow_every_edit_they_depend_on(scene):
    # Poses are kept per frame (and fitted POSE_BLOCK at a time): after each edit below, a
    # frame played before shows the pose a fresh process computes for the edited scene, not
    # the kept one; played again with nothing edited, it keeps its pose bit for bit.
    from ocean_gerstner.blender import animation, floating, runtime, surface

    ocean, boat = _moving_boat(scene)
    for frame in (31, 32, 33):
        scene.frame_set(frame)

    def pose(fresh=False):
        if fresh:  # as a new process would: nothing kept
            floating._caches_of.clear()
            surface.forget()
            runtime.clear()
        (p,) = floating.poses(boat, scene, [33])
        return np.concatenate([p.location, p.rotation.ravel()])

    np.testing.assert_array_equal(pose(), pose())
    fc = next(
        c for c in animation._fcurves(boat) if (c.data_path, c.array_index) == ("location", 1)
    )
    edits = {
        "a key moved": lambda: setattr(fc.keyframe_points[1].co, "y", 12.0),
        "an interpolation": lambda: setattr(fc.keyframe_points[0], "interpolation", "CONSTANT"),
        "the draft": lambda: setattr(boat.ocean_float, "draft", 0.4),
        "the response": lambda: setattr(boat.ocean_float, "response_time", 0.3),
        "the heading lock": lambda: setattr(boat.ocean_float, "lock_heading", True),
        "the wind": lambda: setattr(ocean.ocean_gerstner, "wind_speed", 14.0),
        "the ocean moved": lambda: setattr(ocean, "location", (3.0, -2.0, 0.5)),
    }
    for name, edit in edits.items():
        before = pose()
        edit()
        scene.frame_set(32)
        scene.frame_set(33)
        now = pose()
        assert not np.array_equal(now, before), name
        np.testing.assert_array_equal(now, pose(fresh=True), err_msg=name)


def test_the_frame_handler_poses_on_the_sea_the_ocean_shows(scene):
    # surface.shown_surface (the handler's fast path) is the surface local_surface gives for
    # the current settings, or None where it could not know it: before any update, after a
    # switch between viewport and render engines, with an error.
    from ocean_gerstner.blender import runtime, surface

    ocean, _ = _moving_boat(scene)
    scene.frame_set(5)
    assert surface.shown_surface(ocean) is surface.local_surface(ocean)
    ocean.ocean_gerstner.wind_speed = 12.0  # the edit updates the ocean at once
    assert surface.shown_surface(ocean) is surface.local_surface(ocean)
    runtime.flags.rendering = True
    try:
        assert surface.shown_surface(ocean) is None  # the last update drew the viewport
    finally:
        runtime.flags.rendering = False
    ocean.ocean_gerstner.last_error = "Ocean: something"
    assert surface.shown_surface(ocean) is None
    ocean.ocean_gerstner.last_error = ""
    runtime.clear()
    assert surface.shown_surface(ocean) is None  # nothing evaluated yet


def test_bake_writes_the_live_motion_as_keyframes_and_stops_floating(scene):
    import bpy

    _, boat = _moving_boat(scene)
    live = {}
    for frame in (1, 17, 42, 60):
        scene.frame_set(frame)
        live[frame] = np.array(boat.matrix_world)
    for o in bpy.context.view_layer.objects:
        o.select_set(o == boat)
    assert bpy.ops.ocean_gerstner.float_bake() == {"FINISHED"}
    assert not boat.ocean_float.enabled
    assert tuple(boat.delta_location) == (0, 0, 0) and tuple(boat.delta_rotation_euler) == (0, 0, 0)
    for frame, want in live.items():
        scene.frame_set(frame)
        np.testing.assert_allclose(np.array(boat.matrix_world), want, atol=2e-5)


def test_bad_input_is_reported_and_changes_nothing(scene):
    import bpy

    ocean = _sine_ocean()
    empty = bpy.data.objects.new("Marker", None)
    scene.collection.objects.link(empty)
    flat = _boat(size=(0.0, 3.0, 1.0))  # a footprint with no length
    boat = _boat()
    for bad in ([empty, boat], [flat, boat]):
        with pytest.raises(RuntimeError, match="no mesh|zero-size"):
            _float(bad, ocean)
        for o in bad:
            assert not o.ocean_float.enabled and o.ocean_float.ocean is None
            assert tuple(o.delta_location) == (0, 0, 0)
    for o in bpy.context.view_layer.objects:
        o.select_set(o == boat)
    bpy.context.view_layer.objects.active = boat
    with pytest.raises(RuntimeError, match="select floating"):
        bpy.ops.ocean_gerstner.float_bake()


def test_a_deleted_ocean_stops_the_float_with_its_reason_also_after_reload(scene, tmp_path):
    import bpy

    ocean = _sine_ocean()
    boat = _boat()
    assert _float([boat], ocean) == {"FINISHED"}
    scene.frame_set(7)
    assert boat.delta_location[2] != 0
    name, path = boat.name, str(tmp_path / "floating.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)  # still floating after a reload
    boat = bpy.data.objects[name]
    assert boat.ocean_float.enabled and boat.ocean_float.last_error == ""
    assert boat.delta_location[2] != 0
    bpy.data.objects.remove(bpy.data.objects["Ocean"])
    bpy.context.scene.frame_set(8)  # no exception: the handler stops it
    assert "deleted" in boat.ocean_float.last_error
    assert tuple(boat.delta_location) == (0, 0, 0)
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.open_mainfile(filepath=path)
    boat = bpy.data.objects[name]
    assert "deleted" in boat.ocean_float.last_error  # the panel shows it after the load
    assert tuple(boat.delta_location) == (0, 0, 0)


def test_the_band_limit_is_in_world_wavelengths_on_a_scaled_ocean():
    # An ocean scaled 2× holds local waves of 3 m and 12 m as world waves of 6 m and 24 m: a
    # world cut at 10 m keeps the long one only, whatever the local units.
    from ocean_gerstner.blender import surface
    from ocean_gerstner.core import WaveSet, dispersion, query

    k = 2 * math.pi / np.array([3.0, 12.0])
    waves = WaveSet([0.1, 0.5], np.column_stack([k, 0 * k]), np.sqrt(dispersion.GRAVITY * k),
                    [0.2, 1.0], [0.0, 0.0])  # fmt: skip
    long = WaveSet([0.5], [[k[1], 0.0]], [math.sqrt(dispersion.GRAVITY * k[1])], [1.0], [0.0])
    matrix = np.diag([2.0, 2.0, 2.0, 1.0])
    world = surface.WorldSurface(query.as_surface(waves), matrix, 1.0, 0.0)
    band = world.band_limited(2 * math.pi / 10.0)
    assert band is world.band_limited(2 * math.pi / 10.0)
    want = surface.WorldSurface(query.as_surface(long), matrix, 1.0, 0.0)
    pts = np.random.default_rng(2).uniform(-30, 30, (20, 2))
    np.testing.assert_allclose(query.heights(band, pts, 3.0), query.heights(want, pts, 3.0),
                               atol=1e-9)  # fmt: skip
    full = query.heights(world, pts, 3.0)
    assert np.abs(full - query.heights(band, pts, 3.0)).max() > 0.05  # the 6 m wave was there
