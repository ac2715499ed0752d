"""Shipped presets are physically sensible; bad preset files are refused and change nothing."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest

pytestmark = pytest.mark.blender

SHIPPED = (
    "calm_lake",
    "moderate_sea",
    "north_atlantic_storm",
    "tropical_swell",
    "shallow_lagoon",
    "seed_report",
)
G = 9.80665  # standard gravity, m/s²


def _add(preset, **kwargs):
    import bpy

    assert bpy.ops.ocean_gerstner.add(
        preset=preset, add_camera=False, add_sun=False, add_sky=False, **kwargs
    ) == {"FINISHED"}
    return bpy.context.view_layer.objects.active


def test_every_shipped_preset_is_listed_and_valid(scene):
    from ocean_gerstner.blender import presets_io

    available = presets_io.available()
    assert set(SHIPPED) <= set(available)
    for name in SHIPPED:
        presets_io.load(available[name])
        assert presets_io.describe(available[name])


@pytest.mark.parametrize("name", SHIPPED)
def test_operator_applies_the_preset(scene, name):
    from ocean_gerstner.blender import presets_io

    doc = json.loads(presets_io.available()[name].read_text())
    obj = _add(name, vertex_resolution=16)  # the argument overrides the preset's value
    s = obj.ocean_gerstner
    assert s.preset == name and s.vertex_resolution == 16
    for field, value in doc["settings"].items():
        if field == "vertex_resolution":
            continue
        got = getattr(s, field)
        if isinstance(value, list):
            assert list(got) == pytest.approx(value, abs=1e-6), field
        elif isinstance(value, float):
            assert got == pytest.approx(value, rel=1e-6), field
        else:
            assert str(got) == str(value) if field.endswith("resolution") else got == value, field


def _fully_developed_hs(u10):
    """Pierson–Moskowitz significant wave height 0.2202·U10²/g (DESIGN.md)."""
    return 0.2202 * u10**2 / G


def test_presets_describe_the_seas_their_names_promise(scene):
    from ocean_gerstner.blender import presets_io

    v = {name: presets_io.load(presets_io.path_of(name)) for name in SHIPPED}
    storm, calm, lagoon = v["north_atlantic_storm"], v["calm_lake"], v["shallow_lagoon"]
    assert 20.0 <= storm["wind_speed"] <= 32.0  # Beaufort 9-11
    assert storm["foam_enabled"] and storm["choppiness"] >= 1.0
    # The storm's tile must hold its peak wave: PM peak ω_p = 0.877 g / U19.5.
    peak_wavelength = 2 * math.pi * G / (0.877 * G / (1.026 * storm["wind_speed"])) ** 2
    assert storm["tile_size"] >= 1.2 * peak_wavelength
    assert _fully_developed_hs(storm["wind_speed"]) > 10.0
    assert calm["wind_speed"] <= 5.0 and calm["use_finite_depth"] and not calm["foam_enabled"]
    assert lagoon["spectrum"] == "tma" and lagoon["use_finite_depth"] and lagoon["add_floor"]
    assert lagoon["depth"] <= 5.0 and lagoon["floor_depth"] == pytest.approx(lagoon["depth"])
    assert v["seed_report"]["model"] == "SEED_REPORT"
    assert v["tropical_swell"]["swell"] >= 0.5
    assert v["moderate_sea"]["model"] == "FFT"
    assert 6.0 <= v["moderate_sea"]["wind_speed"] <= 12.0


@pytest.mark.parametrize("name", ["moderate_sea", "north_atlantic_storm", "tropical_swell"])
def test_foam_presets_whiten_the_sea_as_much_as_real_whitecaps(scene, name):
    """Whitecap coverage of Monahan & O'Muircheartaigh (1980), W = 3.84e-6 · U10^3.41: the
    fraction of the render tile whose instantaneous foam is at least half, over a few times,
    within a factor of two of W."""
    from ocean_gerstner.blender import presets_io
    from ocean_gerstner.core import FFTOcean, foam
    from ocean_gerstner.translate import ocean_params

    v = presets_io.load(presets_io.path_of(name))
    assert v["foam_enabled"]
    ocean = FFTOcean(ocean_params(SimpleNamespace(**v), render=True))
    white = np.mean(
        [
            foam.coverage(
                ocean.evaluate(t, fields=("jacobian",))["jacobian"], threshold=v["foam_threshold"]
            )
            >= 0.5
            for t in (1.0, 4.5, 9.0, 14.5)
        ]
    )
    expected = 3.84e-6 * v["wind_speed"] ** 3.41
    assert expected / 2 < white < 2 * expected, (white, expected)


@pytest.mark.parametrize(
    "name",
    ["calm_lake", "moderate_sea", "north_atlantic_storm", "shallow_lagoon", "tropical_swell"],
)
def test_the_wave_height_a_preset_promises_is_the_one_it_makes(scene, name):
    """ "Hs about X" in a description is 4·sqrt(m0) of the preset's spectrum (within 10 %), and
    the mean over seeds of its rendered tile's 4·std(height) agrees with both."""
    import re

    from ocean_gerstner.blender import presets_io
    from ocean_gerstner.core import FFTOcean, spectra
    from ocean_gerstner.translate import ocean_params

    path = presets_io.path_of(name)
    promised = re.search(r"Hs about ([0-9.]+) (cm|m)\b", presets_io.describe(path))
    assert promised, "the description states no wave height"
    hs_promised = float(promised[1]) / (100.0 if promised[2] == "cm" else 1.0)
    v = presets_io.load(path)
    params = ocean_params(SimpleNamespace(**v), render=True)
    omega = np.linspace(0.02, 40.0, 400001)
    hs_spectrum = spectra.significant_wave_height(spectra.frequency_spectrum(params, omega), omega)
    assert hs_spectrum == pytest.approx(hs_promised, rel=0.1)
    tiles = [
        FFTOcean(ocean_params(SimpleNamespace(**dict(v, seed=seed)))).evaluate(
            0.0, fields=("displacement",)
        )
        for seed in range(6)
    ]
    hs_tiles = np.mean([4 * t["displacement"][..., 2].std() for t in tiles])
    assert hs_tiles == pytest.approx(hs_promised, rel=0.15)


def _write(path, doc):
    path.write_text(doc if isinstance(doc, str) else json.dumps(doc))
    return path


@pytest.mark.parametrize(
    "doc, field",
    [
        ('{"settings": {"wind_speed": 10', "JSON"),
        ({"settings": {"wind_speed": 500.0}}, "wind_speed"),
        ({"settings": {"wind_speed": "fast"}}, "wind_speed"),
        ({"settings": {"spectrum": "bretschneider"}}, "spectrum"),
        ({"settings": {"resolution": 100}}, "resolution"),
        ({"settings": {"water_colour": [0, 0, 1]}}, "water_colour"),
        ({"settings": {"water_color": [0, 0]}}, "water_color"),
        ({"settings": {"foam_enabled": 1}}, "foam_enabled"),
        ({"settings": {"seed": 1.5}}, "seed"),
        ({"wind_speed": 10.0}, "settings"),
    ],
)
def test_bad_preset_file_is_refused_naming_file_and_field(scene, tmp_path, doc, field):
    import bpy

    from ocean_gerstner.blender import presets_io

    obj = _add("moderate_sea", vertex_resolution=12)
    bad = _write(presets_io.user_dir() / "broken.json", doc)
    before = presets_io.settings_values(obj.ocean_gerstner)
    with pytest.raises(presets_io.PresetError) as err:
        presets_io.apply(obj.ocean_gerstner, "broken")
    assert str(bad) in str(err.value) and field in str(err.value)
    with pytest.raises(RuntimeError, match="broken.json"):
        bpy.ops.ocean_gerstner.apply_preset(preset="broken")
    assert presets_io.settings_values(obj.ocean_gerstner) == before
    assert obj.ocean_gerstner.preset == "moderate_sea"


def test_out_of_range_operator_argument_is_refused(scene):
    import bpy

    with pytest.raises((TypeError, ValueError)):
        bpy.ops.ocean_gerstner.add(model="SPLASH")
    from ocean_gerstner.blender import presets_io

    with pytest.raises(presets_io.PresetError, match=r"'wind_speed' = 75"):
        presets_io.check_value("wind_speed", 75.0, "operator argument")


def test_user_preset_round_trip_is_atomic_and_outside_the_addon(scene):
    from ocean_gerstner.blender import presets_io

    obj = _add("calm_lake", vertex_resolution=12)
    obj.ocean_gerstner.wind_speed = 4.5
    path = presets_io.save(obj.ocean_gerstner, "my_lake", "a breezier lake")
    assert path.parent == presets_io.user_dir()
    assert presets_io.SHIPPED_DIR not in path.parents
    assert [p.name for p in path.parent.iterdir()] == ["my_lake.json"]  # no temp files left
    assert "my_lake" in presets_io.available()
    other = _add("moderate_sea", vertex_resolution=12)
    presets_io.apply(other.ocean_gerstner, "my_lake")
    assert other.ocean_gerstner.wind_speed == pytest.approx(4.5)
    assert presets_io.settings_values(other.ocean_gerstner) == presets_io.settings_values(
        obj.ocean_gerstner
    )
    with pytest.raises(presets_io.PresetError, match="preset name"):
        presets_io.save(obj.ocean_gerstner, "../escape")
