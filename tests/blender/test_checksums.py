"""Pinned mesh data per preset and model: a refactor that is meant to change nothing must leave
every byte the updater writes as it was.

The digests were taken from the code before the model-interface refactor (issue 8). They are a
regression pin, not a statement of correctness (the other tests check values against physics and
second methods). A change that is meant to alter the sea (a formula, a default) updates them in
the same commit and says why.

Re-pinned (issue 11, exact vertices): ("seed_report", "FFT") puts a 100 m mesh of 129 vertices on
the default 200 m, 128² tile, so every other vertex lies between tile nodes. Those vertices used
to get a bilinear blend of nodes and now get the tile's Fourier sum at their own position (exact
to float32; up to 5 % of Hs in height and 0.14 in normal components from the blend). Every other
pin sits on the tile's nodes and is unchanged, byte for byte.
"""

import hashlib

import numpy as np
import pytest

pytestmark = pytest.mark.blender

MODELS = ("FFT", "GERSTNER", "SEED_REPORT")
FRAMES = (1, 100)

# (preset, model) -> sha256 prefix of positions, normals, foam and the floor's caustic image (where
# there is a floor) at frames 1 and 100.
# Re-pinned: the formula changes of issue 11 (g = 9.80665, JONSWAP's energy law, the exact TMA
# depth factor, Donelan–Banner's β, the report's printed waves) and the presets' new tiles.
# Re-pinned again (issue 11, the report's scene): SEED_REPORT on a plane larger than the report's
# 4 units is Froude-scaled to it (every sea preset's SEED_REPORT row), and the seed_report preset
# is the report's 30 × 30 plane 4 units across (its three rows). No other row changed.
PINNED = {
    ("calm_lake", "FFT"): "98f06e74f6acddcf",
    ("calm_lake", "GERSTNER"): "48a8aad9a7b876e3",
    ("calm_lake", "SEED_REPORT"): "ecdd891428601fc8",
    ("moderate_sea", "FFT"): "9d732d98f54f65b7",
    ("moderate_sea", "GERSTNER"): "aaf7d4c8e0603252",
    ("moderate_sea", "SEED_REPORT"): "2f358f77416da60b",
    ("north_atlantic_storm", "FFT"): "6ec53b06665edf11",
    ("north_atlantic_storm", "GERSTNER"): "aa1ccb879c6d998b",
    ("north_atlantic_storm", "SEED_REPORT"): "f617c6ba1e19b4fa",
    ("seed_report", "FFT"): "62599b17f4fb2f04",
    ("seed_report", "GERSTNER"): "d20f61d241d22fa8",
    ("seed_report", "SEED_REPORT"): "e5464906fb1a53b4",
    ("shallow_lagoon", "FFT"): "611327c84b842dd4",
    ("shallow_lagoon", "GERSTNER"): "94a05279c3f155db",
    ("shallow_lagoon", "SEED_REPORT"): "8a529a01b0d70897",
    ("tropical_swell", "FFT"): "474b4b5de622c466",
    ("tropical_swell", "GERSTNER"): "91d0241003e48ee5",
    ("tropical_swell", "SEED_REPORT"): "d8b98d3a6e3ae3aa",
}


def _digest(obj, scene):
    import bpy

    h = hashlib.sha256()
    data = obj.data
    m = len(data.vertices)
    for frame in FRAMES:
        scene.frame_set(frame)
        for name, width, prop in (
            ("position", 3, "vector"),
            ("ocean_normal", 3, "vector"),
            ("ocean_foam", 1, "value"),
        ):
            buf = np.empty(m * width, dtype=np.float32)
            data.attributes[name].data.foreach_get(prop, buf)
            h.update(buf.tobytes())
        caustics = bpy.data.images.get(f"{obj.name} Caustics")
        if caustics is not None:
            px = np.empty(len(caustics.pixels), dtype=np.float32)
            caustics.pixels.foreach_get(px)
            h.update(px.tobytes())
    return h.hexdigest()[:16]


def _presets():
    import pathlib

    import ocean_gerstner

    root = pathlib.Path(ocean_gerstner.__file__).parent / "presets"
    return sorted(p.stem for p in root.glob("*.json"))


def digests(scene_factory):
    """{(preset, model): digest} for every shipped preset and model."""
    import bpy

    out = {}
    for preset in _presets():
        for model in MODELS:
            scene = scene_factory()
            assert bpy.ops.ocean_gerstner.add(preset=preset, model=model) == {"FINISHED"}
            obj = bpy.context.view_layer.objects.active
            out[(preset, model)] = _digest(obj, scene)
    return out


def test_mesh_data_is_pinned_for_every_preset_and_model(scene):
    import bpy

    from ocean_gerstner.blender import runtime

    def fresh():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        runtime.clear()
        return bpy.context.scene

    got = digests(fresh)
    assert set(got) == set(PINNED), "presets or models changed: re-pin deliberately"
    changed = {k: v for k, v in got.items() if PINNED[k] != v}
    assert not changed, f"mesh data changed for {sorted(changed)}"
