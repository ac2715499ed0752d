"""The per-object settings `obj.ocean_gerstner`: the schema and thin update callbacks only.

Limits and defaults of every setting the engine also validates come from core.ranges, so the
properties cannot accept what the core refuses (or refuse what it accepts). Their translation
into the engine's parameters is `translate`; the model list is core.models' registry.
"""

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

from ..core import models
from ..core.ranges import RANGES
from . import shading, updater

MODELS = tuple((cls.name, cls.label, cls.description) for cls in models.REGISTRY.values())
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
JONSWAP_NORMALISATIONS = (
    (
        "energy_law",
        "Energy Law",
        "JONSWAP's measured energy-fetch law, Hs = 0.0016·sqrt(gF/U²)·U²/g",
    ),
    (
        "alpha_fit",
        "Alpha Fit",
        "The alpha = 0.076·(gF/U²)^-0.22 fit of real-time engines (Horvath "
        "2015): 10-35 % more Hs than the measured law",
    ),
)
_SIZES = (32, 64, 128, 256, 512, 1024)
FFT_RESOLUTIONS = tuple((str(n), f"{n}²", f"FFT tile of {n} × {n} samples") for n in _SIZES)
FRESNEL_MODES = (
    ("BLENDER", "Blender", "Blender's Fresnel node"),
    ("SCHLICK", "Schlick", "Schlick's approximation F0 + (1 − F0)(1 − cos θ)⁵ from math nodes"),
    (
        "REPORT",
        "Report",
        "The report's whole shading (Listings 2-3), emitted: Schlick's F (F0 = 0.020373), the "
        "sun's Cook–Torrance GGX highlight, and the sky in the refracted and reflected view "
        "directions mixed by F",
    ),
)


def _changed(self, context):
    """Re-evaluate the edited ocean now; errors land in `last_error` (never raise here)."""
    updater.settings_changed(self.id_data, context.scene if context else None)


def _shading_changed(self, context):
    """Shading edits go to the ocean's water material and floor, then to its geometry."""
    if self.is_ocean:
        shading.ensure(self.id_data, context.scene if context else None)
        _changed(self, context)


def _scene_frame_time(self):
    """Ocean seconds per scene frame (0 without a scene)."""
    scene = bpy.context.scene
    if scene is None:
        return 0.0
    return abs(self.time_speed) * scene.render.fps_base / scene.render.fps


def _get_loop_frames(self):
    step = _scene_frame_time(self)
    return round(self.loop_period / step) if step else 0


def _set_loop_frames(self, frames):
    step = _scene_frame_time(self)
    if step:
        self.loop_period = min(frames * step, RANGES["loop_period"].high)


def _limits(key, kind=float, update=_changed, **props):
    """Property keywords with the range table's hard limits, slider span and default."""
    r = RANGES[key]
    out = {"default": r.default, "min": kind(r.low), "update": update, **props}
    if r.high != math.inf:
        out["max"] = kind(r.high)
    if r.soft_low is not None:
        out["soft_min"] = kind(r.soft_low)
    if r.soft_high is not None:
        out["soft_max"] = kind(r.soft_high)
    return out


class OceanSettings(bpy.types.PropertyGroup):
    is_ocean: BoolProperty(name="Is Ocean", default=False, options={"HIDDEN"})
    last_error: StringProperty(name="Last Error", default="", options={"SKIP_SAVE"})
    preset: StringProperty(name="Preset", default="", description="Last applied preset")

    model: EnumProperty(name="Model", items=MODELS, default=models.DEFAULT, update=_changed)
    spectrum: EnumProperty(name="Spectrum", items=SPECTRA, default="jonswap", update=_changed)
    wind_speed: FloatProperty(
        name="Wind Speed",
        description="Wind speed U10, 10 m above the sea (m/s)",
        unit="VELOCITY",
        **_limits("wind_speed"),
    )
    wind_direction: FloatProperty(
        name="Wind Direction",
        description="Direction the wind blows towards, counter-clockwise from +X (angle)",
        subtype="ANGLE",
        **_limits("wind_direction"),
    )
    fetch: FloatProperty(
        name="Fetch",
        description="Distance over which the wind has blown (m); JONSWAP and TMA",
        unit="LENGTH",
        **_limits("fetch"),
    )
    jonswap_normalisation: EnumProperty(
        name="JONSWAP Energy",
        items=JONSWAP_NORMALISATIONS,
        default="energy_law",
        description="How JONSWAP and TMA set the energy of a fetch-limited sea",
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
        unit="LENGTH",
        **_limits("depth"),
    )
    spreading: EnumProperty(
        name="Spreading", items=SPREADINGS, default="hasselmann", update=_changed
    )
    swell: FloatProperty(
        name="Swell",
        description="Swell amount (0 = wind sea only, 1 = long-crested swell)",
        subtype="FACTOR",
        **_limits("swell"),
    )
    tile_size: FloatProperty(
        name="Tile Size",
        description="Side of the periodic FFT tile (m)",
        unit="LENGTH",
        **_limits("tile_size"),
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
        default=str(RANGES["resolution"].default),
        description="FFT samples per tile side when rendering",
        update=_changed,
    )
    choppiness: FloatProperty(
        name="Choppiness",
        description="Scale λ of the horizontal (choppy) displacement",
        **_limits("choppiness"),
    )
    seed: IntProperty(
        name="Seed",
        description="Random seed of the wave phases and amplitudes",
        **_limits("seed", int),
    )
    cascade_count: IntProperty(
        name="Cascades",
        description="FFT tiles of incommensurate sizes summed into one sea (FFT Cascades)",
        **_limits("cascade_count", int),
    )
    cascade_size: FloatProperty(
        name="Largest Tile",
        description="Side of the largest cascade's tile (m); 0 chooses the sizes from the spectrum",
        unit="LENGTH",
        **_limits("cascade_size"),
    )
    horizon_distance: FloatProperty(
        name="Horizon Limit",
        description="Farthest the sea reaches (m): it goes to the horizon of the viewpoint's "
        "height plus a margin, at least 20 km, never past this",
        unit="LENGTH",
        **_limits("horizon_distance"),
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
        step=0.1,
        precision=3,
        **_limits("tolerance"),
    )
    wave_count: IntProperty(
        name="Wave Count",
        description="Number of Gerstner waves drawn from the spectrum",
        **_limits("wave_count", int),
    )
    steepness: FloatProperty(
        name="Steepness",
        description="Global Gerstner steepness Q (0 = sine waves, 1 = cusps)",
        subtype="FACTOR",
        **_limits("steepness"),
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

    loop_period: FloatProperty(
        name="Loop Period",
        description="Ocean seconds after which the sea repeats exactly (frequencies quantised "
        "to whole cycles per period); 0 = no loop",
        **_limits("loop_period", unit="TIME_ABSOLUTE"),
    )
    loop_frames: IntProperty(
        name="Loop Frames",
        description="The loop period in scene frames (at the scene's frame rate and time speed)",
        min=0,
        get=_get_loop_frames,
        set=_set_loop_frames,
    )

    playback: EnumProperty(
        name="Playback",
        items=(
            ("LIVE", "Live", "The add-on evaluates the waves every frame"),
            (
                "BAKED",
                "Baked",
                "Blender-native nodes play the baked image sequences (renders without the add-on)",
            ),
        ),
        default="LIVE",
        options=set(),
    )
    bake_folder: StringProperty(
        name="Bake Folder",
        description="Where the bake goes (empty: //ocean_bake/<object> beside the .blend)",
        default="",
        subtype="DIR_PATH",
    )
    bake_float32: BoolProperty(
        name="Full Float",
        description="Bake 32-bit float EXRs (default 16-bit half float)",
        default=False,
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
        **_limits("foam_threshold"),
    )
    foam_decay_time: FloatProperty(
        name="Decay Time",
        description="Time foam takes to fade to 1/e (s)",
        unit="TIME_ABSOLUTE",
        **_limits("foam_decay_time"),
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
        **_limits("water_color", update=_shading_changed),
    )
    roughness: FloatProperty(
        name="Roughness",
        description="GGX roughness of the surface (0 = mirror)",
        subtype="FACTOR",
        **_limits("roughness", update=_shading_changed),
    )
    fresnel_mode: EnumProperty(
        name="Fresnel", items=FRESNEL_MODES, default="BLENDER", update=_shading_changed
    )
    absorption_distance: FloatProperty(
        name="Absorption Distance",
        description="Depth at which light falls to 1/e (m)",
        unit="LENGTH",
        **_limits("absorption_distance", update=_shading_changed),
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
        unit="LENGTH",
        **_limits("floor_depth", update=_shading_changed),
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
    if name
    not in {
        "is_ocean",
        "last_error",
        "preset",
        "loop_frames",
        "playback",
        "bake_folder",
        "bake_float32",
    }
)


def register():
    bpy.utils.register_class(OceanSettings)
    bpy.types.Object.ocean_gerstner = bpy.props.PointerProperty(type=OceanSettings)


def unregister():
    del bpy.types.Object.ocean_gerstner
    bpy.utils.unregister_class(OceanSettings)
