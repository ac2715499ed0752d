"""The sea floor's per-frame caustics and the tile foam image, and what the updater skips:
hidden objects, fields nothing consumes, engines rebuilt only on parameter change."""

import numpy as np
import pytest
from bpy_session import positions, water_fresnel

pytestmark = pytest.mark.blender


def _add(**kwargs):
    import bpy

    assert bpy.ops.ocean_gerstner.add(**kwargs) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def _pixels(image):
    w, h = image.size
    px = np.empty(w * h * 4, dtype=np.float32)
    image.pixels.foreach_get(px)
    return px.reshape(h, w, 4)[..., 0].T  # [x, y], like the core's grids


def _counts():
    import bpy

    return {
        name: len(getattr(bpy.data, name))
        for name in ("objects", "meshes", "materials", "images", "node_groups", "lights", "cameras")
    }


def test_lagoon_floor_shows_caustics_that_move_and_conserve_the_light(scene):
    obj = _add(preset="shallow_lagoon", size=40.0, vertex_resolution=129)  # on the tile grid
    s = obj.ocean_gerstner
    from ocean_gerstner.blender import floor

    sea_floor = floor.find_floor(obj)
    assert sea_floor is not None and sea_floor.parent == obj
    assert sea_floor.matrix_world.translation.z == pytest.approx(obj.location.z - s.floor_depth)
    xs = [v.co.x for v in sea_floor.data.vertices]
    assert min(xs) == pytest.approx(-s.size / 2) and max(xs) == pytest.approx(s.size / 2)
    sun = next(o for o in scene.objects if o.type == "LIGHT")
    to_sun = sun.matrix_world.to_3x3().col[2].normalized()
    image = sea_floor.data.materials[0].node_tree.nodes["Caustics"].image
    scene.frame_set(10)
    a = _pixels(image).copy()
    scene.frame_set(11)
    b = _pixels(image)
    assert a.shape == (int(s.resolution),) * 2  # the tile's resolution, which this mesh shows
    assert np.all(np.isfinite(a)) and a.min() >= 0
    assert a.std() > 0.05 * a.mean()  # focused light, not a flat floor
    assert np.abs(a - b).mean() > 0.01 * a.mean()  # and it moves
    # Its mean is the transmitted fraction of the sun's flux: 1 - F for a flat sea, a little
    # different for a wavy one (slopes turn facets towards and away from the sun).
    flat = 1 - water_fresnel(to_sun.z)
    print(
        f"caustics: mean {a.mean():.4f} (flat sea 1 - F = {flat:.4f}), "
        f"std/mean {a.std() / a.mean():.2f}, max/mean {a.max() / a.mean():.2f}"
    )
    assert a.mean() == pytest.approx(flat, rel=0.05)


def test_floor_is_reused_hidden_when_off_and_caustics_only_when_shown(scene, monkeypatch):
    import bpy

    from ocean_gerstner.blender import floor

    obj = _add(preset="shallow_lagoon", vertex_resolution=32)
    for _ in range(3):
        assert bpy.ops.ocean_gerstner.apply_preset(preset="shallow_lagoon") == {"FINISHED"}
    assert len([o for o in bpy.data.objects if floor.FLOOR_TAG in o]) == 1
    assert len(bpy.data.node_groups) == 1 and "Ocean Water" in bpy.data.node_groups
    assert sorted(m.name for m in bpy.data.materials) == ["Ocean Floor", "Ocean Water"]

    calls = []
    real = floor.caustics.caustic_image
    monkeypatch.setattr(
        floor.caustics, "caustic_image", lambda *a, **k: calls.append(1) or real(*a, **k)
    )
    scene.frame_set(3)
    assert len(calls) == 1
    obj.ocean_gerstner.caustics_enabled = False
    scene.frame_set(4)
    obj.ocean_gerstner.add_floor = False  # hidden, not deleted
    obj.ocean_gerstner.caustics_enabled = True
    sea_floor = floor.find_floor(obj)
    assert sea_floor is not None and sea_floor.hide_render and sea_floor.hide_viewport
    scene.frame_set(5)
    assert len(calls) == 1  # neither with caustics off nor with the floor hidden
    obj.ocean_gerstner.add_floor = True
    obj.ocean_gerstner.floor_depth = 1.5
    assert sea_floor.location.z == pytest.approx(-1.5) and not sea_floor.hide_render
    assert len(calls) == 3  # shown again, then the new depth: each re-projected at once


def test_failed_add_with_a_floor_leaves_nothing_behind(scene, monkeypatch):
    import bpy

    from ocean_gerstner.blender import runtime

    def refuse(*args, **kwargs):
        raise ValueError("resolution = 4096 needs more memory than the budget allows")

    monkeypatch.setattr(runtime.OceanRuntime, "engine", refuse)
    before = _counts()
    with pytest.raises(RuntimeError, match="needs more memory"):
        bpy.ops.ocean_gerstner.add(preset="shallow_lagoon")
    assert _counts() == before


def test_tile_foam_image_is_the_tile_foam_only_when_asked(scene):
    import bpy

    from ocean_gerstner.core import FFTOcean, foam

    obj = _add(
        preset="north_atlantic_storm",
        size=800.0,
        vertex_resolution=257,
        add_camera=False,
        add_sky=False,
        add_sun=False,
    )
    s = obj.ocean_gerstner
    scene.frame_set(6)
    assert "Ocean Foam" not in bpy.data.images
    s.foam_decay_time = 0.0  # instantaneous foam: a function of this frame's Jacobian alone
    s.foam_image = True
    scene.frame_set(7)
    got = _pixels(bpy.data.images["Ocean Foam"])
    from ocean_gerstner.translate import ocean_params

    params = ocean_params(s)
    fps = scene.render.fps / scene.render.fps_base
    jac = FFTOcean(params).evaluate(7 / fps, fields=("jacobian",))["jacobian"]
    want = foam.coverage(jac, threshold=s.foam_threshold)
    assert want.max() > 0.5 and want.min() == 0  # the storm has foam, and clear water
    np.testing.assert_allclose(got, want, atol=1e-3)


def test_hidden_oceans_are_not_updated_for_what_hides_them(scene, tmp_path):
    import bpy

    from ocean_gerstner import cli

    shown = _add(size=50.0, vertex_resolution=12, render_vertex_resolution=24)
    hidden = _add(
        size=50.0,
        vertex_resolution=12,
        render_vertex_resolution=24,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    scene.frame_set(1)
    hidden.hide_viewport = True
    before = positions(hidden)
    scene.frame_set(30)
    np.testing.assert_array_equal(positions(hidden), before)  # viewport: skipped
    hidden.hide_viewport = False
    bpy.context.view_layer.update()  # the depsgraph handler catches up at once
    assert not np.array_equal(positions(hidden), before)

    hidden.hide_render = True
    seen = {}

    def record(sc, *_args):
        seen.update({o.name: len(o.data.vertices) for o in (shown, hidden)})

    cli.configure(scene, engine="CYCLES", size=(16, 16), samples=1, frames=(2, 2), denoise=False)
    bpy.app.handlers.render_post.append(record)
    try:
        cli.render_frames(scene, tmp_path, log=lambda line: None)
    finally:
        bpy.app.handlers.render_post.remove(record)
    assert seen == {shown.name: 24 * 24, hidden.name: 12 * 12}


def test_engines_are_built_once_per_parameter_set_and_only_consumed_fields_computed(
    scene, monkeypatch
):
    from ocean_gerstner.core import lattice, models

    built, asked = [], []

    class Counting(models.FFTOcean):
        def __init__(self, params, **kw):
            built.append(params)
            super().__init__(params, **kw)

    real = lattice.GridEvaluator.evaluate

    def evaluate(self, t, fields=("displacement", "normal"), **kw):
        asked.append(tuple(fields))
        return real(self, t, fields, **kw)

    monkeypatch.setattr(models, "FFTOcean", Counting)
    monkeypatch.setattr(lattice.GridEvaluator, "evaluate", evaluate)
    obj = _add(
        preset="moderate_sea", vertex_resolution=16, add_camera=False, add_sky=False, add_sun=False
    )
    s = obj.ocean_gerstner
    s.foam_enabled = False
    for frame in range(1, 6):
        scene.frame_set(frame)
    assert len(built) == 1  # h̃0 once, not per frame
    assert len(asked) >= 5  # every frame evaluated at the vertices...
    assert all("jacobian" not in f for f in asked[-5:])  # ...no foam, no floor: no Jacobian
    s.wind_speed = 12.0
    scene.frame_set(6)
    assert len(built) == 2 and built[-1].wind_speed == 12.0
    s.wind_speed = 10.0  # back to a parameter set the cache still holds
    assert len(built) == 2
    assert np.all(np.isfinite(positions(obj)))


def test_auto_detail_keeps_the_measured_error_within_the_budget(scene):
    """With Auto Detail the FFT resolution comes from the error budget: the mesh heights differ
    from the full tile the mesh can show (256², float64 core) by an RMS within the tolerance
    of Hs, and a looser budget takes fewer modes."""
    from ocean_gerstner import translate
    from ocean_gerstner.core import FFTOcean, spectra
    from ocean_gerstner.translate import ocean_params

    obj = _add(
        preset="moderate_sea",
        size=200.0,
        tile_size=200.0,
        vertex_resolution=257,
        resolution="256",
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    s = obj.ocean_gerstner
    fps = scene.render.fps / scene.render.fps_base
    reference = FFTOcean(ocean_params(s))
    omega = np.linspace(0.02, 40.0, 200001)
    hs = spectra.significant_wave_height(spectra.frequency_spectrum(reference.params, omega), omega)
    s.use_tolerance = True
    chosen = []
    for tolerance in (0.02, 0.06):
        s.tolerance = tolerance
        scene.frame_set(4)
        n = translate.engine_detail(s).params.resolution
        want = reference.evaluate(4 / fps, fields=("displacement",))["displacement"][..., 2]
        got = positions(obj)[:, 2].reshape(257, 257)[:-1, :-1]  # vertex i: node i - 128
        got = np.roll(got, -128, axis=(0, 1))
        error = np.sqrt(np.mean((got - want) ** 2)) / hs
        print(f"auto detail: tolerance {tolerance}: N = {n}, measured RMS error {error:.4f} Hs")
        assert error <= 1.25 * tolerance, (tolerance, n, error)
        chosen.append(n)
    assert 256 > chosen[0] > chosen[1]
