"""Pinned mesh data per preset and model: a refactor that is meant to change nothing must leave
what the updater writes as it was, to within float32 rounding (`_fingerprint`).

The pins were taken from the code before the model-interface refactor (issue 8). They are a
regression pin, not a statement of correctness (the other tests check values against physics and
second methods). A change that is meant to alter the sea (a formula, a default) updates them in
the same commit and says why.

Re-pinned (issue 11, exact vertices): ("seed_report", "FFT") puts a 100 m mesh of 129 vertices on
the default 200 m, 128² tile, so every other vertex lies between tile nodes. Those vertices used
to get a bilinear blend of nodes and now get the tile's Fourier sum at their own position (exact
to float32; up to 5 % of Hs in height and 0.14 in normal components from the blend). Every other
pin sits on the tile's nodes and was unchanged, byte for byte.
"""

import numpy as np
import pytest

pytestmark = pytest.mark.blender

MODELS = ("FFT", "GERSTNER", "SEED_REPORT")
FRAMES = (1, 100)

# (preset, model) -> _fingerprint() of positions, normals, foam and the floor's caustic image
# (where there is a floor) at frames 1 and 100.
# Fingerprints replaced sha256 digests of the bytes (issue 10 stop): on an AVX2 machine (OpenBLAS
# core Zen/Haswell) every Gerstner row but the storm's digested otherwise than on the AVX-512
# machine that pinned them. The code was unchanged; the fingerprints were taken from it.
# Digests re-pinned before that: the formula changes of issue 11 (g = 9.80665, JONSWAP's energy
# law, the exact TMA depth factor, Donelan–Banner's β, the report's printed waves) and the
# presets' new tiles.
# Re-pinned again (issue 11, the report's scene): SEED_REPORT on a plane larger than the report's
# 4 units is Froude-scaled to it (every sea preset's SEED_REPORT row), and the seed_report preset
# is the report's 30 × 30 plane 4 units across (its three rows). No other row changed.
PINNED = {
    ("calm_lake", "FFT"): {
        "position": (-6.070258809274742, -6.082764735032589),
        "ocean_normal": (-0.25921192440820917, -0.28792792289624947),
        "ocean_foam": (0.0, 0.0),
    },
    ("calm_lake", "GERSTNER"): {
        "position": (-6.081727914529545, -6.0887276761849165),
        "ocean_normal": (-0.25076320568882715, -0.3200024976887415),
        "ocean_foam": (0.0, 0.0),
    },
    ("calm_lake", "SEED_REPORT"): {
        "position": (-6.089101258325995, -6.160236254410214),
        "ocean_normal": (-0.1901371672582477, -0.15705686230333235),
        "ocean_foam": (0.0, 0.0),
    },
    ("moderate_sea", "FFT"): {
        "position": (-38.64382685243135, -38.577782453384046),
        "ocean_normal": (-0.3332183527101446, -0.36085924412780374),
        "ocean_foam": (-0.11038836418957122, -0.13385435084971523),
    },
    ("moderate_sea", "GERSTNER"): {
        "position": (-38.80088180362431, -38.572195108125875),
        "ocean_normal": (-0.31173481642364576, -0.324363939637511),
        "ocean_foam": (-0.05238746610646212, -0.026973291441986076),
    },
    ("moderate_sea", "SEED_REPORT"): {
        "position": (-38.98471507186664, -38.551576537122116),
        "ocean_normal": (-0.19294309166026263, -0.3301887149689733),
        "ocean_foam": (-0.03033325025192666, -0.02729455578442145),
    },
    ("north_atlantic_storm", "FFT"): {
        "position": (-78.31781957022076, -78.02062104367126),
        "ocean_normal": (-0.41843918797443935, -0.45615493991609607),
        "ocean_foam": (-0.4967243829641208, -0.1592075420914965),
    },
    ("north_atlantic_storm", "GERSTNER"): {
        "position": (-77.51286416454884, -81.17269450427507),
        "ocean_normal": (-0.4812579842355214, -0.3430612497691316),
        "ocean_foam": (-0.12950685198200512, -0.07654263388693175),
    },
    ("north_atlantic_storm", "SEED_REPORT"): {
        "position": (-88.1175466385586, -82.12016103196329),
        "ocean_normal": (-0.3966545675626783, -0.4054625235547755),
        "ocean_foam": (-0.2792467082201832, -0.3594937942009363),
    },
    ("seed_report", "FFT"): {
        "position": (-1.1220209313894036, -0.8993685197534328),
        "ocean_normal": (0.2522347001462618, 0.11214410570234436),
        "ocean_foam": (0.0, 0.0),
    },
    ("seed_report", "GERSTNER"): {
        "position": (-1.3171148565465511, -1.1089401294962895),
        "ocean_normal": (0.4444769093128807, 0.27925536923892536),
        "ocean_foam": (0.0, 0.0),
    },
    ("seed_report", "SEED_REPORT"): {
        "position": (-1.2548520593998649, -1.2479954682435772),
        "ocean_normal": (0.39122967202214287, 0.0013651006366189693),
        "ocean_foam": (0.0, 0.0),
    },
    ("shallow_lagoon", "FFT"): {
        "position": (-12.108096791529235, -12.149384306731745),
        "ocean_normal": (-0.30976471226728075, -0.3268375933158432),
        "ocean_foam": (0.0, 0.0),
        "caustics": (2.0393488826376616, 1.715586757680616),
    },
    ("shallow_lagoon", "GERSTNER"): {
        "position": (-12.151979015280853, -12.219293990981233),
        "ocean_normal": (-0.33443480741121145, -0.2513869425055659),
        "ocean_foam": (0.0, 0.0),
        "caustics": (0.8390445702475943, 1.422153560986307),
    },
    ("shallow_lagoon", "SEED_REPORT"): {
        "position": (-12.180398704727567, -12.324375897651066),
        "ocean_normal": (-0.1914748570970075, -0.37316187858570465),
        "ocean_foam": (0.0, 0.0),
        "caustics": (1.1691527259886674, 1.020780231576052),
    },
    ("tropical_swell", "FFT"): {
        "position": (-45.8373086255216, -45.491980595371054),
        "ocean_normal": (-0.27061422445491506, -0.2953008470609311),
        "ocean_foam": (-0.0587329006046241, 0.01000201998694852),
    },
    ("tropical_swell", "GERSTNER"): {
        "position": (-45.70713703305079, -45.370583330371794),
        "ocean_normal": (-0.3142000984147453, -0.34773338341859394),
        "ocean_foam": (-0.033331240745320054, -0.029688519250914886),
    },
    ("tropical_swell", "SEED_REPORT"): {
        "position": (-45.68605207782491, -45.12676951854794),
        "ocean_normal": (-0.19308736773242555, -0.306646196670162),
        "ocean_foam": (-0.030023197103011563, -0.02422262478187452),
    },
}


# What each fingerprint number may move by without the sea having changed: about one float32
# ulp of the data (positions are up to a few hundred metres), far below any change to the sea.
TOLERANCE = {"position": 1e-4, "ocean_normal": 1e-6, "ocean_foam": 1e-6, "caustics": 1e-6}


def _fingerprint(obj, scene):
    """Per frame and field, Σ w·x / √M over the field's M values x, with fixed N(0, 1) weights w
    ({field: [frame 1, frame 100]}). Bytes would be a pin of the machine too: OpenBLAS's AVX2
    and AVX-512 kernels round the Gerstner sums' matrix products differently (measured:
    OPENBLAS_CORETYPE=Sandybridge changes the digest of bytes), which moves these numbers by
    about one ulp and any change to the sea by far more."""
    import bpy

    data = obj.data
    m = len(data.vertices)
    out = {}
    for frame in FRAMES:
        scene.frame_set(frame)
        fields = {}
        for name, width, prop in (
            ("position", 3, "vector"),
            ("ocean_normal", 3, "vector"),
            ("ocean_foam", 1, "value"),
        ):
            buf = np.empty(m * width, dtype=np.float32)
            data.attributes[name].data.foreach_get(prop, buf)
            fields[name] = buf
        caustics = bpy.data.images.get(f"{obj.name} Caustics")
        if caustics is not None:
            fields["caustics"] = np.empty(len(caustics.pixels), dtype=np.float32)
            caustics.pixels.foreach_get(fields["caustics"])
        for name, values in fields.items():
            w = np.random.default_rng(len(values)).standard_normal(len(values))
            out.setdefault(name, []).append(
                float(w @ values.astype(np.float64)) / len(values) ** 0.5
            )
    return out


def _presets():
    import pathlib

    import ocean_gerstner

    root = pathlib.Path(ocean_gerstner.__file__).parent / "presets"
    return sorted(p.stem for p in root.glob("*.json"))


def fingerprints(scene_factory):
    """{(preset, model): fingerprint} for every shipped preset and model."""
    import bpy

    out = {}
    for preset in _presets():
        for model in MODELS:
            scene = scene_factory()
            assert bpy.ops.ocean_gerstner.add(preset=preset, model=model) == {"FINISHED"}
            obj = bpy.context.view_layer.objects.active
            out[(preset, model)] = _fingerprint(obj, scene)
    return out


def test_mesh_data_is_pinned_for_every_preset_and_model(scene):
    import bpy

    from ocean_gerstner.blender import runtime

    def fresh():
        bpy.ops.wm.read_factory_settings(use_empty=True)
        runtime.clear()
        return bpy.context.scene

    got = fingerprints(fresh)
    assert set(got) == set(PINNED), "presets or models changed: re-pin deliberately"
    changed = {}
    for key, fields in got.items():
        assert set(fields) == set(PINNED[key]), (key, sorted(fields))
        for name, values in fields.items():
            moved = np.abs(np.subtract(values, PINNED[key][name])).max()
            if moved > TOLERANCE[name]:
                changed[key, name] = (values, moved)
    assert not changed, f"mesh data changed: {changed}"
