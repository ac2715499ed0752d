"""A sea floor under the ocean whose material shows the animated caustic image.

Sunlight reaches the floor directly (the water material lets shadow rays through in Cycles,
and the ocean casts no shadow in EEVEE); the caustic image, whose mean is the transmitted
fraction 1 - F, modulates the floor's albedo with the focusing the real refraction would do.
The floor is a child of its ocean, tagged with FLOOR_TAG; the updater refreshes its image per
frame from the fields it already evaluated for the surface.
"""

import bpy
import numpy as np
from mathutils import Vector

from ..core import caustics
from .nodes import NodeBuilder, inp, out
from .textures import write_image

FLOOR_TAG = "ocean_gerstner_floor"
# Cycles 4.2 keeps a shadow ray inside the volume of an object whose shadow visibility is off,
# so the water's volume absorbs all sunlight and the floor renders black (4.5 and 5.0 do not):
# there the water keeps casting shadows, and EEVEE 4.2 shades the floor a little (measured:
# lagoon sea RGB 0.52 against 0.60).
SHADOWLESS_WATER_OK = bpy.app.version >= (4, 5, 0)
FLOOR_COLOR = (0.55, 0.47, 0.33, 1.0)  # wet sand


def find_floor(ocean_obj):
    return next((c for c in ocean_obj.children if c.get(FLOOR_TAG)), None)


def caustic_image_name(ocean_obj):
    return f"{ocean_obj.name} Caustics"


def _floor_material(name, image):
    """Diffuse sand times the caustic image looked up at ((x, y) - Offset) * Scale in the ocean
    object's coordinates (the floor is its child, so these are the floor's too)."""
    mat = bpy.data.materials.get(name) or bpy.data.materials.new(name)
    if mat.node_tree is None:
        mat.use_nodes = True
    tree = mat.node_tree
    tree.nodes.clear()
    b = NodeBuilder(tree)
    coords = b.node("ShaderNodeTexCoord", -1100, 0)
    offset = b.node("ShaderNodeVectorMath", -900, 0, operation="SUBTRACT", name="Offset")
    b.link(out(coords, "Object"), offset.inputs[0])
    scale = b.node("ShaderNodeVectorMath", -700, 0, operation="SCALE", name="Scale")
    b.link(out(offset, "Vector"), scale.inputs[0])
    tex = b.node(
        "ShaderNodeTexImage",
        -500,
        0,
        image=image,
        extension="REPEAT",
        interpolation="Cubic",
        name="Caustics",
    )
    b.link(out(scale, "Vector"), inp(tex, "Vector"))
    albedo = b.node("ShaderNodeMix", -250, 0, data_type="RGBA", blend_type="MULTIPLY")
    inp(albedo, "Factor_Float").default_value = 1.0
    inp(albedo, "A_Color").default_value = FLOOR_COLOR
    b.link(out(tex, "Color"), inp(albedo, "B_Color"))
    bsdf = b.node("ShaderNodeBsdfDiffuse", 0, 0)
    b.link(out(albedo, "Result_Color"), inp(bsdf, "Color"))
    output = b.node("ShaderNodeOutputMaterial", 250, 0)
    b.link(bsdf.outputs[0], inp(output, "Surface"))
    return mat


def _flat_image(ocean_obj):
    """Until caustics are computed (or with them off): a flat sea's uniform transmission 1 - F
    under an overhead sun."""
    value = 1.0 - caustics.fresnel_dielectric(1.0)
    return write_image(caustic_image_name(ocean_obj), np.full((8, 8), value))


def _show(floor, image, offset_xy=None, period=None):
    """Point the floor material's caustic lookup at `image` (and set its mapping if given).
    A floor whose material the user replaced is left alone."""
    mat = floor.data.materials[0] if floor.data.materials else None
    if mat is None or mat.node_tree is None or "Caustics" not in mat.node_tree.nodes:
        return
    nodes = mat.node_tree.nodes
    nodes["Caustics"].image = image
    if period is not None:
        nodes["Offset"].inputs[1].default_value = (offset_xy[0], offset_xy[1], 0.0)
        inp(nodes["Scale"], "Scale").default_value = 1.0 / period


def ensure_floor(ocean_obj, collection):
    """Make the ocean's floor match its settings: created when `add_floor` is on (covering the
    plane, `floor_depth` below it), hidden when off (never deleted: the user may have edited
    it). Returns the floor or None. Calling it again reuses the same objects."""
    s = ocean_obj.ocean_gerstner
    floor = find_floor(ocean_obj)
    if floor is None and not s.add_floor:
        return None
    if floor is None:
        image = _flat_image(ocean_obj)
        mesh = bpy.data.meshes.new(f"{ocean_obj.name} Floor")
        floor = bpy.data.objects.new(f"{ocean_obj.name} Floor", mesh)
        floor[FLOOR_TAG] = True
        collection.objects.link(floor)
        floor.parent = ocean_obj
        mesh.materials.append(_floor_material(f"{ocean_obj.name} Floor", image))
    half = 0.5 * s.size
    mesh = floor.data
    if len(mesh.vertices) != 4 or abs(mesh.vertices[1].co.x - half) > 1e-6 * max(half, 1.0):
        mesh.clear_geometry()
        mesh.from_pydata(
            [(-half, -half, 0), (half, -half, 0), (half, half, 0), (-half, half, 0)],
            [],
            [(0, 1, 2, 3)],
        )
    if not s.caustics_enabled:
        _show(floor, _flat_image(ocean_obj))
    floor.location = (0.0, 0.0, -s.floor_depth)
    floor.hide_render = floor.hide_viewport = not s.add_floor
    # EEVEE would shadow the floor with the water plane: the caustic image carries that light.
    ocean_obj.visible_shadow = not (s.add_floor and SHADOWLESS_WATER_OK)
    return floor


def caustics_wanted(ocean_obj, rendering):
    """True when a visible floor of this ocean shows caustics (only then are they computed)."""
    s = ocean_obj.ocean_gerstner
    floor = find_floor(ocean_obj) if s.add_floor else None
    if floor is None:
        return False
    return s.caustics_enabled and not (floor.hide_render if rendering else floor.hide_viewport)


def update_caustics(ocean_obj, sun, result, grid_n):
    """Write the floor's caustic image from this frame's fields, lit by `sun` (world-space unit
    vector towards it, see sun.scene_sun)."""
    image, offset, period = caustic_field(ocean_obj, sun, result, grid_n)
    _show(find_floor(ocean_obj), write_image(caustic_image_name(ocean_obj), image), offset, period)


def local_sun(ocean_obj, sun):
    """The world-space unit vector `sun` in the ocean's object space (unit length)."""
    v = np.array(ocean_obj.matrix_world.inverted().to_3x3() @ Vector(sun))
    return v / np.linalg.norm(v)


def caustic_field(ocean_obj, sun, result, grid_n):
    """core.caustics.frame_field for `ocean_obj` lit by the world-space `sun`."""
    s = ocean_obj.ocean_gerstner
    return caustics.frame_field(
        result, grid_n, s.tile_size, s.size, s.floor_depth, local_sun(ocean_obj, sun)
    )
