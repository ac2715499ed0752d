"""Baked playback with stock Blender: an ocean switched to "Baked" is driven by Blender-native
nodes only, so its .blend renders on a Blender without this add-on.

- The mesh rests flat (the add-on's handler skips baked oceans).
- A Geometry Nodes modifier ("Ocean Bake") reads the baked image sequences with GN's Image
  Texture node, whose Frame input (measured on 4.2.23 and 5.0.1: it selects the file's frame
  number of a SEQUENCE image; a missing file reads 0, no crash) is the scene frame (wrapped
  into the baked range for a loop); it displaces the grid and stores the normal (decoded from
  its octahedral coordinates) and the foam of the "normal" file as the `ocean_normal` /
  `ocean_foam` point attributes the water material already reads.
- The floor's caustic Image Texture shows the caustics sequence (auto refresh, frame offset).

Images sample the tile at (x/L + 1/2N) (REPEAT) for a tiled bake, the vertex grid at its pixel
centres (EXTEND) otherwise, with linear interpolation: the live updater's bilinear gather.
A textured model (FFT Cascades) plays its per-cascade images on the horizon mesh instead
(cascade_playback.py).
"""

import bpy
import numpy as np

from .. import bake_files, translate
from ..core import caustics
from . import bake, cascade_playback, exr_layout, floor, runtime, sequences, updater
from . import mesh as ocean_mesh
from .nodes import NodeBuilder, inp, out

MODIFIER = sequences.MODIFIER


def folder_of(obj):
    return obj.ocean_gerstner.bake_folder or bake.default_dir(obj)


def check(obj, scene, read_images=True):
    """The manifest of obj's bake if it is complete and matches the current settings, else
    BakeError naming the missing or unreadable file or saying the bake is stale. Without
    `read_images` (the panel's redraws) no image is opened."""
    folder = folder_of(obj)
    out_dir = bake.resolve_dir(folder)
    manifest = bake.read_manifest(out_dir)
    if manifest is None:
        raise bake.BakeError(
            f"no bake of {obj.name!r}: {str(out_dir / bake.MANIFEST)!r} is missing"
        )
    plan = bake.Plan(obj, scene, manifest.get("precision", "half"))
    if manifest["checksum"] != plan.checksum:
        raise bake.BakeError(
            f"the bake in {str(out_dir)!r} was made with other settings (checksum "
            f"{manifest['checksum'][:12]}, now {plan.checksum[:12]}): re-bake"
        )
    first, last = manifest["frames"]
    for field, index, resolution in bake_files.frame_entries(manifest):
        for frame in range(first, last + 1):
            path = out_dir / bake_files.field_file(field, frame, index)
            if not path.is_file():
                raise bake.BakeError(f"baked file {str(path)!r} is missing: re-bake")
        for frame in sorted({first, last}) if read_images else ():
            path = out_dir / bake_files.field_file(field, frame, index)
            _check_readable(path, field, resolution)
    return manifest


def _check_readable(path, field, want):
    try:
        why = exr_layout.problem(path)
    except OSError as exc:
        why = str(exc)
    if why is not None:  # before Blender reads it: 4.2's reader hangs on some cut files
        raise bake.BakeError(f"baked file {str(path)!r} is corrupt: {why}")
    image = bpy.data.images.load(str(path), check_existing=False)
    try:
        size = tuple(image.size)
        has_data = image.has_data or size != (0, 0)
    finally:
        bpy.data.images.remove(image)
    if field == "caustics":  # caustics are at most caustics.MAX_RESOLUTION wide
        want = min(want, caustics.MAX_RESOLUTION)
    if not has_data or size != (want, want):
        raise bake.BakeError(
            f"baked file {str(path)!r} is corrupt or of another bake: {size[0]}×{size[1]} "
            f"pixels, expected {want}×{want}"
        )


def stale_message(obj, scene):
    """Why obj's baked playback cannot be trusted (None when it can): for the panel."""
    try:
        check(obj, scene, read_images=False)
    except (bake.BakeError, ValueError) as exc:
        return str(exc)
    return None


def use_baked(obj, scene):
    """Switch `obj` to baked playback (BakeError, and nothing changed, when the bake is
    missing, incomplete, corrupt or stale)."""
    manifest = check(obj, scene)
    s = obj.ocean_gerstner
    if translate.model_of(s).textured:
        cascade_playback.use_baked(obj, scene, manifest)
        return
    n = manifest["parameters"]["vertices"]
    with runtime.suspended():
        images = {f: sequences.load(obj, f, manifest) for f in manifest["fields"]}
        _rest_mesh(obj.data, s.size, n)
        group = _node_group(obj, manifest, images)
        sequences.use_group(obj, group)
        if "caustics" in images and floor.find_floor(obj) is not None:
            _show_caustics(obj, images["caustics"], manifest)
        s.playback = "BAKED"
    runtime.clear()


def use_live(obj, scene):
    """Back to the add-on's live frame handler."""
    s = obj.ocean_gerstner
    with runtime.suspended():
        mod = obj.modifiers.get(MODIFIER)
        if mod is not None:
            group = mod.node_group
            obj.modifiers.remove(mod)
            if group is not None and group.users == 0:
                bpy.data.node_groups.remove(group)
        s.playback = "LIVE"
    runtime.clear()
    updater.update_object(obj, scene, force=True)


def _rest_mesh(mesh, size, n):
    ocean_mesh.ensure_grid(mesh, size, n)
    co = np.zeros((n * n, 3), dtype=np.float32)
    co[:, :2] = ocean_mesh.rest_xy(size, n)
    up = np.zeros_like(co)
    up[:, 2] = 1.0
    ocean_mesh.write(mesh, co, up, np.zeros(n * n, np.float32))


def _node_group(obj, manifest, images):
    group = sequences.new_group(obj)
    b = NodeBuilder(group)
    gin = b.node("NodeGroupInput", -1200, 0)
    gout = b.node("NodeGroupOutput", 900, 0)
    cascade = manifest["cascades"][0]
    res, period = cascade["resolution"], cascade["period"]
    ox, oy = cascade["origin"]
    # Pixel a holds the node resting at origin + a·period/res: sample its centre.
    scale = 1.0 / period
    uv = b.node("ShaderNodeVectorMath", -900, -200, operation="MULTIPLY_ADD")
    b.link(out(b.node("GeometryNodeInputPosition", -1100, -200), "Position"), inp(uv, "Vector"))
    inp(uv, "Vector_001").default_value = (scale, scale, 0.0)
    inp(uv, "Vector_002").default_value = (0.5 / res - ox * scale, 0.5 / res - oy * scale, 0.0)
    frame = sequences.frame_socket(b, manifest)
    extension = "REPEAT" if cascade["tiled"] else "EXTEND"

    def texture(field, y):
        return sequences.gn_texture(b, images[field], out(uv, "Vector"), frame, extension, -600, y)

    # The lookups read Position: attributes first, displacement last (after Set Position the
    # Position field would be the displaced one).
    geometry = gin.outputs[0]
    x = -200
    normal, foam = _normal_and_foam(b, texture("normal", -300), -450, -300)
    for name, value, kind in (
        (ocean_mesh.NORMAL_ATTR, normal, "FLOAT_VECTOR"),
        (ocean_mesh.FOAM_ATTR, foam, "FLOAT"),
    ):
        store = b.node("GeometryNodeStoreNamedAttribute", x, 0, domain="POINT", data_type=kind)
        inp(store, "Name").default_value = name
        b.link(geometry, inp(store, "Geometry"))
        b.link(value, inp(store, "Value"))
        geometry = out(store, "Geometry")
        x += 200
    setpos = b.node("GeometryNodeSetPosition", x, 0)
    b.link(geometry, inp(setpos, "Geometry"))
    b.link(texture("displacement", 0), inp(setpos, "Offset"))
    geometry = out(setpos, "Geometry")
    b.link(geometry, gout.inputs[0])
    return group


def _normal_and_foam(b, color, x, y):
    """The unit normal and the foam of a "normal" file's pixel (`color`: u, v, foam), decoding
    bake_frames.normal_file: n = (u, v, z) with z = 1 − |u| − |v|; where z < 0 (the folded
    corners) u and v move towards the axes by −z each; then normalised (which also lengthens the
    bilinear blends of neighbouring pixels)."""
    sep = b.node("ShaderNodeSeparateXYZ", x - 900, y)
    b.link(color, inp(sep, "Vector"))
    u, v = out(sep, "X"), out(sep, "Y")
    z = b.math("SUBTRACT", 1.0, b.math("ADD", b.math("ABSOLUTE", u), b.math("ABSOLUTE", v)))
    fold = b.math("MINIMUM", z, 0.0, x - 600, y - 150)  # −(how far past the diamond)
    xyz = b.node("ShaderNodeCombineXYZ", x - 300, y)
    for component, target in ((u, "X"), (v, "Y")):
        shift = b.node("ShaderNodeMath", x - 450, y, operation="MULTIPLY_ADD")
        for identifier, value in zip(
            ("Value", "Value_001", "Value_002"),
            (b.math("SIGN", component), fold, component),
            strict=True,
        ):
            b.link(value, inp(shift, identifier))
        b.link(out(shift, "Value"), inp(xyz, target))
    b.link(z, inp(xyz, "Z"))
    return b.vmath("NORMALIZE", out(xyz, "Vector"), x=x - 150, y=y), out(sep, "Z")


def _show_caustics(obj, image, manifest):
    mat = floor.find_floor(obj).data.materials[0]
    node = mat.node_tree.nodes.get("Caustics") if mat and mat.node_tree else None
    if node is not None:
        sequences.play(node, image, manifest)
