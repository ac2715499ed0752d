"""The OSL shaders (shaders_osl/) in the bpy wheel's Cycles: they compile into script nodes with
the expected sockets, the water material switches to them and back, a tiny OSL frame renders,
and the displacement shader reproduces the core's WaveSet.evaluate.

The displacement is read back without any reference to its own output: a flat plane seen from
straight above by an orthographic camera emits a field as its colour, written to a float32
EXR, one pixel per point. A second render with the same sampling seed emits the point
itself, so every pixel's value is compared with the core at exactly the point the shader saw.
"""

import numpy as np
import pytest
from bpy_session import read_png, run_python

from ocean_gerstner.core import OceanParams, WaveSet

pytestmark = [pytest.mark.blender, pytest.mark.render]

F32 = float(np.finfo(np.float32).eps)
T_LARGE = 1.0e5 + 0.37  # s: float32 ω·t would be off by ~10⁻² rad here
EXPECTED_SOCKETS = {
    "water_bsdf": (
        {"WaterColor", "Roughness", "IOR", "Normal", "Foam", "FoamColor", "ShadowPass"}
        | {"Report", "SunDirection", "SunColor", "SunStrength", "SkyReflected", "SkyRefracted"},
        {"BSDF", "Fresnel"},
    ),
    "caustic_foam": (
        {
            "Position",
            "Foam",
            "FoamStrength",
            "FoamScale",
            "FoamBreakup",
            "CausticScale",
            "Sharpness",
            "Intensity",
            "Time",
            "LoopTime",
        },
        {"FoamMask", "Caustic", "CausticColor"},
    ),
    "gerstner_displacement": (
        {"Count", "Time"}
        | {
            f"{f}_{i}"
            for i in range(32)
            for f in ("amplitude", "kx", "ky", "omega", "phase", "steepness")
        },
        {"Offset", "Displacement"},
    ),
}


def _cycles(scene, size, samples):
    scene.render.engine = "CYCLES"
    scene.cycles.shading_system = True
    scene.cycles.device = "CPU"
    scene.cycles.samples = samples
    scene.cycles.use_denoising = False
    scene.cycles.seed = 0
    scene.render.resolution_x, scene.render.resolution_y = size
    scene.render.resolution_percentage = 100


def _exr(scene, path):
    """Render the scene to a float32 EXR and return its (H, W, 3) pixels (row 0 at the bottom,
    Blender's order)."""
    import bpy

    settings = scene.render.image_settings
    settings.file_format = "OPEN_EXR"
    settings.color_depth = "32"
    settings.color_mode = "RGB"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        return px.reshape(h, w, 4)[..., :3].astype(np.float64)
    finally:
        bpy.data.images.remove(img)


def _top_view(scene, size):
    """An orthographic camera looking straight down on [-size/2, size/2]²."""
    import bpy

    cam = bpy.data.cameras.new("Top")
    cam.type = "ORTHO"
    cam.ortho_scale = size
    cam.clip_end = 1000.0
    obj = bpy.data.objects.new("Top", cam)
    obj.location = (0.0, 0.0, 50.0)
    scene.collection.objects.link(obj)
    scene.camera = obj


def _emitter(name, emit):
    """A material whose Emission colour is 0.5 + scale·v for v = emit(builder): colours stay
    positive, and float32 EXR keeps ~2⁻²⁴/scale metres."""
    import bpy

    from ocean_gerstner.blender.material import NodeBuilder

    mat = bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    b = NodeBuilder(tree)
    value, scale = emit(b)
    enc = b.node("ShaderNodeVectorMath", 200, 0, operation="MULTIPLY_ADD")
    b.link(value, enc.inputs[0])
    enc.inputs[1].default_value = (scale, scale, scale)
    enc.inputs[2].default_value = (0.5, 0.5, 0.5)
    emission = b.node("ShaderNodeEmission", 400, 0)
    b.link(enc.outputs["Vector"], emission.inputs["Color"])
    out = b.node("ShaderNodeOutputMaterial", 600, 0, target="CYCLES")
    b.link(emission.outputs[0], out.inputs["Surface"])
    return mat, tree


def _plane(scene, size, n, material):
    import bpy

    from ocean_gerstner.blender import mesh as ocean_mesh

    data = bpy.data.meshes.new("Plane")
    ocean_mesh.build_grid(data, size, n)
    data.materials.append(material)
    obj = bpy.data.objects.new("Plane", data)
    scene.collection.objects.link(obj)
    return obj


def _waves():
    return {
        # Froude-scaled 20×: the printed waves are centimetres, too small for these planes.
        "seed_report": WaveSet.seed_report(scale=20.0),
        "jonswap_32": WaveSet.from_spectrum(OceanParams(wind_speed=8.0), count=32),
    }


def _float32_bound(waves, extent, scale):
    """Worst-case float32 error (m) of the shader's sum: θ = k·x + ψ rounds at ~2⁻²⁴·|θ|
    (a few operations), sin/cos add a few ulps; each wave turns a phase error δ into at most
    A·δ vertically and Q·A·δ horizontally; the EXR's float32 encoding adds 2⁻²⁴/scale."""
    k = np.hypot(*waves.wavevector.T)
    phase_err = 8 * F32 * (k * extent + 2 * np.pi) + 8 * F32
    per_wave = np.maximum(waves.amplitude, waves.steepness * waves.amplitude)
    return float(np.sum(per_wave * phase_err) + 8 * F32 * np.sum(waves.amplitude) + 4 * F32 / scale)


def test_each_shader_compiles_into_a_script_node_with_its_sockets(scene):
    import bpy

    from ocean_gerstner.blender import osl

    tree = bpy.data.node_groups.new("OSL test", "ShaderNodeTree")
    for name in osl.SHADERS:
        node = osl.ensure_script_node(tree, name)
        assert node.mode == "INTERNAL" and node.script.name == f"{osl.TEXT_PREFIX}{name}.osl"
        assert node.bytecode.startswith("OpenShadingLanguage")
        inputs, outputs = EXPECTED_SOCKETS[name]
        assert {s.identifier for s in node.inputs} == inputs
        assert {s.identifier for s in node.outputs} == outputs
        digest = node.bytecode_hash
        assert osl.ensure_script_node(tree, name) == node  # reused, not recompiled
        assert node.bytecode_hash == digest
    assert len(tree.nodes) == len(osl.SHADERS)
    assert len(bpy.data.texts) == len(osl.SHADERS)
    assert osl.MAX_WAVES == 32


def test_shader_files_are_looked_up_in_the_package_first(addon, tmp_path, monkeypatch):
    import shutil

    from ocean_gerstner.blender import osl

    repo = osl.shader_path("water_bsdf")
    assert repo is not None and repo.parent.name == "shaders_osl"  # the dev checkout's
    package = tmp_path / "ocean_gerstner"  # a built extension: shaders_osl/ inside the package
    (package / "shaders_osl").mkdir(parents=True)
    shutil.copy(repo, package / "shaders_osl" / repo.name)
    monkeypatch.setattr(osl, "_PACKAGE", package)
    assert osl.shader_path("water_bsdf") == package / "shaders_osl" / repo.name
    assert osl.shader_path("caustic_foam") is None  # neither folder has it


def test_material_switches_to_osl_and_back_without_duplicates(scene):
    import types

    import bpy

    from ocean_gerstner.blender import material, osl

    mat = material.ensure_water_material(None)
    output = mat.node_tree.nodes["Output Cycles"].inputs["Surface"]
    on, off = types.SimpleNamespace(use_osl=True), types.SimpleNamespace(use_osl=False)

    scene.render.engine = "CYCLES"
    scene.cycles.shading_system = False
    assert osl.apply(mat, on, scene) is False  # SVM cannot run script nodes
    assert output.links[0].from_node.name == material.GROUP_NAME

    scene.cycles.shading_system = True
    for _ in range(2):
        assert osl.apply(mat, on, scene) is True
    assert output.links[0].from_node.name == osl.NODE_NAMES["water_bsdf"]
    nodes = mat.node_tree.nodes
    bsdf = nodes[osl.NODE_NAMES["water_bsdf"]]
    assert bsdf.inputs["Normal"].is_linked and bsdf.inputs["Foam"].is_linked
    assert nodes[osl.NODE_NAMES["caustic_foam"]].inputs["Foam"].is_linked
    # The volume (body colour) and the EEVEE output stay the group's.
    assert nodes["Output Cycles"].inputs["Volume"].links[0].from_node.name == material.GROUP_NAME
    assert nodes["Output EEVEE"].inputs["Surface"].links[0].from_node.name == material.GROUP_NAME

    osl.apply_displacement(mat, WaveSet.seed_report(), 3.0)
    assert mat.displacement_method == "DISPLACEMENT"
    assert osl.apply(material.ensure_water_material(None), off, scene) is False
    assert output.links[0].from_node.name == material.GROUP_NAME
    assert mat.displacement_method == "BUMP"  # restored
    assert not nodes["Output Cycles"].inputs["Displacement"].is_linked
    assert osl.apply(mat, on, scene) is True
    counts = (
        len(bpy.data.materials),
        len(bpy.data.node_groups),
        len(bpy.data.texts),
        len(mat.node_tree.nodes),
    )
    assert counts == (1, 1, 3, len(nodes))
    assert sum(n.bl_idname == "ShaderNodeScript" for n in nodes) == 3


def _osl_ocean(size=(64, 36), fresnel_mode="BLENDER"):
    import bpy

    from ocean_gerstner import cli
    from ocean_gerstner.blender import osl

    # One resolution for viewport and render: the saved mesh is then the rendered one.
    assert bpy.ops.ocean_gerstner.add(
        preset="seed_report", vertex_resolution=40, render_vertex_resolution=40, foam_enabled=True
    ) == {"FINISHED"}
    scene = bpy.context.scene
    cli.configure(scene, engine="CYCLES", size=size, samples=4, denoise=False)
    scene.cycles.shading_system = True
    obj = bpy.data.objects["Ocean"]
    obj.ocean_gerstner.fresnel_mode = fresnel_mode  # the BSDF's closures, or the report's
    obj.ocean_gerstner.use_osl = True
    assert osl.apply(obj.active_material, obj.ocean_gerstner, scene) is True
    osl.set_time(obj.active_material, 12.5)
    return scene, obj.active_material


def _png(scene, path):
    import bpy

    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path)


@pytest.mark.parametrize("fresnel_mode", ["BLENDER", "REPORT"])
def test_osl_water_frame_renders(scene, tmp_path, fresnel_mode):
    from ocean_gerstner.blender import osl

    scene, mat = _osl_ocean(fresnel_mode=fresnel_mode)
    scene.frame_set(3)
    img = _png(scene, tmp_path / "water.png")
    assert img.shape == (36, 64, 3) and np.all(np.isfinite(img))
    sea = img[:18]  # Blender's pixel order: row 0 is the bottom of the frame, the sea
    assert 0.02 < img.mean() < 0.98
    assert sea.std() > 0.01  # waves and sky reflections, not a flat colour
    # The sky in the reflection: the sea is at least nearly as blue (B/R) as the sky above it
    # (4.x's Nishita sky is warmer than 5.0's, so a plain "blue over red" is not a given).
    sky = img[18:]
    assert sea[..., 2].mean() / sea[..., 0].mean() > 0.8 * sky[..., 2].mean() / sky[..., 0].mean()

    # The frame really comes from the script nodes: red foam everywhere turns the sea red
    # (set where the add-on takes it from: osl.apply runs again when the render starts).
    import bpy

    from ocean_gerstner.blender import material

    settings = bpy.data.objects["Ocean"].ocean_gerstner
    settings.foam_decay_time = 0.0
    settings.foam_threshold = 2.0  # J < 2 everywhere on these gentle waves: full foam
    group_inputs = mat.node_tree.nodes[material.GROUP_NAME].inputs
    group_inputs["Foam Color"].default_value = (0.8, 0.0, 0.0, 1.0)
    group_inputs["Foam Breakup"].default_value = 0.0
    red = _png(scene, tmp_path / "red.png")[:18]
    assert mat.node_tree.nodes[osl.NODE_NAMES["water_bsdf"]].inputs["FoamColor"].default_value[
        :
    ] == pytest.approx((0.8, 0.0, 0.0, 1.0))
    assert red[..., 0].mean() > 2 * red[..., 2].mean() + 0.05


def test_saved_blend_renders_osl_without_the_files_or_the_addon(scene, tmp_path):
    """A farm node: a fresh Blender without the add-on, the .osl files or `oslquery`
    renders the saved frame from the bytecode stored in the file, pixel for pixel."""
    import bpy

    scene, _ = _osl_ocean()
    scene.frame_set(5)
    here = _png(scene, tmp_path / "here.png")
    blend = tmp_path / "osl.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    there = tmp_path / "there.png"
    proc = run_python(
        "import bpy, sys\n"
        f"bpy.ops.wm.open_mainfile(filepath={str(blend)!r})\n"
        "assert 'oslquery' not in sys.modules and 'ocean_gerstner' not in sys.modules\n"
        "s = bpy.context.scene\n"
        f"s.render.filepath = {str(there)!r}\n"
        "bpy.ops.render.render(write_still=True)\n"
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    np.testing.assert_array_equal(read_png(there), here)


def test_caustic_foam_pattern(scene, tmp_path):
    """Caustics: finite, within [0, Intensity], thin bright lines on a dark ground, looping
    with LoopTime; foam: 0 without foam, patches in [0, 1] with it."""
    from ocean_gerstner.blender import osl

    size, res = 16.0, 48
    _cycles(scene, (res, res), samples=1)
    _top_view(scene, size)
    node = {}

    def pattern(b):
        node["p"] = osl.ensure_script_node(b.tree, "caustic_foam")
        combine = b.node("ShaderNodeCombineXYZ")
        b.link(node["p"].outputs["Caustic"], combine.inputs["X"])
        b.link(node["p"].outputs["FoamMask"], combine.inputs["Y"])
        return combine.outputs["Vector"], 0.25

    mat, _ = _emitter("Pattern", pattern)
    _plane(scene, size, 2, mat)
    p = node["p"]
    p.inputs["Foam"].default_value = 0.5
    osl.set_time(mat, 1.0e6 + 0.3)
    assert p.inputs["Time"].default_value == pytest.approx(0.3, abs=1e-6)  # wrapped in float64
    a = (_exr(scene, tmp_path / "a.exr") - 0.5) / 0.25
    p.inputs["Time"].default_value = 0.3 + p.inputs["LoopTime"].default_value
    b = (_exr(scene, tmp_path / "b.exr") - 0.5) / 0.25
    p.inputs["Foam"].default_value = 0.0
    c = (_exr(scene, tmp_path / "c.exr") - 0.5) / 0.25
    caustic, foam = a[..., 0], a[..., 1]
    assert np.all(np.isfinite(a)) and caustic.min() >= -1e-5 and caustic.max() <= 1 + 1e-5
    assert caustic.max() > 0.5 and np.median(caustic) < 0.5 * caustic.max()  # lines, not a wash
    assert np.abs(a - b).max() < 1e-3  # one loop later: the same pattern
    assert 0.0 <= foam.min() and foam.max() <= 1.0 + 1e-5 and foam.std() > 0.01
    assert np.abs(c[..., 1]).max() < 1e-5


@pytest.mark.parametrize("wave_set", ["seed_report", "jonswap_32"])
def test_displacement_shader_matches_core(scene, tmp_path, wave_set):
    from ocean_gerstner.blender import osl

    waves = _waves()[wave_set]
    size, res = 48.0, 48
    _cycles(scene, (res, res), samples=1)
    _top_view(scene, size)
    scale = 0.5 / max(1.0, 1.1 * float(np.sum(waves.amplitude)))

    def offset(b):
        node = osl.ensure_script_node(b.tree, "gerstner_displacement")
        osl.set_waves(node, waves, T_LARGE)
        return node.outputs["Offset"], scale

    mat, tree = _emitter("Offset", offset)
    obj = _plane(scene, size, 2, mat)
    got = (_exr(scene, tmp_path / "offset.exr") - 0.5) / scale

    # Same seed, same sample positions: the shading point each pixel saw.
    pos_scale = 0.5 / size
    position, _ = _emitter(
        "Position", lambda b: (b.node("ShaderNodeNewGeometry").outputs["Position"], pos_scale)
    )
    obj.data.materials[0] = position
    where = (_exr(scene, tmp_path / "position.exr") - 0.5) / pos_scale
    pixel = size / res
    centres = (np.arange(res) + 0.5) * pixel - size / 2
    assert np.abs(where[..., 0] - centres[None, :]).max() < 0.5 * pixel  # column -> x
    assert np.abs(where[..., 1] - centres[:, None]).max() < 0.5 * pixel  # row -> y
    assert np.abs(where[..., 2]).max() < 1e-6  # the flat plane at z = 0

    pts = where[..., :2].reshape(-1, 2)
    want = waves.evaluate(pts, T_LARGE, fields=("displacement",))["displacement"]
    err = np.abs(got.reshape(-1, 3) - want).max()
    # The shader's own float32 sum and the offset's EXR encoding, plus the core evaluated at
    # the decoded point, which is off by the position's encoding: |∇D| ≤ Σ A·|k|.
    gradient = float(np.sum(waves.amplitude * np.hypot(*waves.wavevector.T)))
    bound = _float32_bound(waves, size, scale) + gradient * 4 * F32 / pos_scale
    print(
        f"{wave_set}: max |OSL - core| = {err:.2e} m (bound {bound:.2e} m, "
        f"max |D| = {np.abs(want).max():.2f} m)"
    )
    assert np.ptp(want[:, 2]) > 0.2  # the comparison sees real waves
    assert err < bound

    # Without the float64 wrap (raw phases, Time = t) the float32 shader is visibly off: the
    # reason set_waves wraps.
    node = tree.nodes[osl.NODE_NAMES["gerstner_displacement"]]
    node.inputs["Time"].default_value = T_LARGE
    for i in range(len(waves)):
        node.inputs[f"phase_{i}"].default_value = float(waves.phase[i])
    obj.data.materials[0] = mat
    raw = (_exr(scene, tmp_path / "raw.exr") - 0.5) / scale
    raw_err = np.abs(raw.reshape(-1, 3) - want).max()
    print(f"{wave_set}: unwrapped phases at t = {T_LARGE:g} s: max error {raw_err:.2e} m")
    assert raw_err > 10 * err


def test_true_displacement_moves_the_mesh_as_the_core_does(scene, tmp_path):
    """Through the Material Output (displacement_method DISPLACEMENT) on a flat grid: every
    pixel shows a point of the displaced mesh and the rest point it came from (the grid's
    `ocean_rest` attribute); rest + D_core(rest) must land there. The mesh interpolates
    linearly between vertices, so the tolerance is the linear-interpolation bound on right
    triangles of leg h, h²/4 · max|∇²D| ≤ h²/4 · Σ |k|² A (Q·A horizontally)."""
    from ocean_gerstner.blender import osl

    waves = WaveSet.seed_report(scale=20.0)  # metres, not the printed centimetres
    size, n, res = 40.0, 161, 48
    _cycles(scene, (res, res), samples=1)
    _top_view(scene, 0.8 * size)  # keep the displaced edges out of view
    scale = 0.5 / size

    def rest(b):
        attr = b.node("ShaderNodeAttribute", attribute_name="ocean_rest", attribute_type="GEOMETRY")
        return attr.outputs["Vector"], scale

    mat, _ = _emitter("Rest", rest)
    node = osl.apply_displacement(mat, waves, T_LARGE)
    assert mat.displacement_method == "DISPLACEMENT"
    obj = _plane(scene, size, n, mat)
    rest_px = (_exr(scene, tmp_path / "rest.exr") - 0.5) / scale

    position, _ = _emitter(
        "Position", lambda b: (b.node("ShaderNodeNewGeometry").outputs["Position"], scale)
    )
    osl.apply_displacement(position, waves, T_LARGE)
    obj.data.materials[0] = position
    pos_px = (_exr(scene, tmp_path / "position.exr") - 0.5) / scale

    r = rest_px[..., :2].reshape(-1, 2)
    want = waves.evaluate(r, T_LARGE, fields=("displacement",))["displacement"]
    want[:, :2] += r
    err = np.abs(pos_px.reshape(-1, 3) - want)
    h = size / (n - 1)
    k2 = np.sum(waves.wavevector**2, axis=1)
    bound_z = h * h / 4 * float(np.sum(k2 * waves.amplitude))
    bound_xy = h * h / 4 * float(np.sum(k2 * waves.steepness * waves.amplitude))
    # Float32 in the shader and the EXR, plus the core evaluated at the decoded rest point.
    gradient = float(np.sum(waves.amplitude * np.hypot(*waves.wavevector.T)))
    slack = _float32_bound(waves, size, scale) + gradient * 4 * F32 / scale
    print(
        f"true displacement: max error xy {err[:, :2].max():.2e} m (bound "
        f"{bound_xy + slack:.2e}), z {err[:, 2].max():.2e} m (bound {bound_z + slack:.2e})"
    )
    assert np.ptp(want[:, 2]) > 0.5
    assert err[:, :2].max() < bound_xy + slack
    assert err[:, 2].max() < bound_z + slack
    assert node.inputs["Count"].default_value == len(waves)
