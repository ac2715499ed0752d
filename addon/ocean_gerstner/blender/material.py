"""The "Ocean Water" node group and the oceans' materials (EEVEE and Cycles from one group).

Reflection is a GGX Glossy, refraction a GGX Refraction (IOR 1.333), mixed by Fresnel: Blender's
Fresnel node or Schlick's approximation built from math nodes (a group input blends the two).
The body colour comes from volume absorption + scattering in Cycles; EEVEE has no volume below
an open plane, so its output replaces the unseen volume by a diffuse "body" lobe weighted by the
light that would not come back from the floor, exp(-depth / absorption distance).
Normals and foam are the engine's mesh attributes (`ocean_normal`, object space; `ocean_foam`).

The report's shading (a group input switches to it, see _report_shading) replaces all of that
by its Listings 2-3, evaluated in math nodes and emitted: the sun's Cook-Torrance highlight plus
the sky seen in the reflected and refracted directions, mixed by Schlick's F. Blender's Sky
Texture node takes a direction, so the group holds two, set to the world's sky (apply_lighting).
"""

import math

import bpy

from ..core import ranges
from . import sun
from .nodes import NodeBuilder, group_input, group_output, inp, linked_source, out

GROUP_NAME = "Ocean Water"
MATERIAL_NAME = "Ocean Water"
NORMAL_ATTRIBUTE = "ocean_normal"
FOAM_ATTRIBUTE = "ocean_foam"
# Bump when the network changes: files saved with an older group get it rebuilt in place.
_VERSION = 3
_TAG = "ocean_gerstner_version"
SKY_NODES = ("Report Sky Reflected", "Report Sky Refracted")  # the sky looked up per direction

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
    ("Report", "NodeSocketFloat", 0.0, 0.0, 1.0,
     "1 = the report's shading (Listings 2-3), emitted: the sun's Cook-Torrance GGX highlight "
     "plus the sky in the refracted and reflected directions, mixed by Schlick's F"),
    ("Sun Direction", "NodeSocketVector", (0.0, 0.0, 1.0), None, None,
     "World-space direction towards the sun lamp (report shading)"),
    ("Sun Color", "NodeSocketColor", (1.0, 1.0, 1.0, 1.0), None, None,
     "Colour of the sun lamp (report shading)"),
    ("Sun Strength", "NodeSocketFloat", 0.0, 0.0, 1.0e5,
     "Strength (irradiance) of the sun lamp (report shading)"),
    ("Sky Texture", "NodeSocketFloat", 0.0, 0.0, 1.0,
     "1 = the sky is the group's Sky Texture nodes (the world's), 0 = the flat Sky Color"),
    ("Sky Color", "NodeSocketColor", (0.0, 0.0, 0.0, 1.0), None, None,
     "Sky of a world without a Sky Texture (report shading)"),
    ("Sky Strength", "NodeSocketFloat", 1.0, 0.0, 1.0e5,
     "Strength of the world's Background (report shading)"),
)
_OUTPUTS = (
    ("Surface", "NodeSocketShader", "Surface shader for Cycles (pairs with Volume)"),
    ("Volume", "NodeSocketShader", "Absorbing and scattering water body (Cycles)"),
    ("Surface EEVEE", "NodeSocketShader", "Surface shader with the body colour built in"),
    ("Fresnel", "NodeSocketFloat", "Reflectance used for the mix"),
    ("Foam Mask", "NodeSocketFloat", "Foam coverage after the breaking-up noise"),
    ("Sky Reflected", "NodeSocketColor", "The sky in the reflected view direction (report)"),
    ("Sky Refracted", "NodeSocketColor", "The sky in the refracted view direction (report)"),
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
    one_minus_f0 = b.math("SUBTRACT", 1.0, f0, -150, 0)

    def schlick(cos, x, y):
        pow5 = b.math("POWER", b.math("SUBTRACT", 1.0, cos, x, y), 5.0, x + 150, y)
        return b.math("ADD", f0, b.math("MULTIPLY", one_minus_f0, pow5, x + 300, y), x + 450, y)

    choose = b.node("ShaderNodeMix", 450, 400, data_type="FLOAT", clamp_factor=True)
    b.link(gi("Schlick"), inp(choose, "Factor_Float"))
    b.link(out(fresnel_node, "Fac"), inp(choose, "A_Float"))
    b.link(schlick(cos, -150, 250), inp(choose, "B_Float"))
    report, report_fresnel = _report_shading(b, gi, go, normal, out(geo, "Incoming"), schlick)
    pick_fresnel = b.node("ShaderNodeMix", 600, 400, data_type="FLOAT", clamp_factor=True)
    b.link(gi("Report"), inp(pick_fresnel, "Factor_Float"))
    b.link(out(choose, "Result_Float"), inp(pick_fresnel, "A_Float"))
    b.link(report_fresnel, inp(pick_fresnel, "B_Float"))
    fresnel = out(pick_fresnel, "Result_Float")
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
        look = b.node("ShaderNodeMixShader", x + 75, y - 150)
        b.link(gi("Report"), look.inputs[0])
        b.link(water.outputs[0], look.inputs[1])
        b.link(report, look.inputs[2])
        foamed = b.node("ShaderNodeMixShader", x + 150, y)
        b.link(foam_mask, foamed.inputs[0])
        b.link(look.outputs[0], foamed.inputs[1])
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


def _report_shading(b, gi, go, normal, view, schlick):
    """The report's shading (Listings 2-3) from math nodes: (its emission shader, its ambient
    Fresnel). With n the normal, v the direction to the viewer, l to the sun, h = (l + v)/|l + v|,
    F(c) = F0 + (1 - F0)(1 - c)^5 and alpha = roughness²:
        specular = F(max(v.h, 0)) G D / (4 (n.l)(n.v)) (n.l) E_sun,
        D = alpha² / (pi ((n.h)²(alpha² - 1) + 1)²), G = G1(n.l) G1(n.v),
        G1(x) = x / (x (1 - k) + k), k = alpha / 2 (Karis 2013),
        ambient = mix(sky(refract(-v, n, 1/IOR)), sky(reflect(-v, n)), F(max(v.n, 0))).
    The (n.l) E_sun factor is the reflectance equation's for a sun of irradiance E_sun; the
    mirror direction's half vector is n, hence F(v.n) in the ambient mix. Math nodes divide by
    zero as 0, so f is 0 where the sun or the viewer is below the local surface."""
    x0, y0 = -1400, 1100  # a region of its own, above the rest of the network
    light = b.vmath("NORMALIZE", gi("Sun Direction"), x=x0, y=y0)
    half = b.vmath("NORMALIZE", b.vmath("ADD", light, view, x=x0, y=y0 - 150), x=x0 + 150, y=y0)

    def clamped_dot(u, w, x, y):
        return b.math("MAXIMUM", b.vmath("DOT_PRODUCT", u, w, x=x, y=y), 0.0, x + 150, y)

    nl = clamped_dot(normal, light, x0 + 300, y0)
    nv = clamped_dot(normal, view, x0 + 300, y0 - 150)
    nh = b.vmath("DOT_PRODUCT", normal, half, x=x0 + 300, y=y0 - 300)
    vh = clamped_dot(view, half, x0 + 300, y0 - 450)
    alpha = b.math("MULTIPLY", gi("Roughness"), gi("Roughness"), x0 + 600, y0 + 150)
    alpha2 = b.math("MULTIPLY", alpha, alpha, x0 + 750, y0 + 150)
    # D = alpha² / (pi ((n.h)²(alpha² - 1) + 1)²)
    nh2 = b.math("MULTIPLY", nh, nh, x0 + 600, y0 - 300)
    base = b.math(
        "ADD",
        b.math("MULTIPLY", nh2, b.math("SUBTRACT", alpha2, 1.0, x0 + 750, y0), x0 + 900, y0),
        1.0,
        x0 + 1050,
        y0,
    )
    denom_d = b.math(
        "MULTIPLY", math.pi, b.math("MULTIPLY", base, base, x0 + 1200, y0), x0 + 1350, y0
    )
    ggx = b.math("DIVIDE", alpha2, denom_d, x0 + 1500, y0)
    # G = G1(n.l) G1(n.v), G1(x) = x / (x (1 - k) + k), k = alpha / 2
    k = b.math("MULTIPLY", alpha, 0.5, x0 + 900, y0 + 150)
    one_minus_k = b.math("SUBTRACT", 1.0, k, x0 + 1050, y0 + 150)

    def g1(x_dot, y):
        return b.math(
            "DIVIDE",
            x_dot,
            b.math("ADD", b.math("MULTIPLY", x_dot, one_minus_k, x0 + 900, y), k, x0 + 1050, y),
            x0 + 1200,
            y,
        )

    smith = b.math("MULTIPLY", g1(nl, y0 - 600), g1(nv, y0 - 750), x0 + 1350, y0 - 650)
    fgd = b.math(
        "MULTIPLY",
        b.math("MULTIPLY", schlick(vh, x0 + 600, y0 - 450), smith, x0 + 1500, y0 - 450),
        ggx,
        x0 + 1650,
        y0 - 300,
    )
    four_nl_nv = b.math(
        "MULTIPLY", b.math("MULTIPLY", nl, nv, x0 + 1500, y0 - 900), 4.0, x0 + 1650, y0 - 900
    )
    f = b.math("DIVIDE", fgd, four_nl_nv, x0 + 1800, y0 - 300)
    irradiance = b.math(
        "MULTIPLY",
        b.math("MULTIPLY", f, nl, x0 + 1950, y0 - 300),
        gi("Sun Strength"),
        x0 + 1950,
        y0 - 450,
    )
    specular = b.vmath("SCALE", gi("Sun Color"), x=x0 + 2100, y=y0 - 300, scale=irradiance)

    # Ambient: the sky in the refracted and reflected view directions, mixed by F(v.n).
    incident = b.vmath("SCALE", view, x=x0, y=y0 - 1050, scale=-1.0)
    eta = b.math("DIVIDE", 1.0, gi("IOR"), x0, y0 - 1200)
    directions = (
        b.vmath("REFLECT", incident, normal, x=x0 + 150, y=y0 - 1050),
        b.vmath("REFRACT", incident, normal, x=x0 + 150, y=y0 - 1200, scale=eta),
    )
    skies = []
    outputs = ("Sky Reflected", "Sky Refracted")
    for i, (name, direction, output) in enumerate(zip(SKY_NODES, directions, outputs, strict=True)):
        y = y0 - 1050 - 200 * i
        sky = b.node("ShaderNodeTexSky", x0 + 300, y, name=name, label=name)
        b.link(direction, inp(sky, "Vector"))
        flat_or_sky = b.node("ShaderNodeMix", x0 + 600, y, data_type="RGBA")
        b.link(gi("Sky Texture"), inp(flat_or_sky, "Factor_Float"))
        b.link(gi("Sky Color"), inp(flat_or_sky, "A_Color"))
        b.link(out(sky, "Color"), inp(flat_or_sky, "B_Color"))
        seen = b.vmath(
            "SCALE", out(flat_or_sky, "Result_Color"), x=x0 + 750, y=y, scale=gi("Sky Strength")
        )
        b.link(seen, go(output))
        skies.append(seen)
    fresnel = schlick(nv, x0 + 900, y0 - 1400)
    ambient = b.node("ShaderNodeMix", x0 + 1500, y0 - 1100, data_type="VECTOR")
    b.link(fresnel, inp(ambient, "Factor_Float"))
    b.link(skies[1], inp(ambient, "A_Vector"))  # refracted
    b.link(skies[0], inp(ambient, "B_Vector"))  # reflected
    total = b.vmath("ADD", out(ambient, "Result_Vector"), specular, x=x0 + 2250, y=y0 - 700)
    emission = b.node("ShaderNodeEmission", x0 + 2400, y0 - 700)
    b.link(total, inp(emission, "Color"))
    return emission.outputs[0], fresnel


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
    mode = get("fresnel_mode", "BLENDER")
    group_input(node, "Schlick").default_value = 1.0 if mode == "SCHLICK" else 0.0
    group_input(node, "Report").default_value = 1.0 if mode == "REPORT" else 0.0
    group_input(node, "Absorption Distance").default_value = get(
        "absorption_distance", defaults["Absorption Distance"]
    )
    depth = get("floor_depth", defaults["Depth"]) if get("add_floor", False) else defaults["Depth"]
    group_input(node, "Depth").default_value = depth
    group_input(node, "Foam Strength").default_value = 1.0 if get("foam_enabled", True) else 0.0


def _world_sky(world):
    """(Sky Texture node or None, flat colour, strength) of the world's Background: the Sky
    Texture feeding its colour, else its colour (the world's colour without a Background)."""
    tree = world.node_tree if world is not None else None
    output = tree.get_output_node("CYCLES") if tree is not None else None
    source = linked_source(inp(output, "Surface")) if output is not None else None
    if source is None or source.node.bl_idname != "ShaderNodeBackground":
        color = tuple(world.color) if world is not None else (0.0, 0.0, 0.0)
        return None, color, 1.0
    background = source.node
    strength = inp(background, "Strength").default_value
    feed = linked_source(inp(background, "Color"))
    if feed is not None and feed.node.bl_idname == "ShaderNodeTexSky":
        return feed.node, (0.0, 0.0, 0.0), strength
    return None, tuple(inp(background, "Color").default_value)[:3], strength


def _write(owner, attr, value):
    """Set owner.attr unless it already holds `value`: every write makes EEVEE recompile."""
    current = getattr(owner, attr)
    same = (
        all(math.isclose(a, b, abs_tol=1e-7) for a, b in zip(current, value, strict=True))
        if isinstance(value, tuple)
        else current == value
    )
    if not same:
        setattr(owner, attr, value)


def apply_lighting(mat, scene):
    """Copy the scene's sun lamp (direction, colour, strength) and world sky onto the water
    material `mat` and its group's Sky Texture nodes: what the report's shading reads. Oceans
    share the group, so its sky is the last scene's set up; renders refresh it (osl.apply).
    A material of an older version (a loaded file not yet rebuilt) has no such inputs: skipped."""
    if mat.get(_TAG) != _VERSION:
        return
    node = mat.node_tree.nodes[GROUP_NAME]
    lamp = sun.scene_sun_lamp(scene)
    if lamp is not None:
        _write(group_input(node, "Sun Direction"), "default_value", tuple(sun.lamp_direction(lamp)))
        _write(group_input(node, "Sun Color"), "default_value", (*lamp.data.color, 1.0))
    _write(group_input(node, "Sun Strength"), "default_value", lamp.data.energy if lamp else 0.0)
    sky, color, strength = _world_sky(scene.world)
    _write(group_input(node, "Sky Texture"), "default_value", 0.0 if sky is None else 1.0)
    _write(group_input(node, "Sky Color"), "default_value", (*color[:3], 1.0))
    _write(group_input(node, "Sky Strength"), "default_value", strength)
    if sky is None:
        return
    own = {p.identifier for p in bpy.types.ShaderNode.bl_rna.properties}
    settings = [p.identifier for p in sky.bl_rna.properties if p.identifier not in own]
    for name in SKY_NODES:
        target = node.node_tree.nodes[name]
        for attr in settings:
            if not sky.bl_rna.properties[attr].is_readonly:
                value = getattr(sky, attr)
                _write(
                    target, attr, value if isinstance(value, str | float | int) else tuple(value)
                )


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
