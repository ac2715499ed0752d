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
PINNED = {
    ("calm_lake", "FFT"): "bf03cb81cb936a28",
    ("calm_lake", "GERSTNER"): "3b572e35e8311042",
    ("calm_lake", "SEED_REPORT"): "60969767fbcd2461",
    ("moderate_sea", "FFT"): "f8620768a01776ca",
    ("moderate_sea", "GERSTNER"): "9e85d2dc69810b9e",
    ("moderate_sea", "SEED_REPORT"): "99369d8abd0b8e4d",
    ("north_atlantic_storm", "FFT"): "4f1ab8cf33b2a940",
    ("north_atlantic_storm", "GERSTNER"): "1eab987c919d95f5",
    ("north_atlantic_storm", "SEED_REPORT"): "f36a57cbea57188b",
    ("seed_report", "FFT"): "a119f1985ea06577",
    ("seed_report", "GERSTNER"): "2a3e8fc19ff8dbaa",
    ("seed_report", "SEED_REPORT"): "e796ff7bfb771d04",
    ("shallow_lagoon", "FFT"): "0b347aa845742013",
    ("shallow_lagoon", "GERSTNER"): "5518ca39f112de67",
    ("shallow_lagoon", "SEED_REPORT"): "bc8eb5329acc9823",
    ("tropical_swell", "FFT"): "1aae6016a24aaf5a",
    ("tropical_swell", "GERSTNER"): "db55c351a3ae5ead",
    ("tropical_swell", "SEED_REPORT"): "ecf1a27c57bfc33c",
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
