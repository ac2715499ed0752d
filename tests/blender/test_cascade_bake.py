"""Bake and baked playback of the FFT Cascades ocean: one displacement and one slope EXR per
cascade and frame holding the core's tiles, a Geometry Nodes modifier that displaces the frozen
horizon mesh like the live add-on, chunks and resumes as for the other models, and a missing
or corrupt cascade file named."""

import json

import numpy as np
import pytest

from ocean_gerstner import bake_files

pytestmark = pytest.mark.blender

FRAMES = (1, 3)


def _cascade_blend(tmp_path):
    """A saved .blend with a moderate_sea FFT Cascades ocean of the model's default three
    cascades (the preset has four) seen by a camera 10 m up."""
    import bpy

    args = dict(preset="moderate_sea", model="CASCADES", cascade_count=3, add_sky=False)
    assert bpy.ops.ocean_gerstner.add(**args) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES
    scene.camera.location = (5.0, -3.0, 10.0)
    path = tmp_path / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path, obj, scene


def _rgba(path):
    """(N, N, 4) float pixels of an EXR indexed [x, y], alpha as stored (data, not coverage)."""
    import bpy

    img = bpy.data.images.load(str(path), check_existing=False)
    img.alpha_mode = "CHANNEL_PACKED"
    try:
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        return px.reshape(h, w, 4).transpose(1, 0, 2).astype(np.float64)
    finally:
        bpy.data.images.remove(img)


def _positions(obj, evaluated):
    import bpy

    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data if evaluated else obj.data
    co = np.empty(len(data.vertices) * 3, dtype=np.float32)
    data.attributes["position"].data.foreach_get("vector", co)
    return co.reshape(-1, 3).astype(np.float64)


def test_a_cascade_bake_holds_each_cascades_tiles(scene, tmp_path):
    from ocean_gerstner import translate
    from ocean_gerstner.blender import bake

    path, obj, scene = _cascade_blend(tmp_path)
    s = obj.ocean_gerstner
    manifest = bake.bake(obj, scene, precision="float")
    folder = path.parent / "ocean_bake" / obj.name
    ocean = translate.model_of(s)(translate.engine_detail(s, render=True), s.steepness).ocean
    assert ocean.count == 3
    assert json.loads((folder / "bake.json").read_text()) == manifest
    assert manifest["fields"] == ["displacement", "slope"]
    assert manifest["channels"]["displacement"] == ["λDx", "λDy", "h", "λ∂Dx/∂y"]
    assert [c["index"] for c in manifest["cascades"]] == [0, 1, 2]
    for c, entry in enumerate(manifest["cascades"]):
        assert entry["tiled"] and entry["origin"] == [0.0, 0.0]
        assert entry["resolution"] == ocean.resolutions[c]
        assert entry["period"] == pytest.approx(ocean.sizes[c], rel=1e-12)
    names = sorted(p.name for p in folder.glob("*.exr"))
    assert names == sorted(
        [
            f"{f}_c{c}_{i:04d}.exr"
            for f in ("displacement", "slope")
            for c in range(3)
            for i in (1, 2, 3)
        ]
        + [f"detail_c0_{i:04d}.exr" for i in (1, 2, 3)]
    )
    levels = manifest["detail"]["levels"]
    assert [lv["period"] for lv in levels] == pytest.approx([d.size for d in ocean.detail.levels])
    # The second method: the core's spectral fields per tile, float64 (CascadeOcean.tiles).
    t = translate.ocean_time(2, 24.0, s)
    for c, tile in enumerate(ocean.tiles(t, dtype=np.float64)):
        jt = tile["jacobian_terms"]
        want = {
            "displacement": np.concatenate([tile["displacement"], jt[..., 2:3]], axis=-1),
            "slope": np.concatenate([tile["slope"], jt[..., 0:2]], axis=-1),
        }
        for field, value in want.items():
            got = _rgba(folder / bake_files.field_file(field, 2, c))
            err = np.abs(got - value).max()
            print(f"cascade {c} {field}: max |EXR − core| = {err:.2g} of {np.abs(value).max():.3g}")
            assert got.shape == value.shape
            assert err < 1e-5 * max(1.0, np.abs(value).max())
    # The detail levels' slopes: each level's own height, differentiated by its own FFT.
    got = _rgba(folder / bake_files.field_file("detail", 2, 0))
    for i, (lv, tile) in enumerate(zip(ocean.detail.levels, ocean.detail.tiles, strict=True)):
        h = np.fft.fft2(tile.spectral_fields(t, ("h",))["h"])
        n = h.shape[0]
        k = np.fft.fftfreq(n, 1.0 / n) * 2.0 * np.pi / lv.size
        hx, hy = np.fft.ifft2(1j * k[:, None] * h).real, np.fft.ifft2(1j * k[None, :] * h).real
        err = max(np.abs(got[..., 2 * i] - hx).max(), np.abs(got[..., 2 * i + 1] - hy).max())
        print(f"detail level {i}: max |EXR − core| = {err:.2g} of {np.abs(hx).max():.3g}")
        assert err < 1e-5 and np.abs(hx).max() > 0.05


@pytest.mark.parametrize("precision", ["float", "half"])
def test_baked_cascades_displace_the_mesh_like_the_live_addon(scene, tmp_path, precision):
    """The Geometry Nodes modifier's positions against the live add-on's at the same frames (the
    mesh a render draws: centred under the camera), within the EXR's precision."""
    from ocean_gerstner.blender import bake, playback, runtime
    from ocean_gerstner.blender.mesh import REST_ATTR

    path, obj, scene = _cascade_blend(tmp_path)
    live = {}
    runtime.flags.rendering = True  # as render_init sets it: the render's horizon mesh
    try:
        for frame in FRAMES:
            scene.frame_set(frame)
            live[frame] = _positions(obj, evaluated=False)
    finally:
        runtime.flags.rendering = False
    manifest = bake.bake(obj, scene, precision=precision)
    playback.use_baked(obj, scene)
    assert obj.ocean_gerstner.playback == "BAKED" and obj.modifiers[0].type == "NODES"
    rest = np.empty(len(obj.data.vertices) * 3, dtype=np.float32)
    obj.data.attributes[REST_ATTR].data.foreach_get("vector", rest)
    assert np.array_equal(_positions(obj, evaluated=False).ravel(), rest)  # the mesh rests
    folder = path.parent / "ocean_bake" / obj.name
    for frame in FRAMES:
        scene.frame_set(frame)
        got = _positions(obj, evaluated=True)
        assert got.shape == live[frame].shape
        # Per cascade the stored RGB rounds by ≤ 2^-11 (half) or 2^-24 (float) of its largest
        # value, and GN's float32 texture coordinate x/L + ½ texel by ≤ 2^-23·(|x| + L) metres,
        # times the displacement's largest gradient; a blended cascade adds two copies
        # (|cos Φ| + |sin Φ| ≤ √2). Set Position rounds the float32 sum once per cascade.
        quantum = 2.0**-11 if precision == "half" else 2.0**-24
        reach = np.abs(rest.reshape(-1, 3)[:, :2]).max(axis=1)
        bound = 0.0
        for c in manifest["cascades"]:
            a = _rgba(folder / bake_files.field_file("displacement", frame, c["index"]))
            b = _rgba(folder / bake_files.field_file("slope", frame, c["index"]))
            gradient = max(np.abs(a[..., 3]).max(), np.abs(b).max())
            shift = 2.0**-23 * (reach + c["period"]) * gradient
            bound = bound + np.sqrt(2.0) * (quantum * np.abs(a[..., :3]).max() + shift)
        ulp = np.spacing(np.abs(live[frame]).max(axis=1).astype(np.float32))
        bound = (bound + len(manifest["cascades"]) * ulp)[:, None]
        err = np.abs(got - live[frame])
        moved = np.abs(live[frame] - rest.reshape(-1, 3)).max()
        near = err[reach < 100.0].max()
        print(
            f"{precision}, frame {frame}: max |GN − live| = {err.max():.3g} m "
            f"({near:.2g} m within 100 m), "
            f"{(err / bound).max():.2f} of the bound; displacement up to {moved:.2f} m"
        )
        assert moved > 0.5 and (err <= bound).all()
    assert np.abs(live[1] - live[3]).max() > 0.1  # the frames differ: the sequence plays


def test_cascade_bakes_chunk_resume_and_name_a_missing_or_corrupt_file(scene, tmp_path):
    import bpy

    from ocean_gerstner.blender import bake, cascade_textures

    path, obj, scene = _cascade_blend(tmp_path)
    one, two = tmp_path / "one", tmp_path / "two"
    bake.bake(obj, scene, folder=str(one))
    for i in (2, 1):
        bake.bake(obj, scene, folder=str(two), chunk=(i, 2))
    names = sorted(p.name for p in one.glob("*.exr"))
    assert len(names) == 21  # 3 frames × (3 cascades × 2 images + the detail)
    assert all((one / n).read_bytes() == (two / n).read_bytes() for n in names)
    (one / bake_files.field_file("slope", 2, 1)).unlink()
    done = []
    bake.bake(obj, scene, folder=str(one), progress=lambda d, t, f: done.append(f))
    assert done == [2] and (one / bake_files.field_file("slope", 2, 1)).is_file()

    bake.bake(obj, scene)  # the default folder, for the playback
    folder = path.parent / "ocean_bake" / obj.name
    missing = folder / bake_files.field_file("slope", 2, 2)
    missing.rename(tmp_path / "aside.exr")
    with pytest.raises(RuntimeError, match=r"slope_c2_0002\.exr' is missing"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    assert obj.ocean_gerstner.playback == "LIVE" and not obj.modifiers  # nothing changed
    (tmp_path / "aside.exr").rename(missing)
    corrupt = folder / bake_files.field_file("displacement", 3, 1)
    corrupt.write_bytes(corrupt.read_bytes()[:200])
    with pytest.raises(RuntimeError, match=r"displacement_c1_0003\.exr' is corrupt"):
        bpy.ops.ocean_gerstner.playback(mode="BAKED")
    corrupt.unlink()
    bake.bake(obj, scene)  # resumes the one frame
    assert bpy.ops.ocean_gerstner.playback(mode="BAKED") == {"FINISHED"}
    surface = obj.active_material.node_tree.nodes[cascade_textures.NODE].node_tree
    shown = {n.image.name for n in surface.nodes if n.bl_idname == "ShaderNodeTexImage"}
    assert shown == {
        f"Ocean Baked {f}" + (f" c{c}" if c else "")
        for f in ("displacement", "slope")
        for c in range(3)
    } | {"Ocean Baked detail"}
    # Back to live: the handler displaces the mesh and the shader reads the live images again.
    assert bpy.ops.ocean_gerstner.playback(mode="LIVE") == {"FINISHED"}
    assert not obj.modifiers
    surface = obj.active_material.node_tree.nodes[cascade_textures.NODE].node_tree
    shown = {n.image.name for n in surface.nodes if n.bl_idname == "ShaderNodeTexImage"}
    assert shown == {cascade_textures.image_name(obj, c, w) for c in range(3) for w in "AB"} | {
        cascade_textures.detail_image_name(obj)
    }
    assert np.abs(_positions(obj, evaluated=False)[:, 2]).max() > 0.5
