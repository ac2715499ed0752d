"""Pinned mesh data per preset and model: a refactor that is meant to change nothing must leave
every byte the updater writes as it was.

The digests were taken from the code before the model-interface refactor (issue 8). They are a
regression pin, not a statement of correctness (the other tests check values against physics and
second methods). A change that is meant to alter the sea (a formula, a default) updates them in
the same commit and says why.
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
PINNED = {
    ("calm_lake", "FFT"): "98f06e74f6acddcf",
    ("calm_lake", "GERSTNER"): "48a8aad9a7b876e3",
    ("calm_lake", "SEED_REPORT"): "896d7ff8f73da8e6",
    ("moderate_sea", "FFT"): "9d732d98f54f65b7",
    ("moderate_sea", "GERSTNER"): "aaf7d4c8e0603252",
    ("moderate_sea", "SEED_REPORT"): "039b730b63ac594f",
    ("north_atlantic_storm", "FFT"): "6ec53b06665edf11",
    ("north_atlantic_storm", "GERSTNER"): "aa1ccb879c6d998b",
    ("north_atlantic_storm", "SEED_REPORT"): "c3bef04efbf2fae3",
    ("seed_report", "FFT"): "6dc4c4640acaebbd",
    ("seed_report", "GERSTNER"): "5926f343126cd728",
    ("seed_report", "SEED_REPORT"): "724aca34fb8b019d",
    ("shallow_lagoon", "FFT"): "611327c84b842dd4",
    ("shallow_lagoon", "GERSTNER"): "94a05279c3f155db",
    ("shallow_lagoon", "SEED_REPORT"): "8de1f05e76efdb31",
    ("tropical_swell", "FFT"): "474b4b5de622c466",
    ("tropical_swell", "GERSTNER"): "91d0241003e48ee5",
    ("tropical_swell", "SEED_REPORT"): "63aa70e05e49d011",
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
