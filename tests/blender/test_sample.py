"""ocean_gerstner.sample: the sea at world points, checked against the mesh the frame handler
wrote (its vertices are surface points), the mesh's motion between subframes (velocity) and the
core's analytic wave."""

import numpy as np
import pytest
from bpy_session import attribute, positions, run_python

pytestmark = pytest.mark.blender


def _ocean(scene, **kwargs):
    import bpy

    args = dict(size=120.0, tile_size=120.0, vertex_resolution=65, resolution="64")
    args.update(kwargs)
    assert bpy.ops.ocean_gerstner.add(
        add_camera=False, add_sun=False, add_sky=False, add_horizon=False, **args
    ) == {"FINISHED"}
    obj = bpy.context.object
    # Moved, turned about Z, scaled, on its own clock: sample must see all of it.
    obj.location = (31.0, -17.0, 2.5)
    obj.rotation_euler = (0.0, 0.0, 0.6)
    obj.scale = (1.25, 1.25, 1.25)
    obj.ocean_gerstner.time_speed = 0.8
    obj.ocean_gerstner.time_offset = 4.0
    scene.frame_set(scene.frame_current)  # matrix_world follows location after an update
    return obj


def _world_vertices(obj):
    m = np.array(obj.matrix_world)
    return positions(obj) @ m[:3, :3].T + m[:3, 3]


@pytest.mark.parametrize("model", ["FFT", "GERSTNER", "SEED_REPORT"])
def test_sample_at_the_written_vertices_returns_their_heights_and_normals(scene, model):
    import ocean_gerstner

    obj = _ocean(scene, model=model, wave_count=16)
    rng = np.random.default_rng(1)
    for frame in (9, 2):
        scene.frame_set(frame)
        world = _world_vertices(obj)
        pick = rng.choice(len(world), 400, replace=False)
        got = ocean_gerstner.sample(obj, world[pick], frame)
        assert got.converged.all()
        relief = np.ptp(world[:, 2])
        assert relief > 0.02  # a sea, not a plane
        # float32 vertices of a mesh up to 120 m across: a few micrometres
        np.testing.assert_allclose(got.height, world[pick, 2], rtol=0, atol=2e-5)
        m = np.array(obj.matrix_world)[:3, :3]
        normal = attribute(obj, "ocean_normal", 3)[pick] @ np.linalg.inv(m)
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        np.testing.assert_allclose(got.normal, normal, rtol=0, atol=2e-4)


@pytest.mark.parametrize("model", ["FFT", "GERSTNER"])
def test_velocity_is_the_motion_of_the_written_surface_particles(scene, model):
    """The vertices are water particles (fixed rest points): their central difference over a
    fifth of a frame is the surface velocity at their position, per scene second."""
    import ocean_gerstner

    obj = _ocean(scene, model=model, wave_count=16)
    fps = scene.render.fps / scene.render.fps_base
    h = 0.1
    scene.frame_set(19, subframe=1 - h)  # subframes are in [0, 1)
    before = _world_vertices(obj)
    scene.frame_set(20, subframe=h)
    after = _world_vertices(obj)
    scene.frame_set(20)
    now = _world_vertices(obj)
    pick = np.random.default_rng(2).choice(len(now), 300, replace=False)
    want = (after - before)[pick] / (2 * h / fps)
    got = ocean_gerstner.sample(obj, now[pick], 20).velocity
    assert np.abs(want).max() > 0.05
    # float32 positions (~8 µm at 100 m) differenced over 8 ms: ~1e-3 m/s of rounding
    np.testing.assert_allclose(got, want, rtol=0, atol=3e-3 + 1e-3 * np.abs(want).max())


def test_single_sine_wave_height_is_the_analytic_wave(scene):
    """One Gerstner wave without steepness is the sine A cos(k·x − ωt + φ) in the ocean's
    frame: sample at arbitrary world points, beyond the mesh too."""
    import ocean_gerstner
    from ocean_gerstner.blender import surface

    obj = _ocean(scene, model="GERSTNER", wave_count=1)
    obj.ocean_gerstner.steepness = 0.0
    waves = surface.local_surface(obj).waves
    (a,), (k,), (w,), (phi,) = waves.amplitude, waves.wavevector, waves.omega, waves.phase
    pts = np.random.default_rng(3).uniform(-300, 300, (200, 2))
    got = ocean_gerstner.sample(obj, pts, 13.5)
    m = np.array(obj.matrix_world)
    local = (pts - m[:2, 3]) @ np.linalg.inv(m[:2, :2]).T
    t = 13.5 / 24 * 0.8 + 4.0
    want = m[2, 3] + 1.25 * a * np.cos(local @ k - w * t + phi)
    # the float32 object matrix: micrometres at these distances
    np.testing.assert_allclose(got.height, want, rtol=0, atol=5e-6)


def test_bad_calls_raise_value_errors_naming_the_problem(scene):
    import bpy

    import ocean_gerstner

    obj = _ocean(scene, model="SEED_REPORT")
    with pytest.raises(ValueError, match="shape"):
        ocean_gerstner.sample(obj, np.zeros((3, 4)))
    empty = bpy.data.objects.new("Empty", None)
    with pytest.raises(ValueError, match="not an ocean"):
        ocean_gerstner.sample(empty, np.zeros((1, 2)))
    obj.rotation_euler = (0.2, 0.0, 0.0)
    bpy.context.view_layer.update()
    with pytest.raises(ValueError, match="tilted"):
        ocean_gerstner.sample(obj, np.zeros((1, 2)))


def test_sample_is_importable_without_blender():
    proc = run_python(
        "import sys; sys.modules['bpy'] = None\n"
        "import ocean_gerstner\n"
        "assert callable(ocean_gerstner.sample) and ocean_gerstner.sample.__doc__\n"
        "print(sorted(m for m in sys.modules if m.startswith('ocean_gerstner.blender')))"
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip() == "[]"
