"""Baked playback of a textured model (FFT Cascades) with stock nodes only.

The horizon mesh is frozen as a live render at the moment of switching draws it: centred under
the scene camera (not the viewport's eye), at the render's detail. Without the add-on it cannot
re-centre: a camera that travels far needs the live add-on or a re-bake. Its positions go back
to the rest positions (`ocean_rest`), and a Geometry Nodes modifier displaces it from the
baked `displacement_c<k>` sequences exactly as the live ImageDisplacement does: per cascade
offset_c = T_c(x) for the unblended largest cascade, else mask·(cos Φ·T_c(x) + sin Φ·T_c(x + o_c))
with T_c image A's RGB at uv = (x + shift)/L_c + ½ texel (REPEAT, linear) and cos Φ, sin Φ, mask
the per-vertex `og_blend_c`. Each cascade is its own Set Position selected where mask > 0, so a
skipped cascade's image is not read. The water material's "Cascade Surface" group reads the
baked A and B sequences, and the detail sequence, instead of the live images (image user at the
scene frame).
"""

import numpy as np

from .. import bake_files, translate
from . import cascade_textures, runtime, sequences, updater
from .cascade_bake import DETAIL, FIELDS
from .mesh import REST_ATTR
from .nodes import NodeBuilder, group_input, group_output, inp, out

_LIVE = dict(zip(FIELDS, ("A", "B"), strict=True))  # baked field -> live image of the cascade


def use_baked(obj, scene, manifest):
    """Freeze obj's horizon mesh at rest and play `manifest`'s bake on it (BakeError-free: the
    bake was checked by playback.check)."""
    _render_mesh(obj, scene)
    s = obj.ocean_gerstner
    with runtime.suspended():
        nodes = _material_nodes(obj, manifest)  # before the sequences replace the images they name
        images = {
            (field, c): sequences.load(obj, field, manifest, c)
            for field, c, _ in bake_files.frame_entries(manifest)
        }
        _rest_positions(obj.data)
        group = _node_group(obj, manifest, images)
        sequences.use_group(obj, group)
        for node, key in nodes:
            sequences.play(node, images[key], manifest)
        s.playback = "BAKED"
    runtime.clear()


def _render_mesh(obj, scene):
    """Build obj's horizon mesh, attributes and live shading for the current settings as a
    render would (re-bakes too: the blend attributes depend on the settings)."""
    s, was = obj.ocean_gerstner, obj.ocean_gerstner.playback
    s.playback = "LIVE"  # the handler skips baked oceans
    runtime.clear()  # a fresh horizon state: every part rebuilt
    rendering, runtime.flags.rendering = runtime.flags.rendering, True
    try:
        updater.update_object(obj, scene, force=True, raise_errors=True)
    except Exception:
        s.playback = was
        raise
    finally:
        runtime.flags.rendering = rendering


def _rest_positions(mesh):
    co = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.attributes[REST_ATTR].data.foreach_get("vector", co)
    mesh.attributes["position"].data.foreach_set("vector", co)
    mesh.update()


def _named_vector(b, name, x, y):
    n = b.node("GeometryNodeInputNamedAttribute", x, y, data_type="FLOAT_VECTOR")
    inp(n, "Name").default_value = name
    return out(n, "Attribute")


def _lookup(b, image, rest, cascade, shift, frame, x, y):
    """Image A's colour at uv = (rest + shift)/L + ½ texel at the scene frame."""
    size, half = cascade["period"], 0.5 / cascade["resolution"]
    uv = b.node("ShaderNodeVectorMath", x, y, operation="MULTIPLY_ADD")
    b.link(rest, inp(uv, "Vector"))
    inp(uv, "Vector_001").default_value = (1.0 / size, 1.0 / size, 0.0)
    sx, sy = shift
    inp(uv, "Vector_002").default_value = (sx / size + half, sy / size + half, 0.0)
    return sequences.gn_texture(b, image, out(uv, "Vector"), frame, "REPEAT", x + 200, y)


def _node_group(obj, manifest, images):
    group = sequences.new_group(obj)
    b = NodeBuilder(group)
    gin = b.node("NodeGroupInput", -1200, 0)
    gout = b.node("NodeGroupOutput", 1400, 0)
    rest = _named_vector(b, REST_ATTR, -1200, -300)
    frame = sequences.frame_socket(b, manifest, -1200, -500)
    ocean = _ocean(obj)
    geometry = group_input(gin, "Geometry")
    for cascade in manifest["cascades"]:
        c, y = cascade["index"], -400 * cascade["index"]
        image = images[("displacement", c)]
        first = _lookup(b, image, rest, cascade, (0.0, 0.0), frame, -900, y)
        setter = b.node("GeometryNodeSetPosition", 900, y)
        blend = ocean.blend_parameters(c)
        if blend is None:
            b.link(first, inp(setter, "Offset"))
        else:
            second = _lookup(b, image, rest, cascade, tuple(blend["shift"]), frame, -900, y - 180)
            weights = b.node("ShaderNodeSeparateXYZ", -500, y - 100)
            blend_attr = _named_vector(b, cascade_textures.BLEND_ATTR.format(c), -700, y - 100)
            b.link(blend_attr, inp(weights, "Vector"))
            mask = out(weights, "Z")
            cw = b.math("MULTIPLY", out(weights, "X"), mask, -300, y)
            sw = b.math("MULTIPLY", out(weights, "Y"), mask, -300, y - 150)
            total = b.vmath(
                "ADD", b.vmath("SCALE", first, scale=cw), b.vmath("SCALE", second, scale=sw)
            )
            b.link(total, inp(setter, "Offset"))
            b.link(b.math("GREATER_THAN", mask, 0.0, 300, y - 200), inp(setter, "Selection"))
        b.link(geometry, inp(setter, "Geometry"))
        geometry = out(setter, "Geometry")
    b.link(geometry, group_output(gout, "Geometry"))
    return group


def _ocean(obj):
    """The live engine's CascadeOcean (its blend parameters are constants of the settings)."""
    s = obj.ocean_gerstner
    detail = translate.engine_detail(s, render=True)
    return runtime.of(obj.data).engine(translate.model_of(s), detail, s.steepness)[1].ocean


def _material_nodes(obj, manifest):
    """[(Image Texture node, (field, cascade))] of the Cascade Surface group: the nodes that
    show a live cascade image, or (a re-bake) a baked sequence."""
    if not cascade_textures.attached(obj):
        raise ValueError(f"{obj.name!r}: its material has no {cascade_textures.NODE!r} node")
    group = obj.active_material.node_tree.nodes[cascade_textures.NODE].node_tree
    keys = {}
    for field, c, _ in bake_files.frame_entries(manifest):
        live = (
            cascade_textures.detail_image_name(obj)
            if field == DETAIL
            else cascade_textures.image_name(obj, c, _LIVE[field])
        )
        keys[live] = keys[sequences.image_name(obj, field, c)] = (field, c)
    return [
        (node, keys[node.image.name])
        for node in group.nodes
        if node.bl_idname == "ShaderNodeTexImage" and node.image is not None
    ]
