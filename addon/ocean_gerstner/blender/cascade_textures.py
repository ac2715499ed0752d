"""The cascades' per-frame float images and the shader that reads them per pixel.

Images, per cascade c (core.cascade_images, docs/cascades.md): A = (λDx, λDy, h, λ∂Dx/∂y),
B = (∂h/∂x, ∂h/∂y, λ∂Dx/∂x, λ∂Dy/∂y), float RGBA, Non-Color, REPEAT, written with one
foreach_set each per frame.

The shader ("<object> Cascade Surface" group, in the water material) sums every cascade's fields
at the pixel's rest position with the blend (and its ∂Φ terms) and assembles the normal and the
Jacobian as core.cascades.assemble does: close-up detail needs no dense vertices. The detail
image's levels (core.detail) add their slopes to ∂h/∂x, ∂h/∂y there: they shade only. A cascade or
detail level is faded out where the pixel footprint outgrows its longest wave (mask
log2(D_c/d') over d' = view distance / |incoming · normal|, the pixel twin of
core.horizon.cascade_masks), and the GGX roughness carries the slope variance the shown
cascades miss: mss_r = target − Σ_c mask_c·mss_c (core.slopes), so shown + roughness is the
Elfouhaily/Cox–Munk total at every distance. Isotropic: α² = mss_r, Blender's r = α^½.

Why d' and not the distance: a grazing view stretches the pixel's footprint on the water by
1/sin(elevation) along the view, so the pixel spans that many more waves (and EEVEE's mipmaps
average them away that much sooner). And where the waves' slopes are not small against the
elevation, explicit normals shade wrongly: they have no masking, which a GGX lobe of the same
mss has (Smith). Faded by the distance alone, the calm lake's detail (slopes of 3°) went on as
normal maps out to 240 m from a camera 2 m up, at elevations of 0.5–1°, and handed over to the
roughness there with a visible band parallel to the horizon; with d' it hands over 15–22 m out,
at 5–8° (at 960 pixels across).
"""

import math

import bpy
import numpy as np

from ..core import foam, slopes
from . import material, textures
from .mesh import REST_ATTR
from .nodes import NodeBuilder, group_input, group_output, inp, out

BLEND_ATTR = "og_blend_{}"  # FLOAT_VECTOR per vertex: (cos Φ_c, sin Φ_c, geometry mask_c)
GRAD_ATTR = "og_grad_{}"  # FLOAT_VECTOR per vertex: (∂Φ_c/∂x, ∂Φ_c/∂y, 0)
NODE = "Cascade Surface"


def image_name(obj, cascade, which):
    return f"{obj.name} Cascade {cascade} {which}"


def detail_image_name(obj):
    return f"{obj.name} Cascade Detail"


def _write_rgba(name, pixels):
    """Float image `name` from an (N, N, 4) float32 buffer in Blender's pixel order."""
    image = textures.float_image(name, pixels.shape[0], alpha=True)
    image.pixels.foreach_set(pixels.reshape(-1))
    image.update()
    return image


def write_images(obj, images, detail):
    """Both images of every cascade and the detail image, from core.cascade_images.ImageFrames'
    buffers and its `detail`."""
    for c, (a, b) in enumerate(images):
        _write_rgba(image_name(obj, c, "A"), a)
        _write_rgba(image_name(obj, c, "B"), b)
    _write_rgba(detail_image_name(obj), detail)


def _footprint_per_metre(camera, width):
    """A pixel's side per metre of view distance, for the camera's field of view (else Blender's
    default 50 mm lens) and `width` pixels."""
    fov = slopes.DEFAULT_FOV
    if camera is not None and camera.type == "CAMERA":
        fov = camera.data.angle
    return 2.0 * math.tan(fov / 2.0) / width


def pixel_mask_distances(ocean, camera=None, width=1920):
    """D_c (m) per cascade: cascade c ≥ 1 shows fully below D_c/2 and fades out at D_c, where a
    pixel (of the camera's field of view, else Blender's default 50 mm lens, and `width` pixels)
    seen face-on spans half its longest wave. None for the largest (always shown). Then the
    same for each detail level."""
    per_metre = _footprint_per_metre(camera, width)
    lows = [k_min for k_min, _ in ocean.bands[1:]] + [lv.band[0] for lv in ocean.detail.levels]
    return [None] + [math.pi / (k_min * per_metre) for k_min in lows]


def cascade_mss(ocean):
    """(target mss, [mss of each cascade's band, then of each detail level's]) from
    core.slopes.slope_budget: what the cascades up to c (then the detail up to level i) show
    when nothing is filtered, differenced."""
    shown, target = [], None
    tops = [None] * ocean.count + [lv.band[1] for lv in ocean.detail.levels]
    for c, top in enumerate(tops):
        bands = ocean.bands[: c + 1]
        budget = slopes.slope_budget(ocean.params, bands, 1e-6, detail_top=top)
        shown.append(budget["geometry"][0] + budget["normal_map"][0])
        target = budget["target"][0]
    return target, [shown[0]] + [b - a for a, b in zip(shown, shown[1:], strict=False)]


def roughness_at(ocean, distance, mask_distances):
    """Blender roughness the material gives at view distance `distance` (m) seen face-on (a
    grazing view fades the textures sooner: module docstring): the same formula as its nodes,
    for tests and the panel."""
    target, parts = cascade_mss(ocean)
    shown = parts[0]
    for d_c, mss in zip(mask_distances[1:], parts[1:], strict=True):
        shown += mss * float(np.clip(math.log2(d_c / distance), 0.0, 1.0))
    return max(target - shown, 0.0) ** 0.25, shown, target


class _Vec4:
    """An RGBA texture sample as (vector, alpha) sockets."""

    def __init__(self, color, alpha):
        self.rgb, self.a = color, alpha


def _build_surface(group, obj, ocean, mask_distances, threshold):
    group.nodes.clear()
    group.interface.clear()
    for name, kind in (("Normal", "NodeSocketVector"), ("Foam", "NodeSocketFloat")):
        group.interface.new_socket(name, in_out="OUTPUT", socket_type=kind)
    group.interface.new_socket("Roughness", in_out="OUTPUT", socket_type="NodeSocketFloat")
    b = NodeBuilder(group)
    gout = b.node("NodeGroupOutput", 2400, 0)

    def attr(name, x, y):
        return out(b.node("ShaderNodeAttribute", x, y, attribute_name=name), "Vector")

    def vmath(op, a, c, x, y):
        n = b.node("ShaderNodeVectorMath", x, y, operation=op)
        b.link(a, inp(n, "Vector"))
        if op == "SCALE":
            b.link(c, inp(n, "Scale"))
        else:
            b.link(c, inp(n, "Vector_001"))
        return out(n, "Vector")

    def xyz(v, x, y):
        n = b.node("ShaderNodeSeparateXYZ", x, y)
        b.link(v, inp(n, "Vector"))
        return out(n, "X"), out(n, "Y"), out(n, "Z")

    rest = attr(REST_ATTR, -2000, 0)
    distance = out(b.node("ShaderNodeCameraData", -2000, 400), "View Distance")
    geometry = b.node("ShaderNodeNewGeometry", -2200, 600)
    facing = b.vmath("DOT_PRODUCT", out(geometry, "Incoming"), out(geometry, "Normal"), -2000, 600)
    sine = b.math("MAXIMUM", b.math("ABSOLUTE", facing, None, -1900, 600), 1e-3, -1900, 500)
    stretched = b.math("DIVIDE", distance, sine, -1800, 500)  # d' (module docstring)
    log_d = b.math("LOGARITHM", stretched, 2.0, -1800, 400)
    target, parts = cascade_mss(ocean)

    def sample_image(name, size, n, x, y, shift=(0.0, 0.0)):
        """Image `name` of a size-metre tile of n² texels at rest + shift."""
        uv = b.node("ShaderNodeVectorMath", x, y, operation="MULTIPLY_ADD")
        b.link(rest, inp(uv, "Vector"))
        inp(uv, "Vector_001").default_value = (1.0 / size, 1.0 / size, 0.0)
        half = 0.5 / n
        inp(uv, "Vector_002").default_value = (shift[0] / size + half, shift[1] / size + half, 0)
        tex = b.node("ShaderNodeTexImage", x + 180, y, interpolation="Linear", extension="REPEAT")
        tex.image = bpy.data.images[name]
        b.link(out(uv, "Vector"), inp(tex, "Vector"))
        return _Vec4(out(tex, "Color"), out(tex, "Alpha"))

    def sample(c, which, shift, x, y):
        name = image_name(obj, c, which)
        return sample_image(name, ocean.sizes[c], ocean.resolutions[c], x, y, shift)

    def fade(distance_c, x, y):
        """clamp(log2(D_c/d), 0, 1): 1 below D_c/2, 0 past D_c."""
        return b.math(
            "MINIMUM",
            b.math("MAXIMUM", b.math("SUBTRACT", math.log2(distance_c), log_d), 0.0),
            1.0,
            x,
            y,
        )

    # Summed fields: (h_x, h_y, Dx_x) as one vector, Dy_y, Dx_y, Dy_x as floats.
    sums = {"v": None, "dy_y": None, "dx_y": None, "dy_x": None}
    shown = parts[0]  # a socket or number: the mss the visible cascades carry

    def add(key, value, x, y):
        if sums[key] is None:
            sums[key] = value
        elif key == "v":
            sums[key] = vmath("ADD", sums[key], value, x, y)
        else:
            sums[key] = b.math("ADD", sums[key], value, x, y)

    for c in range(ocean.count):
        x, y = -1600, -900 * c
        blend = ocean.blend_parameters(c)
        a1, b1 = sample(c, "A", (0.0, 0.0), x, y), sample(c, "B", (0.0, 0.0), x, y - 250)
        if blend is None:
            add("v", b1.rgb, x + 700, y)
            add("dy_y", b1.a, x + 700, y - 100)
            add("dx_y", a1.a, x + 700, y - 200)
            add("dy_x", a1.a, x + 700, y - 300)
            continue
        mask = fade(mask_distances[c], x + 400, y + 200)
        shown = b.math("ADD", shown, b.math("MULTIPLY", mask, parts[c]), x + 600, y + 200)
        shift = tuple(blend["shift"])
        a2, b2 = sample(c, "A", shift, x, y - 500), sample(c, "B", shift, x, y - 750)
        cw0, sw0, _ = xyz(attr(BLEND_ATTR.format(c), x, y - 1000), x + 200, y - 1000)
        gx0, gy0, _ = xyz(attr(GRAD_ATTR.format(c), x, y - 1150), x + 200, y - 1150)
        cw, sw = (
            b.math("MULTIPLY", cw0, mask, x + 400, y),
            b.math("MULTIPLY", sw0, mask, x + 400, y - 100),
        )
        gx, gy = (
            b.math("MULTIPLY", gx0, mask, x + 400, y - 200),
            b.math("MULTIPLY", gy0, mask, x + 400, y - 300),
        )

        def mix(p, q, xx, yy, cw=cw, sw=sw):  # cos Φ·p + sin Φ·q of two floats
            return b.math(
                "ADD",
                b.math("MULTIPLY", cw, p, xx, yy),
                b.math("MULTIPLY", sw, q, xx, yy - 60),
                xx + 150,
                yy,
            )

        v = vmath(
            "ADD",
            vmath("SCALE", b1.rgb, cw, x + 600, y),
            vmath("SCALE", b2.rgb, sw, x + 600, y - 80),
            x + 750,
            y,
        )
        # The blend's own slope: ∇Φ·(cos Φ·T(x + o) − sin Φ·T(x)), unmasked weights (the mask
        # already sits in ∇Φ here).
        turn = vmath(
            "SUBTRACT",
            vmath("SCALE", a2.rgb, cw0, x + 600, y - 300),
            vmath("SCALE", a1.rgb, sw0, x + 600, y - 380),
            x + 750,
            y - 300,
        )
        t_dx, t_dy, t_h = xyz(turn, x + 900, y - 300)
        extra = b.node("ShaderNodeCombineXYZ", x + 1100, y - 100)
        b.link(b.math("MULTIPLY", gx, t_h, x + 1000, y - 100), inp(extra, "X"))
        b.link(b.math("MULTIPLY", gy, t_h, x + 1000, y - 160), inp(extra, "Y"))
        b.link(b.math("MULTIPLY", gx, t_dx, x + 1000, y - 220), inp(extra, "Z"))
        add("v", vmath("ADD", v, out(extra, "Vector"), x + 1250, y), x + 1400, y)
        base_xy = mix(a1.a, a2.a, x + 600, y - 500)
        add(
            "dy_y",
            b.math(
                "ADD",
                mix(b1.a, b2.a, x + 600, y - 600),
                b.math("MULTIPLY", gy, t_dy, x + 1000, y - 600),
            ),
            x + 1400,
            y - 600,
        )
        add(
            "dx_y",
            b.math("ADD", base_xy, b.math("MULTIPLY", gy, t_dx, x + 1000, y - 700)),
            x + 1400,
            y - 700,
        )
        add(
            "dy_x",
            b.math("ADD", base_xy, b.math("MULTIPLY", gx, t_dy, x + 1000, y - 800)),
            x + 1400,
            y - 800,
        )

    # Detail levels: slope only, each faded by its own mask, RG or BA of one image.
    for i, level in enumerate(ocean.detail.levels):
        j, x, y = ocean.count + i, -1600, -900 * (ocean.count + i)
        tex = sample_image(detail_image_name(obj), level.size, ocean.detail.resolution, x, y)
        mask = fade(mask_distances[j], x + 400, y + 200)
        shown = b.math("ADD", shown, b.math("MULTIPLY", mask, parts[j]), x + 600, y + 200)
        if i == 0:
            hx_d, hy_d, _ = xyz(tex.rgb, x + 400, y)
        else:
            hx_d, hy_d = xyz(tex.rgb, x + 400, y)[2], tex.a
        slope = b.node("ShaderNodeCombineXYZ", x + 600, y)
        b.link(b.math("MULTIPLY", hx_d, mask, x + 500, y), inp(slope, "X"))
        b.link(b.math("MULTIPLY", hy_d, mask, x + 500, y - 60), inp(slope, "Y"))
        add("v", out(slope, "Vector"), x + 800, y)

    # assemble(): J = (1 + Dx_x)(1 + Dy_y) − Dx_y·Dy_x, n = (Dy_x·h_y − h_x(1 + Dy_y),
    # h_x·Dx_y − (1 + Dx_x)·h_y, J).
    hx, hy, dxx = xyz(sums["v"], 1200, 0)
    jxx, jyy = b.math("ADD", dxx, 1.0, 1400, 0), b.math("ADD", sums["dy_y"], 1.0, 1400, -100)
    jac = b.math(
        "SUBTRACT",
        b.math("MULTIPLY", jxx, jyy, 1550, 0),
        b.math("MULTIPLY", sums["dx_y"], sums["dy_x"], 1550, -100),
        1700,
        0,
    )
    normal = b.node("ShaderNodeCombineXYZ", 1900, 0)
    b.link(
        b.math(
            "SUBTRACT",
            b.math("MULTIPLY", sums["dy_x"], hy, 1550, 200),
            b.math("MULTIPLY", hx, jyy, 1550, 150),
            1700,
            200,
        ),
        inp(normal, "X"),
    )
    b.link(
        b.math(
            "SUBTRACT",
            b.math("MULTIPLY", hx, sums["dx_y"], 1550, 300),
            b.math("MULTIPLY", jxx, hy, 1550, 250),
            1700,
            300,
        ),
        inp(normal, "Y"),
    )
    b.link(jac, inp(normal, "Z"))
    unit = b.node("ShaderNodeVectorMath", 2050, 0, operation="NORMALIZE")
    b.link(out(normal, "Vector"), inp(unit, "Vector"))
    world = b.node(
        "ShaderNodeVectorTransform",
        2200,
        0,
        vector_type="NORMAL",
        convert_from="OBJECT",
        convert_to="WORLD",
    )
    b.link(out(unit, "Vector"), inp(world, "Vector"))
    b.link(out(world, "Vector"), group_output(gout, "Normal"))
    # Instantaneous foam of the summed Jacobian (core.foam.coverage); persistence would need a
    # per-vertex history the moving mesh cannot keep.
    coverage = b.math(
        "DIVIDE",
        b.math("SUBTRACT", threshold, jac, 1900, -200),
        foam.SOFTNESS,
        2050,
        -200,
        clamp=True,
    )
    b.link(coverage, group_output(gout, "Foam"))
    rough = b.math(
        "POWER",
        b.math("MAXIMUM", b.math("SUBTRACT", target, shown, 1900, -400), 0.0, 2050, -400),
        0.25,
        2200,
        -400,
    )
    b.link(rough, group_output(gout, "Roughness"))


def attach(obj, ocean, camera, width, threshold):
    """Put the cascade surface into obj's water material: its normal, foam and roughness drive
    the "Ocean Water" group. Returns the material."""
    mat = material.ensure_water_material(obj.ocean_gerstner)
    if not obj.data.materials:
        obj.data.materials.append(mat)
    obj.data.materials[0] = mat
    name = f"{obj.name} Cascade Surface"
    group = bpy.data.node_groups.get(name)
    if group is None or group.bl_idname != "ShaderNodeTree":
        group = bpy.data.node_groups.new(name, "ShaderNodeTree")
    _build_surface(group, obj, ocean, pixel_mask_distances(ocean, camera, width), threshold)
    tree = mat.node_tree
    node = tree.nodes.get(NODE)
    if node is None:
        node = tree.nodes.new("ShaderNodeGroup")
        node.name, node.location = NODE, (-700, -400)
    node.node_tree = group
    water = tree.nodes[material.GROUP_NAME]
    for name in ("Normal", "Foam", "Roughness"):
        tree.links.new(group_output(node, name), group_input(water, name))
    return mat


def attached(obj):
    """True if obj's material holds the cascade surface."""
    mat = obj.active_material
    return mat is not None and mat.node_tree is not None and NODE in mat.node_tree.nodes


def detach(obj):
    """Give the water material back its attribute normal and foam, and its roughness setting."""
    if not attached(obj):
        return
    tree = obj.active_material.node_tree
    group = tree.nodes[NODE].node_tree
    tree.nodes.remove(tree.nodes[NODE])
    if group is not None and group.users == 0:
        bpy.data.node_groups.remove(group)
    water = tree.nodes[material.GROUP_NAME]
    for node in tree.nodes:
        if node.bl_idname == "ShaderNodeVectorTransform" and node.convert_to == "WORLD":
            tree.links.new(out(node, "Vector"), group_input(water, "Normal"))
        elif (
            node.bl_idname == "ShaderNodeAttribute"
            and node.attribute_name == material.FOAM_ATTRIBUTE
        ):
            tree.links.new(out(node, "Fac"), group_input(water, "Foam"))
