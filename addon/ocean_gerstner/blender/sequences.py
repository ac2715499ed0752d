"""Baked EXR sequences as stock Blender plays them: loaded as SEQUENCE images by the bake's
relative folder, shown at the scene frame (wrapped into the baked range for a loop) by GN's
Image Texture (its Frame input) or by a shader Image Texture (its image user)."""

import bpy

from .. import bake_files
from .nodes import inp, out

MODIFIER = "Ocean Bake"  # the Geometry Nodes modifier that plays a bake


def new_group(obj):
    """A fresh "<object> Ocean Bake" Geometry Nodes group with a Geometry input and output
    (replacing an older one)."""
    name = f"{obj.name} {MODIFIER}"
    group = bpy.data.node_groups.get(name)
    if group is not None:
        bpy.data.node_groups.remove(group)
    group = bpy.data.node_groups.new(name, "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    return group


def use_group(obj, group):
    """obj's bake modifier (made if missing) runs `group`."""
    mod = obj.modifiers.get(MODIFIER) or obj.modifiers.new(MODIFIER, "NODES")
    mod.node_group = group


def image_name(obj, field, cascade=0):
    return f"{obj.name} Baked {field}" + (f" c{cascade}" if cascade else "")


def load(obj, field, manifest, cascade=0):
    """The image sequence of one baked field of one cascade (replacing an older one)."""
    name = image_name(obj, field, cascade)
    old = bpy.data.images.get(name)
    if old is not None:
        bpy.data.images.remove(old)
    first = manifest["frames"][0]
    path = f"{manifest['folder']}/{bake_files.field_file(field, first, cascade)}"
    image = bpy.data.images.load(bpy.path.abspath(path), check_existing=False)
    image.name = name
    image.filepath = path  # stays relative to the .blend
    image.source = "SEQUENCE"
    image.colorspace_settings.name = "Non-Color"
    image.alpha_mode = "CHANNEL_PACKED"  # alpha is data (a cascade's ∂Dx/∂y), never divided by
    return image


def frame_socket(b, manifest, x=-1100, y=-400):
    """The scene frame, wrapped into the baked loop when the bake holds one, as a GN socket."""
    frame = out(b.node("GeometryNodeInputSceneTime", x, y), "Frame")
    first, last = manifest["frames"]
    loop = manifest.get("loop_frames") or 0
    if loop and last - first + 1 >= loop:  # play the baked loop again and again
        wrapped = b.math("FLOORED_MODULO", b.math("SUBTRACT", frame, float(first)), float(loop))
        frame = b.math("ADD", wrapped, float(first))
    return frame


def gn_texture(b, image, vector, frame, extension, x, y):
    """GN Image Texture of `image` at `vector` (a socket) and `frame`: its colour socket."""
    tex = b.node("GeometryNodeImageTexture", x, y, interpolation="Linear")
    tex.extension = extension
    inp(tex, "Image").default_value = image
    b.link(vector, inp(tex, "Vector"))
    b.link(frame, inp(tex, "Frame"))
    return out(tex, "Color")


def play(node, image, manifest):
    """A shader Image Texture `node` shows `image` at the scene frame."""
    first, last = manifest["frames"]
    node.image = image
    user = node.image_user
    user.frame_start = first
    user.frame_offset = first - 1
    user.frame_duration = manifest.get("loop_frames") or (last - first + 1)
    user.use_cyclic = bool(manifest.get("loop_frames"))
    user.use_auto_refresh = True
