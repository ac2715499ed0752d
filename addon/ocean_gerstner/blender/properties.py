"""The per-object settings `obj.ocean_gerstner`, and their translation to the core's parameters.

Every property a preset may set is listed in PRESET_FIELDS; the translation to OceanParams
works on a plain mapping so that presets can be validated before anything is changed.
"""

import functools
import math

import bpy
from bpy.props import (
    BoolProperty,
    EnumProperty,
    FloatProperty,
    FloatVectorProperty,
    IntProperty,
    StringProperty,
)

from ..core import OceanParams

MODELS = (
    ("FFT", "FFT", "Tessendorf FFT tile sampled at the vertices, tiling across large planes"),
    ("GERSTNER", "Gerstner", "A sum of Gerstner waves drawn from the spectrum"),
    (
        "SEED_REPORT",
        "Seed report",
        "The report's four-wave Gerstner set with its printed formulas (eq. 2.2.2-2.2.5)",
    ),
)
SPECTRA = (
    ("phillips", "Phillips", "Tessendorf's Phillips spectrum"),
    ("pierson_moskowitz", "Pierson-Moskowitz", "Fully developed sea (fetch is ignored)"),
    ("jonswap", "JONSWAP", "Fetch-limited growing sea"),
    ("tma", "TMA", "JONSWAP with the finite-depth (Kitaigorodskii) factor"),
)
SPREADINGS = (
    ("none", "None", "No directional preference: energy spread uniformly over all directions"),
    ("cos2s", "cos 2s", "Longuet-Higgins cos^2s spreading"),
    ("hasselmann", "Hasselmann", "Frequency-dependent spreading of Hasselmann et al. (1980)"),
    ("donelan_banner", "Donelan-Banner", "sech² spreading of Donelan, Hamilton and Hui / Banner"),
)
_SIZES = (32, 64, 128, 256, 512, 1024)
FFT_RESOLUTIONS = tuple((str(n), f"{n}²", f"FFT tile of {n} × {n} samples") for n in _SIZES)
FRESNEL_MODES = (
    ("BLENDER", "Blender", "Blender's Fresnel node"),
    ("SCHLICK", "Schlick", "Schlick's approximation F0 + (1 − F0)(1 − cos θ)⁵ from math nodes"),
)


def _shading_changed(self, context):
    """Shading edits go to the shared water material (rebuilt idempotently) and the floor."""
    from . import floor, material, updater

    if self.is_ocean:
        material.ensure_water_material(self)
        obj = self.id_data
        if obj.users_collection:
            floor.ensure_floor(obj, obj.users_collection[0])
        updater.settings_changed(obj, context.scene if context else None)


def _changed(self, context):
    """Re-evaluate the edited ocean now; errors land in `last_error` (never raise here)."""
    from . import updater

    updater.settings_changed(self.id_data, context.scene if context else None)


class OceanSettings(bpy.types.PropertyGroup):
    is_ocean: BoolProperty(name="Is Ocean", default=False, options={"HIDDEN"})
    last_error: StringProperty(name="Last Error", default="", options={"SKIP_SAVE"})
    preset: StringProperty(name="Preset", default="", description="Last applied preset")

    model: EnumProperty(name="Model", items=MODELS, default="FFT", update=_changed)
    spectrum: EnumProperty(name="Spectrum", items=SPECTRA, default="jonswap", update=_changed)
    wind_speed: FloatProperty(
        name="Wind Speed",
        description="Wind speed U10, 10 m above the sea (m/s)",
        default=10.0,
        min=0.0,
        max=60.0,
        soft_max=35.0,
        unit="VELOCITY",
        update=_changed,
    )
    wind_direction: FloatProperty(
        name="Wind Direction",
        description="Direction the wind blows towards, counter-clockwise from +X (angle)",
        default=0.0,
        min=-2.0 * math.pi,
        max=2.0 * math.pi,
        subtype="ANGLE",
        update=_changed,
    )
    fetch: FloatProperty(
        name="Fetch",
        description="Distance over which the wind has blown (m); JONSWAP and TMA",
        default=100e3,
        min=1.0,
        max=1e7,
        soft_max=1e6,
        unit="LENGTH",
        update=_changed,
    )
    use_finite_depth: BoolProperty(
        name="Finite Depth",
        description="Use the water depth in the dispersion relation (and TMA)",
        default=False,
        update=_changed,
    )
    depth: FloatProperty(
        name="Depth",
        description="Water depth (m), used when Finite Depth is on",
        default=20.0,
        min=0.1,
        max=1e4,
        unit="LENGTH",
        update=_changed,
    )
    spreading: EnumProperty(
        name="Spreading", items=SPREADINGS, default="hasselmann", update=_changed
    )
    swell: FloatProperty(
        name="Swell",
        description="Swell amount (0 = wind sea only, 1 = long-crested swell)",
        default=0.0,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_changed,
    )
    tile_size: FloatProperty(
        name="Tile Size",
        description="Side of the periodic FFT tile (m)",
        default=200.0,
        min=1.0,
        max=1e4,
        unit="LENGTH",
        update=_changed,
    )
    resolution: EnumProperty(
        name="Viewport Resolution",
        items=FFT_RESOLUTIONS,
        default="128",
        description="FFT samples per tile side in the viewport",
        update=_changed,
    )
    render_resolution: EnumProperty(
        name="Render Resolution",
        items=FFT_RESOLUTIONS,
        default="256",
        description="FFT samples per tile side when rendering",
        update=_changed,
    )
    choppiness: FloatProperty(
        name="Choppiness",
        description="Scale λ of the horizontal (choppy) displacement",
        default=1.0,
        min=0.0,
        max=4.0,
        update=_changed,
    )
    seed: IntProperty(
        name="Seed",
        description="Random seed of the wave phases and amplitudes",
        default=0,
        min=0,
        max=2**31 - 1,
        update=_changed,
    )

    use_tolerance: BoolProperty(
        name="Auto Detail",
        description="Let an error budget choose the FFT resolution (FFT) or the wave count "
        "(Gerstner) instead of the values set here",
        default=False,
        update=_changed,
    )
    tolerance: FloatProperty(
        name="Tolerance",
        description="Error budget of Auto Detail: RMS height of the waves left out, as a "
        "fraction of the significant wave height Hs",
        default=0.01,
        min=0.001,
        max=0.5,
        step=0.1,
        precision=3,
        update=_changed,
    )
    wave_count: IntProperty(
        name="Wave Count",
        description="Number of Gerstner waves drawn from the spectrum",
        default=64,
        min=1,
        max=1024,
        update=_changed,
    )
    steepness: FloatProperty(
        name="Steepness",
        description="Global Gerstner steepness Q (0 = sine waves, 1 = cusps)",
        default=0.6,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_changed,
    )

    size: FloatProperty(
        name="Size",
        description="Side of the ocean plane (m)",
        default=200.0,
        min=1.0,
        max=1e5,
        unit="LENGTH",
        update=_changed,
    )
    vertex_resolution: IntProperty(
        name="Viewport Vertices",
        description="Vertices per side of the plane in the viewport",
        default=129,
        min=2,
        max=2048,
        update=_changed,
    )
    render_vertex_resolution: IntProperty(
        name="Render Vertices",
        description="Vertices per side of the plane when rendering",
        default=257,
        min=2,
        max=4096,
        update=_changed,
    )
    time_offset: FloatProperty(
        name="Time Offset",
        description="Ocean time at frame 0 (s)",
        default=0.0,
        min=-1e8,
        max=1e8,
        unit="TIME_ABSOLUTE",
        update=_changed,
    )
    time_speed: FloatProperty(
        name="Time Speed",
        description="Ocean seconds per scene second",
        default=1.0,
        min=-100.0,
        max=100.0,
        update=_changed,
    )

    foam_enabled: BoolProperty(
        name="Foam",
        description="Compute foam where the surface folds (low Jacobian)",
        default=True,
        update=_changed,
    )
    foam_threshold: FloatProperty(
        name="Threshold",
        description="Jacobian below which foam forms (1 = flat sea)",
        default=0.87,
        min=-1.0,
        max=2.0,
        update=_changed,
    )
    foam_decay_time: FloatProperty(
        name="Decay Time",
        description="Time foam takes to fade to 1/e (s)",
        default=2.0,
        min=0.0,
        max=60.0,
        unit="TIME_ABSOLUTE",
        update=_changed,
    )
    foam_image: BoolProperty(
        name="Tile Foam Image",
        description="Also write the FFT tile's foam as the tileable float image '<object> Foam' "
        "(for your own materials or compositing)",
        default=False,
        update=_changed,
    )

    water_color: FloatVectorProperty(
        name="Water Color",
        description="Body colour of deep water (linear RGB)",
        subtype="COLOR",
        size=3,
        default=(0.02, 0.12, 0.16),
        min=0.0,
        max=1.0,
        update=_shading_changed,
    )
    roughness: FloatProperty(
        name="Roughness",
        description="GGX roughness of the surface (0 = mirror)",
        default=0.05,
        min=0.0,
        max=1.0,
        subtype="FACTOR",
        update=_shading_changed,
    )
    fresnel_mode: EnumProperty(
        name="Fresnel", items=FRESNEL_MODES, default="BLENDER", update=_shading_changed
    )
    absorption_distance: FloatProperty(
        name="Absorption Distance",
        description="Depth at which light falls to 1/e (m)",
        default=8.0,
        min=0.01,
        max=1000.0,
        unit="LENGTH",
        update=_shading_changed,
    )
    use_osl: BoolProperty(
        name="Use OSL",
        description="Use the OSL shaders when Cycles renders with OSL",
        default=False,
        update=_shading_changed,
    )
    add_floor: BoolProperty(
        name="Sea Floor",
        description="Add a sea floor with caustics below the surface",
        default=False,
        update=_shading_changed,
    )
    floor_depth: FloatProperty(
        name="Floor Depth",
        description="Depth of the sea floor below the mean surface (m)",
        default=3.0,
        min=0.01,
        max=1000.0,
        unit="LENGTH",
        update=_shading_changed,
    )
    caustics_enabled: BoolProperty(
        name="Caustics",
        description="Project animated caustics onto the sea floor",
        default=True,
        update=_shading_changed,
    )


# Everything a preset file may set (and the CLI may override); the rest is bookkeeping.
PRESET_FIELDS = tuple(
    name
    for name in OceanSettings.__annotations__
    if name not in {"is_ocean", "last_error", "preset"}
)


def settings_values(settings):
    """The preset fields of `settings` as plain Python values (vectors as lists)."""
    out = {}
    for name in PRESET_FIELDS:
        value = getattr(settings, name)
        is_vector = hasattr(value, "__len__") and not isinstance(value, str)
        out[name] = list(value) if is_vector else value
    return out


def ocean_params(values, render=False):
    """OceanParams from preset-field values; raises the core's ValueError on bad values."""
    return _params(
        values["spectrum"],
        float(values["wind_speed"]),
        float(values["wind_direction"]),
        float(values["fetch"]),
        float(values["depth"]) if values["use_finite_depth"] else math.inf,
        values["spreading"],
        float(values["swell"]),
        float(values["tile_size"]),
        int(values["render_resolution" if render else "resolution"]),
        float(values["choppiness"]),
        int(values["seed"]),
    )


@functools.lru_cache(maxsize=32)  # frames rebuild the same parameters: validate them once
def _params(
    spectrum,
    wind_speed,
    wind_direction,
    fetch,
    depth,
    spreading,
    swell,
    tile_size,
    resolution,
    choppiness,
    seed,
):
    return OceanParams(
        spectrum=spectrum,
        wind_speed=wind_speed,
        wind_direction=wind_direction,
        fetch=fetch,
        depth=depth,
        spreading=spreading,
        swell=swell,
        tile_size=tile_size,
        resolution=resolution,
        choppiness=choppiness,
        seed=seed,
    )


def active_ocean(context):
    """The active object if it is an ocean of this add-on, else None."""
    obj = context.object
    return obj if obj is not None and obj.type == "MESH" and obj.ocean_gerstner.is_ocean else None


def scene_time(scene, settings):
    """Ocean time in seconds at the scene's current (sub)frame."""
    fps = scene.render.fps / scene.render.fps_base
    return scene.frame_current_final / fps * settings.time_speed + settings.time_offset


def register():
    bpy.utils.register_class(OceanSettings)
    bpy.types.Object.ocean_gerstner = bpy.props.PointerProperty(type=OceanSettings)


def unregister():
    del bpy.types.Object.ocean_gerstner
    bpy.utils.unregister_class(OceanSettings)
