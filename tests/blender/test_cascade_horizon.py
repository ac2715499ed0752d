"""The FFT Cascades ocean in Blender: the horizon mesh, its displacement read from the images
(held to the core's CascadeSampler), camera follow, refusals, and odd cameras that must still
render."""

import math

import numpy as np
import pytest
from bpy_session import attribute

pytestmark = pytest.mark.blender


def _add(**kwargs):
    import bpy

    args = {"preset": "moderate_sea", "model": "CASCADES", "add_sky": False} | kwargs
    assert bpy.ops.ocean_gerstner.add(**args) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def _evaluated(obj):
    import bpy

    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    co = np.empty(len(data.vertices) * 3, dtype=np.float32)
    data.attributes["position"].data.foreach_get("vector", co)
    return data, co.reshape(-1, 3).astype(np.float64)


def _rest(obj):
    from ocean_gerstner.blender.mesh import REST_ATTR

    return attribute(obj, REST_ATTR, 3).astype(np.float64)


def _engine(obj):
    from ocean_gerstner import translate
    from ocean_gerstner.blender import runtime, updater

    s = obj.ocean_gerstner
    render = updater.rendering()
    _, engine = runtime.of(obj.data).engine(
        translate.model_of(s), translate.engine_detail(s, render), s.steepness
    )
    return engine.ocean


def test_the_displacement_matches_the_core_sampler(scene):
    """Where every cascade is shown (mask 1), the evaluated mesh is rest + the core's summed
    displacement (CascadeSampler: float64 gathers of its own transforms, blended), and the
    images hold the same tiles (CPU path and texture path read one frame)."""
    from ocean_gerstner.blender.cascade_textures import BLEND_ATTR
    from ocean_gerstner.blender.updater import scene_time

    obj = _add()
    scene.frame_set(7)
    rest = _rest(obj)
    data, moved = _evaluated(obj)
    assert len(data.vertices) == len(rest)
    ocean = _engine(obj)
    mask = np.ones(len(rest), bool)
    for c in range(1, ocean.count):
        w = np.empty(len(rest) * 3, np.float32)
        obj.data.attributes[BLEND_ATTR.format(c)].data.foreach_get("vector", w)
        mask &= w.reshape(-1, 3)[:, 2] >= 1.0
    assert mask.sum() > 5000
    t = scene_time(scene, obj.ocean_gerstner)
    want = ocean.sample(rest[mask, :2], t, ("displacement",))["displacement"]
    got = moved[mask] - rest[mask]
    hs = 4.0 * want[:, 2].std()
    assert hs > 0.5
    assert np.abs(got - want).max() < 2e-3 * hs + 1e-4
    # Far out, skipped cascades leave only what the mask keeps, never a hole or a NaN.
    assert np.isfinite(moved).all()
    # The shader's images: texel [j, i] of A and B is tile node (i, j) of the core's fields.
    import bpy

    from ocean_gerstner.blender.cascade_textures import image_name

    for c, tile in enumerate(ocean.tiles(t, dtype=np.float64)):
        n = ocean.resolutions[c]
        px = {}
        for which in "AB":
            buf = np.empty(n * n * 4, np.float32)
            bpy.data.images[image_name(obj, c, which)].pixels.foreach_get(buf)
            px[which] = buf.reshape(n, n, 4).transpose(1, 0, 2)  # → [x, y]
        jt = tile["jacobian_terms"]
        want_a = np.concatenate([tile["displacement"], jt[..., 2:]], axis=-1)
        want_b = np.concatenate([tile["slope"], jt[..., :2]], axis=-1)
        np.testing.assert_allclose(px["A"], want_a, atol=1e-5 * hs)
        np.testing.assert_allclose(px["B"], want_b, atol=1e-5)


def test_the_shader_s_foam_threshold_is_the_one_for_monahan_s_whitecaps(scene):
    """The foam the material draws starts at CascadeOcean.whitecap_threshold (the threshold that
    covers W(U10)), not at the per-vertex models' Threshold setting."""
    import bpy

    from ocean_gerstner.core import foam

    obj = _add()
    obj.ocean_gerstner.foam_threshold = 0.5  # ignored by FFT Cascades
    scene.frame_set(2)
    group = bpy.data.node_groups[f"{obj.name} Cascade Surface"]
    (ramp,) = [
        n
        for n in group.nodes
        if n.bl_idname == "ShaderNodeMath"
        and n.operation == "DIVIDE"
        and n.inputs[1].default_value == pytest.approx(foam.SOFTNESS)
    ]
    start = ramp.inputs[0].links[0].from_node  # threshold − J
    assert start.operation == "SUBTRACT"
    assert start.inputs[0].default_value == pytest.approx(
        _engine(obj).whitecap_threshold(), abs=1e-6
    )
    assert 0.9 < start.inputs[0].default_value < 1.0  # 10 m/s: W ≈ 1 % (core test: 0.93-0.96)


def test_the_shader_reads_the_detail_levels_and_fades_them_by_stretched_footprint(scene):
    """The detail image is sampled once per level at uv = rest/L_level (+ ½ texel) and holds
    the live slopes; every cascade ≥ 1 and level fades at log2(D/d') with D its half-wave
    distance face-on and d' the view distance over |incoming · normal| (a grazing view's
    stretched footprint)."""
    import bpy

    from ocean_gerstner.blender import cascade_textures

    obj = _add()
    scene.render.resolution_x, scene.render.resolution_percentage = 960, 100
    scene.frame_set(2)
    ocean = _engine(obj)
    group = bpy.data.node_groups[f"{obj.name} Cascade Surface"]
    name = cascade_textures.detail_image_name(obj)
    scales = sorted(
        n.inputs[0].links[0].from_node.inputs[1].default_value[0]
        for n in group.nodes
        if n.bl_idname == "ShaderNodeTexImage" and n.image.name == name
    )
    assert scales == pytest.approx(sorted(1.0 / lv.size for lv in ocean.detail.levels))
    pixels = np.empty(128 * 128 * 4, np.float32)
    bpy.data.images[name].pixels.foreach_get(pixels)
    assert np.abs(pixels).max() > 0.05  # the slopes of this frame, not an empty image
    fades = [
        n
        for n in group.nodes
        if n.bl_idname == "ShaderNodeMath"
        and n.operation == "SUBTRACT"
        and n.inputs[1].links
        and n.inputs[1].links[0].from_node.operation == "LOGARITHM"
    ]
    lows = [b[0] for b in ocean.bands[1:]] + [lv.band[0] for lv in ocean.detail.levels]
    per_metre = 2.0 * math.tan(scene.camera.data.angle / 2.0) / 960
    want = sorted(math.log2(math.pi / (k * per_metre)) for k in lows)
    assert sorted(n.inputs[0].default_value for n in fades) == pytest.approx(want)
    log = fades[0].inputs[1].links[0].from_node
    stretched = log.inputs[0].links[0].from_node  # d / max(|I·N|, 1e-3)
    assert stretched.operation == "DIVIDE"
    assert stretched.inputs[0].links[0].from_socket.name == "View Distance"
    clamp = stretched.inputs[1].links[0].from_node
    assert clamp.operation == "MAXIMUM" and clamp.inputs[1].default_value == pytest.approx(1e-3)
    dot = clamp.inputs[0].links[0].from_node.inputs[0].links[0].from_node
    assert dot.operation == "DOT_PRODUCT"
    assert {link.from_socket.name for s in dot.inputs[:2] for link in s.links} == {
        "Incoming",
        "Normal",
    }


def test_renders_use_the_viewport_grids_and_fft_keeps_its_render_resolution(scene, monkeypatch):
    from ocean_gerstner import translate
    from ocean_gerstner.blender import runtime

    obj = _add()
    s = obj.ocean_gerstner
    assert (s.resolution, s.render_resolution) == ("128", "256")  # the moderate sea's
    monkeypatch.setattr(runtime.flags, "rendering", True)
    scene.frame_set(2)
    assert s.cascade_count == 4  # the wind-sea presets': the fourth resolves the near field
    assert _engine(obj).resolutions == (128, 128, 128, 128)
    s.model = "FFT"
    assert translate.ocean_params(s, render=True).resolution == 256


def test_the_evaluated_surface_has_no_crack_and_reaches_the_horizon(scene):
    """Displacement moves vertices only: every edge of the displaced mesh still joins two faces
    except on the rim, which lies at the reach (≥ 20 km, past sqrt(2Rh))."""
    obj = _add()
    scene.frame_set(3)
    data, moved = _evaluated(obj)
    edges = np.empty(len(data.edges) * 2, np.int32)
    data.edges.foreach_get("vertices", edges)
    assert len(data.vertices) - len(data.edges) + len(data.polygons) == 1  # a disc
    rest = _rest(obj)
    eye = scene.camera.matrix_world.translation
    r = np.hypot(rest[:, 0] - eye.x, rest[:, 1] - eye.y)
    height = eye.z
    assert r.max() >= max(20e3, math.sqrt(2 * 6.371e6 * height))
    assert len(data.vertices) < 100_000


def test_the_horizon_follows_the_render_camera_and_snaps(scene, monkeypatch):
    from ocean_gerstner.blender import horizon_mesh, runtime

    obj = _add()
    monkeypatch.setattr(runtime.flags, "rendering", True)  # renders follow the scene camera
    scene.frame_set(2)
    layout = runtime.of(obj.data).horizon.layout
    cam = scene.camera
    step = layout.snap[0]
    cam.location.x = round(cam.location.x / step) * step  # the centre of a snap cell
    scene.frame_set(3)
    before = _rest(obj)
    cam.location.x += 0.4 * step  # inside the innermost rings' cell: nothing moves
    scene.frame_set(4)
    np.testing.assert_array_equal(_rest(obj), before)
    cam.location.x += 50.0
    scene.frame_set(5)
    after = _rest(obj)
    assert abs((after[0, 0] - before[0, 0]) - 50.0) <= step
    assert horizon_mesh.follow_note(obj) == horizon_mesh.FOLLOW_NOTES["camera"]
    scene.camera = None
    scene.frame_set(6)
    assert horizon_mesh.follow_note(obj) == horizon_mesh.FOLLOW_NOTES["origin"]


def test_the_horizon_follows_the_viewport_eye_through_its_timer(scene, monkeypatch):
    """Viewport navigation announces no handler: the timer polls the 3D view's eye and re-centres
    the rings once it leaves a snap cell. The wheel's default screen has a 3D view, which the
    horizon follows; its view cannot be navigated without a redraw, so the moves are given."""
    import bpy
    from mathutils import Vector

    from ocean_gerstner.blender import horizon_mesh, runtime
    from ocean_gerstner.blender.mesh import REST_ATTR

    obj = _add()

    def rest():  # the rings' rest positions (the mesh's own carry the displacement)
        return attribute(obj, REST_ATTR, 3).astype(np.float64)

    scene.frame_set(2)
    assert bpy.app.timers.is_registered(horizon_mesh._poll)
    assert horizon_mesh.follow_note(obj) == horizon_mesh.FOLLOW_NOTES["view"]
    step = runtime.of(obj.data).horizon.layout.snap[0]
    view = horizon_mesh._view_eye()
    centre = rest()[0, :2]  # the centre vertex, on the innermost lattice
    assert np.abs(centre - np.array(view[:2])).max() <= step
    eye = Vector((0.0, 0.0, 12.0))  # the origin is a cell centre of every ring
    monkeypatch.setattr(horizon_mesh, "_view_eye", lambda: eye)
    assert horizon_mesh._poll() == horizon_mesh.POLL_INTERVAL
    moved = rest()
    np.testing.assert_allclose(moved[0, :2], eye[:2], atol=1e-3)
    eye.x += 0.4 * step  # inside every ring's snap cell: nothing is rewritten
    horizon_mesh._poll()
    np.testing.assert_array_equal(rest(), moved)
    monkeypatch.setattr(runtime.flags, "rendering", True)  # a render owns the mesh: hands off
    eye.x += 50.0
    horizon_mesh._poll()
    np.testing.assert_array_equal(rest(), moved)
    monkeypatch.setattr(runtime.flags, "rendering", False)
    horizon_mesh._poll()
    assert abs(rest()[0, 0] - eye.x) <= step


def test_bad_cascade_settings_are_refused_and_change_nothing(scene):
    import bpy

    before = (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials))
    with pytest.raises(RuntimeError, match=r"cascade_size = 0\.00[45].*allowed range"):
        bpy.ops.ocean_gerstner.add(preset="moderate_sea", model="CASCADES", cascade_size=0.005)
    assert (len(bpy.data.objects), len(bpy.data.meshes), len(bpy.data.materials)) == before


def test_a_file_with_the_old_displacement_modifier_is_displaced_once(scene, tmp_path):
    """Files saved while a Geometry Nodes modifier displaced the cascades: on load the handler
    drops it, so the evaluated surface is the mesh the add-on wrote, not displaced twice."""
    import bpy

    from ocean_gerstner.blender import horizon_mesh

    obj = _add()
    name = obj.name
    md = obj.modifiers.new(horizon_mesh.LEGACY_MODIFIER, "NODES")
    md.node_group = bpy.data.node_groups.new("old cascade displacement", "GeometryNodeTree")
    path = tmp_path / "old.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    scene.frame_set(3)
    obj = bpy.data.objects[name]
    assert obj.modifiers.get(horizon_mesh.LEGACY_MODIFIER) is None
    assert bpy.data.node_groups.get("old cascade displacement") is None
    _, evaluated = _evaluated(obj)
    mesh = attribute(obj, "position", 3)
    np.testing.assert_array_equal(evaluated, mesh.astype(np.float64))


def test_switching_back_to_fft_restores_the_plane(scene):
    from ocean_gerstner.blender import cascade_textures

    obj = _add(add_camera=False)
    assert cascade_textures.attached(obj)
    obj.ocean_gerstner.model = "FFT"
    s = obj.ocean_gerstner
    assert not cascade_textures.attached(obj)
    assert len(obj.data.vertices) == s.vertex_resolution**2
    assert not s.last_error


@pytest.mark.parametrize(
    "location, rotation",
    [
        ((0.0, 0.0, 0.0), (math.radians(85), 0, 0)),  # at the mean surface, inside the waves
        ((0.0, 0.0, -5.0), (math.radians(90), 0, 0)),  # under water
        ((0.0, 0.0, 10.0), (math.radians(180), 0, 0)),  # straight up
    ],
)
def test_odd_cameras_still_render_a_frame(scene, tmp_path, location, rotation):
    import bpy

    from ocean_gerstner import cli

    _add()
    scene.camera.location = location
    scene.camera.rotation_euler = rotation
    cli.configure(scene, "CYCLES", (32, 18), 1, (1, 1), False)
    scene.render.filepath = str(tmp_path / "odd.png")
    bpy.ops.render.render(write_still=True)
    assert (tmp_path / "odd.png").stat().st_size > 0


def test_the_cli_builds_a_cascade_scene_at_a_camera_height(scene):
    from ocean_gerstner import cli
    from ocean_gerstner.core import horizon

    sc = cli.build_preset_scene("north_atlantic_storm", "CASCADES", cascades=2, camera_height=300)
    ocean = next(o for o in sc.objects if o.ocean_gerstner.is_ocean)
    assert ocean.ocean_gerstner.cascade_count == 2
    assert sc.camera.location.z == 300
    assert sc.camera.data.clip_end >= horizon.reach(300, ocean.ocean_gerstner.horizon_distance)
    assert cli.main(["render", "--blend", "x.blend", "--camera-height", "2"]) == 1
