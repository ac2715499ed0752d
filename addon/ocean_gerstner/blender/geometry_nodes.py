"""The Geometry Nodes modifier that displaces the horizon mesh from the cascades' images.

Per cascade c: offset_c = T_c(x) for the unblended largest cascade, else
mask·(cos Φ·T_c(x) + sin Φ·T_c(x + o_c)) (docs/cascades.md: two fetches of one image), with
T_c the RGB (λDx, λDy, h) of image A at uv = x/L_c + ½ texel (node [i, j] of a core grid rests at
(i, j)·L/N, Blender's pixel centres at (i + ½)/N). x is the rest position Python stores in
`ocean_rest`; cos Φ, sin Φ and the skipping mask are the per-vertex attribute `og_blend_c`.
Each cascade is its own Set Position whose selection is mask > 0: where a cascade is skipped its
image is not even read (a selection limits the field evaluation), which is the saving.
"""

import bpy

from .cascade_textures import BLEND_ATTR, REST_ATTR, image_name
from .nodes import NodeBuilder, group_input, group_output, inp, out

MODIFIER = "Ocean Cascades"


def _named_vector(b, name, x, y):
    n = b.node("GeometryNodeInputNamedAttribute", x, y, data_type="FLOAT_VECTOR")
    inp(n, "Name").default_value = name
    return out(n, "Attribute")


def _lookup(b, image, rest, size, resolution, shift, x, y):
    """Image A's colour at uv = (rest + shift)/size + ½ texel."""
    half = 0.5 / resolution
    uv = b.node("ShaderNodeVectorMath", x, y, operation="MULTIPLY_ADD")
    b.link(rest, inp(uv, "Vector"))
    inp(uv, "Vector_001").default_value = (1.0 / size, 1.0 / size, 0.0)
    sx, sy = shift
    inp(uv, "Vector_002").default_value = (sx / size + half, sy / size + half, 0.0)
    tex = b.node("GeometryNodeImageTexture", x + 200, y, interpolation="Linear", extension="REPEAT")
    inp(tex, "Image").default_value = image
    b.link(out(uv, "Vector"), inp(tex, "Vector"))
    return out(tex, "Color")


def _scaled(b, vector, factor, x, y):
    n = b.node("ShaderNodeVectorMath", x, y, operation="SCALE")
    b.link(vector, inp(n, "Vector"))
    b.link(factor, inp(n, "Scale"))
    return out(n, "Vector")


def build_group(obj, ocean):
    """The displacement node group of `obj`'s cascades (rebuilt in place when it exists)."""
    name = f"{obj.name} Cascade Displacement"
    group = bpy.data.node_groups.get(name)
    if group is None or group.bl_idname != "GeometryNodeTree":
        group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    group.nodes.clear()
    group.interface.clear()
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    b = NodeBuilder(group)
    gin = b.node("NodeGroupInput", -1200, 0)
    gout = b.node("NodeGroupOutput", 1400, 0)
    rest = _named_vector(b, REST_ATTR, -1200, -300)
    geometry = group_input(gin, "Geometry")
    for c in range(ocean.count):
        y = -400 * c
        size, n = ocean.sizes[c], ocean.resolutions[c]
        image = bpy.data.images[image_name(obj, c, "A")]
        first = _lookup(b, image, rest, size, n, (0.0, 0.0), -900, y)
        setter = b.node("GeometryNodeSetPosition", 900, y)
        blend = ocean.blend_parameters(c)
        if blend is None:
            b.link(first, inp(setter, "Offset"))
        else:
            second = _lookup(b, image, rest, size, n, tuple(blend["shift"]), -900, y - 180)
            weights = b.node("ShaderNodeSeparateXYZ", -500, y - 100)
            b.link(_named_vector(b, BLEND_ATTR.format(c), -700, y - 100), inp(weights, "Vector"))
            mask = out(weights, "Z")
            cw = b.math("MULTIPLY", out(weights, "X"), mask, -300, y)
            sw = b.math("MULTIPLY", out(weights, "Y"), mask, -300, y - 150)
            total = b.node("ShaderNodeVectorMath", 300, y, operation="ADD")
            b.link(_scaled(b, first, cw, 0, y), total.inputs[0])
            b.link(_scaled(b, second, sw, 0, y - 150), total.inputs[1])
            b.link(out(total, "Vector"), inp(setter, "Offset"))
            b.link(b.math("GREATER_THAN", mask, 0.0, 300, y - 200), inp(setter, "Selection"))
        b.link(geometry, inp(setter, "Geometry"))
        geometry = out(setter, "Geometry")
    b.link(geometry, group_output(gout, "Geometry"))
    return group


def ensure_modifier(obj, group):
    md = obj.modifiers.get(MODIFIER)
    if md is None or md.type != "NODES":
        md = obj.modifiers.new(MODIFIER, "NODES")
    if md.node_group is not group:
        md.node_group = group
    return md


def remove_modifier(obj):
    md = obj.modifiers.get(MODIFIER)
    if md is not None:
        group = md.node_group
        obj.modifiers.remove(md)
        if group is not None and group.users == 0:
            bpy.data.node_groups.remove(group)
