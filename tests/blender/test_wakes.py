"""Wakes in the written mesh: a boat crossing the ocean displaces the water behind it and leaves
the water ahead untouched, its foam trail fades with the ocean's foam decay time, a frame does
not depend on the frames before, and only the vertices inside the wake's bounds are evaluated."""

import math

import numpy as np
import pytest
from bpy_session import attribute, positions

pytestmark = pytest.mark.blender

SPEED = 5.0  # m/s along +x


def _scene_with_boat(scene, wake=True):
    import bpy

    assert bpy.ops.ocean_gerstner.add(
        model="SEED_REPORT",  # centimetre waves: the wake stands out
        size=120.0,
        vertex_resolution=241,
        add_camera=False,
        add_sun=False,
        add_sky=False,
        add_horizon=False,
    ) == {"FINISHED"}
    ocean = bpy.context.object
    bpy.ops.mesh.primitive_cube_add(size=1.0)
    boat = bpy.context.object
    boat.scale = (6.0, 2.4, 1.0)
    scene.frame_start, scene.frame_end = 1, 48
    fps = scene.render.fps / scene.render.fps_base
    for frame in (1, 48):
        boat.location = (-30.0 + SPEED * (frame - 1) / fps, 0.0, 0.0)
        boat.keyframe_insert("location", frame=frame)
    for o in bpy.context.view_layer.objects:
        o.select_set(o in (boat, ocean))
    bpy.context.view_layer.objects.active = ocean
    assert bpy.ops.ocean_gerstner.float(wake=wake) == {"FINISHED"}
    from ocean_gerstner.blender import animation

    for fc in animation._fcurves(boat):  # it has been crossing at SPEED before frame 1
        fc.extrapolation = "LINEAR"
        for key in fc.keyframe_points:
            key.interpolation = "LINEAR"
    return ocean, boat


def _rest(ocean):
    return attribute(ocean, "ocean_rest", 3)[:, :2]


def test_the_wake_displaces_the_water_behind_the_boat_and_not_ahead(scene):
    ocean, boat = _scene_with_boat(scene)
    scene.frame_set(40)
    with_wake = positions(ocean)
    x = boat.matrix_world.translation.x
    boat.ocean_float.wake = False
    scene.frame_set(41)
    scene.frame_set(40)
    diff = np.abs(with_wake - positions(ocean))
    rest = _rest(ocean)
    behind = rest[:, 0] - x
    # inside Kelvin's wedge (19.47°), 10-40 m astern
    wedge = (behind < -10) & (behind > -40) & (np.abs(rest[:, 1]) < -behind * math.tan(0.34))
    ahead = behind > 4 * boat.ocean_float.wake_radius + 8
    print(f"wake: max |dz| astern {diff[wedge, 2].max():.3f} m, ahead {diff[ahead].max():.1e} m")
    assert diff[wedge, 2].max() > 0.03
    assert np.all(diff[ahead] == 0)


def test_the_foam_trail_fades_with_the_oceans_foam_decay_time(scene):
    """Behind the bow the trail at age a holds e^{−a/τ} of the foam laid there (its streaks
    also widen with age, the same for both τ): the ratio of two τ's trails is the ratio of
    their fades."""
    ocean, boat = _scene_with_boat(scene)
    scene.frame_set(40)
    x = boat.matrix_world.translation.x
    rest = _rest(ocean)
    on_track = np.flatnonzero((np.abs(rest[:, 1]) < 0.3) & (rest[:, 0] < x - 12))
    trail, sea = {}, {}
    for tau in (2.0, 4.0):
        ocean.ocean_gerstner.foam_decay_time = tau
        for wake, out in ((True, trail), (False, sea)):
            boat.ocean_float.wake = wake
            scene.frame_set(40)
            out[tau] = attribute(ocean, "ocean_foam", 1)[on_track]
    age = (x - rest[on_track, 0]) / SPEED
    # unsaturated, and where the written maximum of the sea's foam and the trail's is the trail
    keep = (trail[2.0] > 1e-3) & (trail[4.0] < 0.9)
    keep &= (trail[2.0] > sea[2.0]) & (trail[4.0] > sea[4.0])
    assert keep.sum() > 5
    want = -age[keep] * (1 / 2.0 - 1 / 4.0)
    got = np.log(trail[2.0][keep] / trail[4.0][keep])
    np.testing.assert_allclose(got, want, rtol=0.15, atol=0.05)


def test_a_wake_frame_depends_on_its_frame_alone(scene):
    from ocean_gerstner.blender import runtime, wakes

    ocean, _ = _scene_with_boat(scene)
    scene.frame_set(30)
    alone = positions(ocean), attribute(ocean, "ocean_foam", 1)
    for frame in (1, 2, 3, 29, 31, 47):
        scene.frame_set(frame)
    runtime.clear()
    wakes.on_load_post()  # rebuilt from nothing
    scene.frame_set(30)
    np.testing.assert_array_equal(positions(ocean), alone[0])
    np.testing.assert_array_equal(attribute(ocean, "ocean_foam", 1), alone[1])


def test_only_the_vertices_inside_the_wake_bounds_are_evaluated(scene, monkeypatch):
    # Its visible bounds: on a steady frame, those of the pattern over its floors.
    from ocean_gerstner.core import wake

    ocean, boat = _scene_with_boat(scene)
    boat.ocean_float.wake_history = 3.0
    counted = []
    evaluate_grid = wake.KelvinWake.evaluate_grid

    def counting(self, xs, ys, t, fields=wake.GRID_FIELDS, **kwargs):  # the mesh: its axes
        counted.append((len(xs) * len(ys), self.visible_bounds(t)))
        return evaluate_grid(self, xs, ys, t, fields, **kwargs)

    monkeypatch.setattr(wake.KelvinWake, "evaluate_grid", counting)
    scene.frame_set(12)
    ((count, box),) = counted
    rest = _rest(ocean)
    inside = (rest[:, 0] >= box[0]) & (rest[:, 0] <= box[2])
    inside &= (rest[:, 1] >= box[1]) & (rest[:, 1] <= box[3])
    assert count == inside.sum() < 0.5 * len(rest)


def test_a_steady_crossing_is_steady_on_every_frame_of_its_range(scene):
    # Its path starts the history and the core's fade time before the range and ends the fade
    # time after it: no frame of the range sees the path's ends, each is a boat-frame gather.
    from ocean_gerstner import translate
    from ocean_gerstner.blender import animation, wakes

    ocean, boat = _scene_with_boat(scene)
    _, built = wakes.wake_of(boat, ocean, scene)
    fps = animation.fps(scene)
    for frame in (scene.frame_start, 24, scene.frame_end):
        speed, heading = built.steady(translate.ocean_time(frame, fps, ocean.ocean_gerstner))
        assert speed == pytest.approx(SPEED, rel=1e-3)
        np.testing.assert_allclose(heading, [1.0, 0.0], atol=1e-6)


def test_a_turned_and_moved_ocean_gets_the_same_wake_in_its_own_axes():
    # wakes.add on an unrotated ocean at world points, and on one turned by 0.7 rad and moved
    # at the same points in its own axes: the displacements and normals are the same vectors.
    from ocean_gerstner.blender import wakes
    from ocean_gerstner.core import wake

    times = np.arange(0.0, 40.0, 1 / 24)
    w = wake.KelvinWake(times, np.stack([SPEED * times, 0 * times], 1), radius=1.2, history=8.0)
    t = 25.0
    x, y = np.meshgrid(np.linspace(SPEED * t - 40, SPEED * t + 5, 90), np.linspace(-20, 20, 80))
    world = np.stack([x.ravel(), y.ravel()], axis=1)
    c, s = math.cos(0.7), math.sin(0.7)
    rot, shift = np.array([[c, -s], [s, c]]), np.array([3.0, -2.0])
    matrix = np.eye(4)
    matrix[:2, :2], matrix[:2, 3] = rot, shift
    out = {}
    for name, m, rest_xy in (
        ("world", np.eye(4), world),
        ("turned", matrix, (world - shift) @ rot),
    ):
        rest = np.column_stack([rest_xy, np.zeros(len(rest_xy))])
        pos = np.zeros((len(rest), 3), np.float32)
        normals = np.tile(np.array([0, 0, 1], np.float32), (len(rest), 1))
        foam = wakes.add([w], m, t, rest, pos, normals, np.zeros(len(rest), np.float32))
        out[name] = pos, normals, foam
    (pos_w, n_w, foam_w), (pos_t, n_t, foam_t) = out["world"], out["turned"]
    assert np.abs(pos_w[:, 2]).max() > 0.01
    # The two oceans' blocks of the wake's visible box differ at its edges, where the wake is
    # under its floors: it may be there in one and not in the other. Elsewhere the same.
    np.testing.assert_allclose(pos_t[:, :2] @ rot.T, pos_w[:, :2], atol=wake.FLOOR_LENGTH)
    np.testing.assert_allclose(pos_t[:, 2], pos_w[:, 2], atol=wake.FLOOR_LENGTH)
    np.testing.assert_allclose(n_t[:, :2] @ rot.T, n_w[:, :2], atol=wake.FLOOR_SLOPE)
    np.testing.assert_allclose(foam_t, foam_w, atol=wake.FLOOR_FOAM)
    same = (np.abs(pos_t[:, 2] - pos_w[:, 2]) <= 1e-5).mean()
    assert same > 0.95


def test_on_the_mesh_grid_the_wake_block_is_the_masked_points():
    # The mesh's grid takes the block of rows and columns inside the bounds (views) from its
    # world-axes table; the same points shuffled are no grid and go through the mask and the
    # boat-frame table: the same sea, point for point, within the tables' interpolation bound
    # ((π/16)²/2 of each field's peak; core/test_wake.py holds both to the exact sum).
    from ocean_gerstner.blender import mesh, wakes
    from ocean_gerstner.core import wake

    times = np.arange(0.0, 40.0, 1 / 24)
    w = wake.KelvinWake(times, np.stack([SPEED * times, 0 * times], 1), radius=1.2, history=8.0)
    t, n = 25.0, 97
    rest = np.zeros((n * n, 3), np.float32)
    rest[:, :2] = mesh.rest_xy(160.0, n) + [SPEED * t, 0.0]
    shuffle = np.random.default_rng(3).permutation(n * n)
    out = []
    for order in (np.arange(n * n), shuffle):
        pts = rest[order]
        pos = pts.copy()
        normals = np.tile(np.array([0, 0, 1], np.float32), (len(pts), 1))
        foam = wakes.add([w], np.eye(4), t, pts, pos, normals, np.zeros(len(pts), np.float32))
        undo = np.argsort(order)
        out.append((pos[undo], normals[undo], foam[undo]))
    assert wakes._grid_axes(rest) is not None and wakes._grid_axes(rest[shuffle]) is None
    touched = np.any(out[0][0] != rest, axis=1)
    assert 0.05 < touched.mean() < 0.9  # a block, not the whole sea
    bound = (np.pi / 16) ** 2 / 2
    flat = (rest, np.array([0, 0, 1], np.float32), 0.0)  # the sea without the wake
    for grid, masked, still in zip(*out, flat, strict=True):
        peak = np.abs(masked - still).max()
        assert peak > 0
        np.testing.assert_allclose(grid, masked, rtol=0, atol=bound * peak)
