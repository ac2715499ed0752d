"""The "Ocean Water" node group and the oceans' materials (EEVEE and Cycles from one group).

Reflection is a GGX Glossy, refraction a GGX Refraction (IOR 1.333), mixed by Fresnel: Blender's
Fresnel node or Schlick's approximation built from math nodes (a group input blends the two).
The body colour comes from volume absorption + scattering in Cycles; EEVEE has no volume below
an open plane, so its output replaces the unseen volume by a diffuse "body" lobe weighted by the
light that would not come back from the floor, exp(-depth / absorption distance).
Normals and foam are the engine's mesh attributes (`ocean_normal`, object space; `ocean_foam`).
"""

import bpy

from ..core import ranges
from .nodes import NodeBuilder, group_input, group_output, inp, out

GROUP_NAME = "Ocean Water"
MATERIAL_NAME = "Ocean Water"
NORMAL_ATTRIBUTE = "ocean_normal"
FOAM_ATTRIBUTE = "ocean_foam"
# Bump when the network changes: files saved with an older group get it rebuilt in place.
_VERSION = 2
_TAG = "ocean_gerstner_version"

# name, socket type, default, min, max, tooltip; the settings' own defaults come from core.ranges.
_WATER_COLOR = (*ranges.default("water_color"), 1.0)
_ROUGHNESS = ranges.RANGES["roughness"]
_ABSORPTION = ranges.RANGES["absorption_distance"]
# fmt: off
_INPUTS = (
    ("Water Color", "NodeSocketColor", _WATER_COLOR, None, None,
     "Colour of the light scattered back by deep water"),
    ("Absorption Color", "NodeSocketColor", (0.25, 0.70, 0.80, 1.0), None, None,
     "Tint left after light travels one absorption distance through the water"),
    ("Roughness", "NodeSocketFloat", _ROUGHNESS.default, _ROUGHNESS.low, _ROUGHNESS.high,
     "GGX roughness of reflection and refraction (0 = mirror-flat facets)"),
    ("IOR", "NodeSocketFloat", 1.333, 1.0, 2.0, "Index of refraction (water: 1.333)"),
    ("Schlick", "NodeSocketFloat", 0.0, 0.0, 1.0,
     "0 = Blender's Fresnel node, 1 = Schlick's approximation F0 + (1 - F0)(1 - cos)^5"),
    ("Absorption Distance", "NodeSocketFloat", _ABSORPTION.default, _ABSORPTION.low,
     _ABSORPTION.high, "Distance in metres over which transmitted light falls to 1/e"),
    ("Scattering", "NodeSocketFloat", 1.0, 0.0, 10.0,
     "Scale of the water colour used as the scattering coefficient (Cycles volume)"),
    ("Depth", "NodeSocketFloat", 200.0, 0.0, 100000.0,
     "Water depth in metres seen through the surface (EEVEE body colour)"),
    ("Normal", "NodeSocketVector", (0.0, 0.0, 0.0), None, None,
     "World-space normal from the engine; zero falls back to the mesh normal"),
    ("Foam", "NodeSocketFloat", 0.0, 0.0, 1.0, "Foam amount from the engine (0..1)"),
    ("Foam Strength", "NodeSocketFloat", 1.0, 0.0, 1.0, "Multiplier of the engine's foam"),
    ("Foam Color", "NodeSocketColor", (0.85, 0.88, 0.88, 1.0), None, None, "Colour of foam"),
    ("Foam Scale", "NodeSocketFloat", 1.5, 0.01, 100.0,
     "Frequency of the breaking-up noise, per metre"),
    ("Foam Breakup", "NodeSocketFloat", 0.6, 0.0, 1.0,
     "How strongly the noise tears the foam into patches"),
)
_OUTPUTS = (
    ("Surface", "NodeSocketShader", "Surface shader for Cycles (pairs with Volume)"),
    ("Volume", "NodeSocketShader", "Absorbing and scattering water body (Cycles)"),
    ("Surface EEVEE", "NodeSocketShader", "Surface shader with the body colour built in"),
    ("Fresnel", "NodeSocketFloat", "Reflectance used for the mix"),
    ("Foam Mask", "NodeSocketFloat", "Foam coverage after the breaking-up noise"),
)
# fmt: on


def _build_group(group):
    group.nodes.clear()
    group.interface.clear()
    for name, kind, default, lo, hi, tip in _INPUTS:
        s = group.interface.new_socket(name, in_out="INPUT", socket_type=kind, description=tip)
        s.default_value = default
        if lo is not None:
            s.min_value, s.max_value = lo, hi
        if name == "Normal":
            s.hide_value = True
    for name, kind, tip in _OUTPUTS:
        group.interface.new_socket(name, in_out="OUTPUT", socket_type=kind, description=tip)

    b = NodeBuilder(group)
    group_in = b.node("NodeGroupInput", -1400, 0)
    group_out = b.node("NodeGroupOutput", 900, 0)
    geo = b.node("ShaderNodeNewGeometry", -1400, 400)

    def gi(name):
        return group_input(group_in, name)

    def go(name):
        return group_output(group_out, name)

    # Normal: the engine's, unless the attribute is missing (zero vector) -> mesh normal.
    length = b.node("ShaderNodeVectorMath", -1150, 300, operation="LENGTH")
    b.link(gi("Normal"), length.inputs[0])
    has_normal = b.math("GREATER_THAN", out(length, "Value"), 0.5, -950, 300)
    pick = b.node("ShaderNodeMix", -800, 250, data_type="VECTOR")
    b.link(has_normal, inp(pick, "Factor_Float"))
    b.link(out(geo, "Normal"), inp(pick, "A_Vector"))
    b.link(gi("Normal"), inp(pick, "B_Vector"))
    # Normalise after picking: normalising the zero vector gives NaN, which 0 * NaN keeps.
    unit = b.node("ShaderNodeVectorMath", -650, 250, operation="NORMALIZE")
    b.link(out(pick, "Result_Vector"), unit.inputs[0])
    normal = out(unit, "Vector")

    # Fresnel: Blender's node, and Schlick F0 + (1 - F0)(1 - |N.I|)^5, F0 = ((n-1)/(n+1))^2.
    fresnel_node = b.node("ShaderNodeFresnel", -600, 450)
    b.link(gi("IOR"), inp(fresnel_node, "IOR"))
    b.link(normal, inp(fresnel_node, "Normal"))
    dot = b.node("ShaderNodeVectorMath", -600, 250, operation="DOT_PRODUCT")
    b.link(normal, dot.inputs[0])
    b.link(out(geo, "Incoming"), dot.inputs[1])
    cos = b.math("MINIMUM", b.math("ABSOLUTE", out(dot, "Value"), x=-450, y=250), 1.0, -300, 250)
    f0 = b.math(
        "POWER",
        b.math(
            "DIVIDE",
            b.math("SUBTRACT", gi("IOR"), 1.0, -600, 50),
            b.math("ADD", gi("IOR"), 1.0, -600, -100),
            -450,
            0,
        ),
        2.0,
        -300,
        0,
    )
    pow5 = b.math("POWER", b.math("SUBTRACT", 1.0, cos, -150, 250), 5.0, 0, 250)
    schlick = b.math(
        "ADD",
        f0,
        b.math("MULTIPLY", b.math("SUBTRACT", 1.0, f0, -150, 0), pow5, 150, 100),
        300,
        150,
    )
    choose = b.node("ShaderNodeMix", 450, 400, data_type="FLOAT", clamp_factor=True)
    b.link(gi("Schlick"), inp(choose, "Factor_Float"))
    b.link(out(fresnel_node, "Fac"), inp(choose, "A_Float"))
    b.link(schlick, inp(choose, "B_Float"))
    fresnel = out(choose, "Result_Float")
    b.link(fresnel, go("Fresnel"))

    glossy = b.node("ShaderNodeBsdfGlossy", 0, -200, distribution="GGX")
    refraction = b.node("ShaderNodeBsdfRefraction", 0, -400, distribution="GGX")
    for n in (glossy, refraction):
        inp(n, "Color").default_value = (1.0, 1.0, 1.0, 1.0)
        b.link(gi("Roughness"), inp(n, "Roughness"))
        b.link(normal, inp(n, "Normal"))
    b.link(gi("IOR"), inp(refraction, "IOR"))

    # Foam: the engine's amount, torn into patches where it is thin by a noise threshold.
    coords = b.node("ShaderNodeTexCoord", -1400, -700)
    noise = b.node("ShaderNodeTexNoise", -1150, -700)
    inp(noise, "Detail").default_value = 6.0
    inp(noise, "Roughness").default_value = 0.6
    b.link(out(coords, "Object"), inp(noise, "Vector"))
    b.link(gi("Foam Scale"), inp(noise, "Scale"))
    amount = b.math("MULTIPLY", gi("Foam"), gi("Foam Strength"), -1150, -950)
    threshold = b.math("MULTIPLY", out(noise, "Fac"), gi("Foam Breakup"), -950, -700)
    ramp = b.node("ShaderNodeMapRange", -750, -800, interpolation_type="SMOOTHSTEP", clamp=True)
    b.link(amount, inp(ramp, "Value"))
    b.link(threshold, inp(ramp, "From Min"))
    b.link(b.math("ADD", threshold, 0.3, -950, -900), inp(ramp, "From Max"))
    foam_mask = b.math(
        "MULTIPLY",
        out(ramp, "Result"),
        b.math("GREATER_THAN", amount, 1e-4, -750, -1000),
        -550,
        -850,
    )
    b.link(foam_mask, go("Foam Mask"))
    foam = b.node("ShaderNodeBsdfDiffuse", -300, -1000)
    b.link(gi("Foam Color"), inp(foam, "Color"))
    b.link(normal, inp(foam, "Normal"))

    # Shadow rays pass: the floor gets sunlight (its caustic texture stands in for focusing).
    light_path = b.node("ShaderNodeLightPath", 300, -1000)
    see_through = b.node("ShaderNodeBsdfTransparent", 300, -1200)

    def surface(under, x, y):
        water = b.node("ShaderNodeMixShader", x, y)
        b.link(fresnel, water.inputs[0])
        b.link(under, water.inputs[1])
        b.link(glossy.outputs[0], water.inputs[2])
        foamed = b.node("ShaderNodeMixShader", x + 150, y)
        b.link(foam_mask, foamed.inputs[0])
        b.link(water.outputs[0], foamed.inputs[1])
        b.link(foam.outputs[0], foamed.inputs[2])
        shadow = b.node("ShaderNodeMixShader", x + 300, y)
        b.link(out(light_path, "Is Shadow Ray"), shadow.inputs[0])
        b.link(foamed.outputs[0], shadow.inputs[1])
        b.link(see_through.outputs[0], shadow.inputs[2])
        return shadow.outputs[0]

    b.link(surface(refraction.outputs[0], 400, -300), go("Surface"))

    # EEVEE: body lobe (1 - T) + see-through T, with T the transmittance down to the floor.
    # Transparency, not refraction: EEVEE refracts only what the screen or the probes hold, and
    # the floor under the water is in neither; for deep water T ≈ 0 and the body colour shows.
    body = b.node("ShaderNodeBsdfDiffuse", 0, -600)
    b.link(gi("Water Color"), inp(body, "Color"))
    b.link(normal, inp(body, "Normal"))
    optical = b.math("DIVIDE", gi("Depth"), gi("Absorption Distance"), 0, -800)
    transmit = b.math("EXPONENT", b.math("MULTIPLY", optical, -1.0, 150, -800), x=300, y=-800)
    tint = b.node("ShaderNodeBsdfTransparent", 0, -750)
    b.link(gi("Absorption Color"), inp(tint, "Color"))
    under = b.node("ShaderNodeMixShader", 300, -600)
    b.link(transmit, under.inputs[0])
    b.link(body.outputs[0], under.inputs[1])
    b.link(tint.outputs[0], under.inputs[2])
    b.link(surface(under.outputs[0], 450, -600), go("Surface EEVEE"))

    # Cycles volume (one Principled Volume: Absorption + Scatter added together overflow
    # Cycles' closure stack on an open plane): density 1/distance, sigma_s = density * colour,
    # sigma_a = density * (1 - colour) * (1 - absorption colour).
    scatter_color = b.node(
        "ShaderNodeMix", 0, 700, data_type="RGBA", blend_type="MULTIPLY", clamp_result=True
    )
    inp(scatter_color, "Factor_Float").default_value = 1.0
    b.link(gi("Water Color"), inp(scatter_color, "A_Color"))
    b.link(gi("Scattering"), inp(scatter_color, "B_Color"))
    volume = b.node("ShaderNodeVolumePrincipled", 200, 600)
    inp(volume, "Anisotropy").default_value = 0.6  # water scatters forwards
    b.link(out(scatter_color, "Result_Color"), inp(volume, "Color"))
    b.link(gi("Absorption Color"), inp(volume, "Absorption Color"))
    b.link(b.math("DIVIDE", 1.0, gi("Absorption Distance"), 0, 450), inp(volume, "Density"))
    b.link(volume.outputs[0], go("Volume"))
    group[_TAG] = _VERSION


def ensure_node_group():
    """The "Ocean Water" node group, built once (rebuilt only if an older version is found)."""
    group = bpy.data.node_groups.get(GROUP_NAME)
    if group is None or group.bl_idname != "ShaderNodeTree":
        group = bpy.data.node_groups.new(GROUP_NAME, "ShaderNodeTree")
    if group.get(_TAG) != _VERSION:
        _build_group(group)
    return group


def _build_material(mat, group):
    tree = mat.node_tree
    tree.nodes.clear()
    b = NodeBuilder(tree)
    # Pick the mesh normal where the attribute is missing (zero) *before* the transform:
    # Cycles' Vector Transform turns a zero normal into NaN, which no later mix can hide.
    normal = b.node(
        "ShaderNodeAttribute",
        -1300,
        100,
        attribute_name=NORMAL_ATTRIBUTE,
        attribute_type="GEOMETRY",
    )
    geo = b.node("ShaderNodeNewGeometry", -1300, 400)
    to_object = b.node(
        "ShaderNodeVectorTransform",
        -1100,
        400,
        vector_type="NORMAL",
        convert_from="WORLD",
        convert_to="OBJECT",
    )
    b.link(out(geo, "Normal"), to_object.inputs[0])
    length = b.node("ShaderNodeVectorMath", -1100, 100, operation="LENGTH")
    b.link(out(normal, "Vector"), length.inputs[0])
    has_normal = b.math("GREATER_THAN", out(length, "Value"), 0.5, -950, 100)
    pick = b.node("ShaderNodeMix", -800, 200, data_type="VECTOR")
    b.link(has_normal, inp(pick, "Factor_Float"))
    b.link(to_object.outputs[0], inp(pick, "A_Vector"))
    b.link(out(normal, "Vector"), inp(pick, "B_Vector"))
    to_world = b.node(
        "ShaderNodeVectorTransform",
        -650,
        100,
        vector_type="NORMAL",
        convert_from="OBJECT",
        convert_to="WORLD",
    )
    b.link(out(pick, "Result_Vector"), to_world.inputs[0])
    foam = b.node(
        "ShaderNodeAttribute", -900, -150, attribute_name=FOAM_ATTRIBUTE, attribute_type="GEOMETRY"
    )
    node = b.node("ShaderNodeGroup", -400, 0, node_tree=group, name=GROUP_NAME)
    b.link(to_world.outputs[0], group_input(node, "Normal"))
    b.link(out(foam, "Fac"), group_input(node, "Foam"))
    cycles = b.node("ShaderNodeOutputMaterial", 0, 150, target="CYCLES", name="Output Cycles")
    b.link(group_output(node, "Surface"), inp(cycles, "Surface"))
    b.link(group_output(node, "Volume"), inp(cycles, "Volume"))
    eevee = b.node("ShaderNodeOutputMaterial", 0, -150, target="EEVEE", name="Output EEVEE")
    b.link(group_output(node, "Surface EEVEE"), inp(eevee, "Surface"))
    mat[_TAG] = _VERSION


def _apply_settings(mat, settings):
    """Copy the object's shading settings (or the defaults when None) onto the group node."""
    node = mat.node_tree.nodes[GROUP_NAME]
    defaults = {name: default for name, _, default, *_ in _INPUTS}

    def get(attr, fallback):
        return getattr(settings, attr, fallback) if settings is not None else fallback

    color = tuple(get("water_color", defaults["Water Color"][:3]))[:3]
    group_input(node, "Water Color").default_value = (*color, 1.0)
    group_input(node, "Roughness").default_value = get("roughness", defaults["Roughness"])
    group_input(node, "Schlick").default_value = (
        1.0 if get("fresnel_mode", "BLENDER") == "SCHLICK" else 0.0
    )
    group_input(node, "Absorption Distance").default_value = get(
        "absorption_distance", defaults["Absorption Distance"]
    )
    depth = get("floor_depth", defaults["Depth"]) if get("add_floor", False) else defaults["Depth"]
    group_input(node, "Depth").default_value = depth
    group_input(node, "Foam Strength").default_value = 1.0 if get("foam_enabled", True) else 0.0


def is_water_material(mat):
    """True for a material this module built (any version)."""
    return mat is not None and mat.get(_TAG) is not None


def ensure_water_material(settings=None):
    """The water material of the ocean whose settings are `settings` (its `ocean_gerstner`
    PropertyGroup), created once and updated from them; every ocean has its own (colours and
    roughness differ between a lake and a storm) and all share the "Ocean Water" node group.
    With None: a material named MATERIAL_NAME with the defaults. Repeated calls reuse both."""
    group = ensure_node_group()
    mat = None
    if settings is None:
        name = MATERIAL_NAME
        mat = bpy.data.materials.get(name)
    else:
        obj = settings.id_data
        name = f"{obj.name} Water"
        if obj.data.materials and is_water_material(obj.data.materials[0]):
            mat = obj.data.materials[0]
    if mat is None:
        mat = bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    if mat.get(_TAG) != _VERSION or GROUP_NAME not in mat.node_tree.nodes:
        _build_material(mat, group)
    # EEVEE: opaque shadows. Evaluating this shader for shadow rays made frames 10× slower
    # (113 s against 11 s for a 160×90 storm), and no shadow needs it: with a floor the ocean
    # casts none (floor.ensure_floor), without one its waves shade only themselves.
    mat.use_transparent_shadow = False
    _apply_settings(mat, settings)
    return mat
