"""The Add Ocean operator and the frame updater, checked against the core evaluated directly."""

import dataclasses
import math

import numpy as np
import pytest
from bpy_session import attribute, positions

pytestmark = pytest.mark.blender


def _add(**kwargs):
    import bpy

    assert bpy.ops.ocean_gerstner.add(**kwargs) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def _rest(size, n):
    axis = np.linspace(-size / 2, size / 2, n)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


def _core_expectation(settings, rest, t, resolution=None):
    """Displaced positions and normals from the core alone (float64). The mesh shows no wave
    shorter than two vertex spacings: Gerstner sets stop there."""
    from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet

    p = OceanParams(
        spectrum=settings.spectrum,
        wind_speed=settings.wind_speed,
        wind_direction=settings.wind_direction,
        fetch=settings.fetch,
        depth=settings.depth if settings.use_finite_depth else math.inf,
        spreading=settings.spreading,
        swell=settings.swell,
        tile_size=settings.tile_size,
        resolution=resolution or int(settings.resolution),
        choppiness=settings.choppiness,
        seed=settings.seed,
    )
    if settings.model == "FFT":
        f = FFTOcean(p).sample(rest, t, fields=("displacement", "normal"))
    elif settings.model == "GERSTNER":
        spacing = settings.size / (settings.vertex_resolution - 1)
        w = WaveSet.from_spectrum(
            p, count=settings.wave_count, steepness=settings.steepness, min_wavelength=2 * spacing
        )
        f = w.evaluate(rest, t, fields=("displacement", "normal"))
    else:
        # The report's plane is 4 units across: a plane L > 4 holds as many of its waves when
        # every length is L/4 times the printed one.
        scale = max(1.0, settings.size / 4.0)
        f = WaveSet.seed_report(scale).evaluate(rest, t, fields=("displacement", "normal"))
    pos = f["displacement"].copy()
    pos[:, :2] += rest
    return pos, f["normal"]


def test_default_call_builds_a_renderable_moderate_sea(scene):
    import bpy

    obj = _add()
    s = obj.ocean_gerstner
    assert s.is_ocean and s.model == "FFT" and s.preset == "moderate_sea"
    assert s.wind_speed == pytest.approx(10.0) and s.spectrum == "jonswap"
    n = s.vertex_resolution
    assert len(obj.data.vertices) == n * n and len(obj.data.polygons) == (n - 1) ** 2
    assert obj.data.materials[0].name == "Ocean Water"
    for name, kind in (
        ("ocean_normal", "FLOAT_VECTOR"),
        ("ocean_foam", "FLOAT"),
        ("ocean_rest", "FLOAT_VECTOR"),
    ):
        attr = obj.data.attributes[name]
        assert (attr.data_type, attr.domain) == (kind, "POINT")
    assert scene.camera is not None and scene.camera.type == "CAMERA"
    assert [o.data.type for o in scene.objects if o.type == "LIGHT"] == ["SUN"]
    assert scene.world is not None and any(
        node.bl_idname == "ShaderNodeTexSky" for node in scene.world.node_tree.nodes
    )
    assert scene.render.use_lock_interface
    # The camera sees the sea: the ocean's centre is in front of it (its -Z axis).
    bpy.context.view_layer.update()
    to_ocean = obj.location - scene.camera.location
    view = -scene.camera.matrix_world.to_3x3().col[2]
    assert to_ocean.normalized().dot(view) > 0.5


@pytest.mark.parametrize("model", ["FFT", "GERSTNER", "SEED_REPORT"])
def test_positions_after_frame_set_equal_the_core(scene, model):
    # 129 vertices over one 150 m tile: the mesh shows the preset's whole 128² FFT tile.
    obj = _add(
        model=model,
        size=150.0,
        tile_size=150.0,
        vertex_resolution=129,
        wave_count=24,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    s = obj.ocean_gerstner
    rest = _rest(s.size, s.vertex_resolution)
    np.testing.assert_allclose(attribute(obj, "ocean_rest", 3)[:, :2], rest, atol=1e-4)
    fps = scene.render.fps / scene.render.fps_base
    for frame in (7, 3, 50):
        scene.frame_set(frame)
        want_pos, want_normal = _core_expectation(s, rest, frame / fps)
        got = positions(obj)
        scale = np.abs(want_pos[:, 2]).max()
        assert scale > 0.02  # a real sea, not a flat plane (the report's waves are centimetres)
        np.testing.assert_allclose(got, want_pos, rtol=0, atol=1e-5 * 150 + 1e-4 * scale)
        got_normal = attribute(obj, "ocean_normal", 3)
        np.testing.assert_allclose(got_normal, want_normal, rtol=0, atol=2e-4)
        foam = attribute(obj, "ocean_foam", 1)
        assert np.all((foam >= 0) & (foam <= 1))


def test_time_speed_and_offset(scene):
    obj = _add(
        model="SEED_REPORT",
        size=60.0,
        vertex_resolution=16,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    s = obj.ocean_gerstner
    s.time_speed = 0.5
    s.time_offset = 3.0
    scene.frame_set(12)
    fps = scene.render.fps / scene.render.fps_base
    want, _ = _core_expectation(s, _rest(60.0, 16), 12 / fps * 0.5 + 3.0)
    np.testing.assert_allclose(positions(obj), want, atol=1e-4)


def test_a_frame_does_not_depend_on_the_frames_before(scene):
    obj = _add(size=100.0, vertex_resolution=32, add_camera=False, add_sun=False, add_sky=False)
    scene.frame_set(40)
    first = positions(obj), attribute(obj, "ocean_foam", 1)
    for frame in (3, 90, 41, 39, 0):
        scene.frame_set(frame)
    from ocean_gerstner.blender import runtime

    runtime.clear()  # also with the foam history rebuilt from nothing
    for frame in (12, 40):
        scene.frame_set(frame)
    np.testing.assert_array_equal(positions(obj), first[0])
    np.testing.assert_allclose(attribute(obj, "ocean_foam", 1), first[1], atol=1e-6)


def test_fft_tiles_across_a_plane_larger_than_the_tile(scene):
    # size = 2 L and 2m + 1 vertices per side: vertex i and i + m are one tile apart.
    m = 20
    obj = _add(
        model="FFT",
        size=200.0,
        tile_size=100.0,
        vertex_resolution=2 * m + 1,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    scene.frame_set(5)
    n = 2 * m + 1
    disp = (positions(obj) - np.c_[_rest(200.0, n), np.zeros(n * n)]).reshape(n, n, 3)
    assert np.abs(disp[..., 2]).max() > 0.1
    np.testing.assert_allclose(disp[m:, :], disp[:-m, :][: n - m], atol=1e-4)
    np.testing.assert_allclose(disp[:, m:], disp[:, :-m][:, : n - m], atol=1e-4)


def test_render_uses_the_render_resolutions(scene):
    from ocean_gerstner.blender import updater

    obj = _add(
        vertex_resolution=24,
        render_vertex_resolution=48,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    assert len(obj.data.vertices) == 24 * 24
    updater.on_render_init(scene)
    try:
        assert len(obj.data.vertices) == 48 * 48
        scene.frame_set(4)
        assert len(obj.data.vertices) == 48 * 48
    finally:
        updater.on_render_end(scene)
    assert len(obj.data.vertices) == 24 * 24


def test_settings_edit_updates_the_mesh_and_unchanged_frames_are_skipped(scene):
    from ocean_gerstner.blender import updater

    obj = _add(size=80.0, vertex_resolution=20, add_camera=False, add_sun=False, add_sky=False)
    before = positions(obj)
    obj.ocean_gerstner.wind_speed = 14.0  # the update callback re-evaluates at once
    assert not np.array_equal(positions(obj), before)
    assert updater.update_object(obj, scene) is False  # nothing changed: skipped
    assert updater.update_object(obj, scene, force=True) is True


def test_unknown_preset_is_refused_and_changes_nothing(scene):
    import bpy

    before = (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials))
    with pytest.raises(RuntimeError, match="unknown preset 'no_such_sea'"):
        bpy.ops.ocean_gerstner.add(preset="no_such_sea")
    assert (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)) == before


def test_a_failure_while_building_leaves_the_scene_unchanged(scene, monkeypatch):
    import bpy

    from ocean_gerstner.blender import runtime

    def refuse(*args, **kwargs):
        raise ValueError("resolution = 4096 needs more memory than the budget allows")

    monkeypatch.setattr(runtime.OceanRuntime, "engine", refuse)
    counts = {
        name: len(getattr(bpy.data, name))
        for name in ("objects", "meshes", "cameras", "lights", "worlds", "materials")
    }
    with pytest.raises(RuntimeError, match="needs more memory"):
        bpy.ops.ocean_gerstner.add()
    assert {name: len(getattr(bpy.data, name)) for name in counts} == counts
    assert scene.world is None and scene.camera is None


def test_core_errors_in_updates_are_reported_not_raised(scene, monkeypatch):
    from ocean_gerstner.blender import runtime

    obj = _add(size=50.0, vertex_resolution=12, add_camera=False, add_sun=False, add_sky=False)

    def refuse(*args, **kwargs):
        raise ValueError("wind_speed = 61 is outside the allowed range [0, 60]")

    monkeypatch.setattr(runtime.OceanRuntime, "engine", refuse)
    obj.ocean_gerstner.seed = 9  # update callback: must not raise
    assert "wind_speed = 61" in obj.ocean_gerstner.last_error
    scene.frame_set(8)  # frame handler: must not raise either
    monkeypatch.undo()
    scene.frame_set(9)
    assert obj.ocean_gerstner.last_error == ""


def test_undo_handler_rewrites_the_mesh_undo_restored(scene):
    """ed.undo cannot run headless (its poll needs a window): check what our undo_post handler
    does, after a restore of older mesh data under the same session_uid is simulated."""
    import bpy

    from ocean_gerstner.blender import updater

    assert updater.on_undo_redo in bpy.app.handlers.undo_post
    obj = _add(size=60.0, vertex_resolution=16, add_camera=False, add_sun=False, add_sky=False)
    scene.frame_set(5)
    want = positions(obj)
    flat = np.zeros(16 * 16 * 3, dtype=np.float32)
    obj.data.attributes["position"].data.foreach_set("vector", flat)
    assert updater.update_object(obj, scene) is False  # the skip record alone would miss it
    updater.on_undo_redo(scene)
    np.testing.assert_array_equal(positions(obj), want)


def test_the_fft_tile_never_exceeds_what_the_mesh_can_show(scene):
    """40 vertices over 150 m (3.85 m apart) on a 200 m tile show 52 cells per tile: the
    engine takes 50 (52 = 4·13 is a slow FFT size; 50 = 2·5² is the largest even 2-3-5 size
    below) instead of the preset's 128, so no wave shorter than two vertex spacings is made.
    The vertices sit on no node of that tile: they get its Fourier sum at their own positions
    (summed mode by mode here), not a blend of nodes."""
    import fourier

    from ocean_gerstner.core import FFTOcean
    from ocean_gerstner.translate import ocean_params

    obj = _add(
        model="FFT",
        size=150.0,
        tile_size=200.0,
        vertex_resolution=40,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    s = obj.ocean_gerstner
    assert s.resolution == "128"
    scene.frame_set(9)
    fps = scene.render.fps / scene.render.fps_base
    rest = _rest(150.0, 40)
    params = dataclasses.replace(ocean_params(s), resolution=50)
    disp, normal, _ = fourier.fields(FFTOcean(params), rest, 9 / fps)
    want = disp + np.c_[rest, np.zeros(len(rest))]
    np.testing.assert_allclose(positions(obj), want, rtol=0, atol=3e-5)
    np.testing.assert_allclose(attribute(obj, "ocean_normal", 3), normal, rtol=0, atol=2e-6)
    full, _ = _core_expectation(s, rest, 9 / fps, resolution=128)
    assert np.abs(full - want).max() > 1e-2  # the short waves it left out are real


def test_gerstner_without_room_for_its_table_sums_directly(scene, monkeypatch):
    """Above the table's memory budget the updater falls back to direct sums: same surface."""
    from ocean_gerstner.core import models

    monkeypatch.setattr(models, "POINT_TABLE_BUDGET", 0)
    obj = _add(
        model="GERSTNER",
        size=120.0,
        vertex_resolution=33,
        wave_count=16,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    scene.frame_set(11)
    fps = scene.render.fps / scene.render.fps_base
    want, _ = _core_expectation(obj.ocean_gerstner, _rest(120.0, 33), 11 / fps)
    np.testing.assert_allclose(positions(obj), want, rtol=0, atol=2e-4)


def test_each_ocean_has_its_water_and_all_share_one_node_group(scene):
    import bpy

    for preset in ("calm_lake", "north_atlantic_storm", "moderate_sea"):
        _add(preset=preset, add_camera=False, add_sun=False, add_sky=False, vertex_resolution=8)
    for _ in range(3):  # re-applying presets reuses what is there
        assert bpy.ops.ocean_gerstner.apply_preset(preset="calm_lake") == {"FINISHED"}
    oceans = [o for o in bpy.data.objects if o.ocean_gerstner.is_ocean]
    assert [g.name for g in bpy.data.node_groups] == ["Ocean Water"]
    assert sorted(m.name for m in bpy.data.materials) == sorted(f"{o.name} Water" for o in oceans)
    colours = {
        tuple(
            o.data.materials[0]
            .node_tree.nodes["Ocean Water"]
            .inputs["Water Color"]
            .default_value[:3]
        )
        for o in oceans
    }
    assert len(colours) == 2  # the storm keeps its own water colour next to the two lakes
    horizons = [o for o in bpy.data.objects if o.parent in oceans and o.name.endswith("Horizon")]
    assert len(horizons) == 3
    assert all(h.data.materials[0] == h.parent.data.materials[0] for h in horizons)


def test_seed_report_preset_builds_the_reports_scene(scene, capfd):
    """The report's scene: its 900-vertex (30 × 30) plane, the printed waves at scale 1, a
    camera that shows the whole plane, a sun and a sky to reflect, and its shading."""
    import bpy
    from bpy_extras.object_utils import world_to_camera_view

    from ocean_gerstner.blender import material, sun, updater

    obj = _add(preset="seed_report")
    assert (
        "(SEED_REPORT, Froude scale s = 1: as printed, preset seed_report)"
        in capfd.readouterr().out
    )
    s = obj.ocean_gerstner
    assert len(obj.data.vertices) == 900
    updater.on_render_init(scene)
    try:
        assert len(obj.data.vertices) == 900
    finally:
        updater.on_render_end(scene)
    # The waves are 0.42-1.60 units long: on 4 units over 29 spacings the shortest spans 3.
    assert s.size == pytest.approx(4.0) and 0.423 / (s.size / 29) > 2.0
    fps = scene.render.fps / scene.render.fps_base
    scene.frame_set(12)
    want_pos, _ = _core_expectation(s, _rest(s.size, 30), 12 / fps)
    np.testing.assert_allclose(positions(obj), want_pos, atol=1e-6)

    # Every vertex is in the frame, and the plane fills most of its width.
    bpy.context.view_layer.update()
    world = obj.matrix_world
    seen = np.array(
        [world_to_camera_view(scene, scene.camera, world @ v.co) for v in obj.data.vertices]
    )
    assert np.all((seen[:, :2] > 0.0) & (seen[:, :2] < 1.0)) and np.all(seen[:, 2] > 0.0)
    assert np.ptp(seen[:, 0]) > 0.7

    # Its shading, lit by the sun lamp and the world's sky.
    assert s.fresnel_mode == "REPORT"
    group = obj.active_material.node_tree.nodes[material.GROUP_NAME]
    assert group.inputs["Report"].default_value == 1.0
    lamp = sun.scene_sun_lamp(scene)
    assert group.inputs["Sun Strength"].default_value == pytest.approx(lamp.data.energy)
    np.testing.assert_allclose(
        group.inputs["Sun Direction"].default_value, sun.lamp_direction(lamp), atol=1e-6
    )
    sky = next(n for n in scene.world.node_tree.nodes if n.bl_idname == "ShaderNodeTexSky")
    assert group.inputs["Sky Texture"].default_value == 1.0
    for name in material.SKY_NODES:
        copy = group.node_tree.nodes[name]
        assert (copy.sky_type, copy.sun_elevation, copy.sun_rotation) == (
            sky.sky_type,
            sky.sun_elevation,
            sky.sun_rotation,
        )


def test_the_report_model_on_a_sea_says_its_froude_scale(scene, capfd):
    from ocean_gerstner import translate

    obj = _add(
        preset="moderate_sea",
        model="SEED_REPORT",
        size=200.0,
        vertex_resolution=65,
        add_camera=False,
        add_sun=False,
        add_sky=False,
    )
    # A 200 m plane holds as many of the report's waves as its 4-unit plane at s = 200/4.
    line = "SEED_REPORT, Froude scale s = 50: lengths × 50, time × 7.07"
    assert f"({line}, preset moderate_sea)" in capfd.readouterr().out
    assert translate.engine_summary(obj.ocean_gerstner) == line
    assert translate.engine_summary(obj.ocean_gerstner, render=True) == line
