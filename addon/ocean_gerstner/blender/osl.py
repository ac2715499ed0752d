"""OSL shaders for Cycles: script nodes built from `shaders_osl/*.osl`, and the switch of the
"Ocean Water" material to them.

The sources are stored as text data-blocks and the nodes are INTERNAL, so the compiled
bytecode lives in the node and a saved .blend renders on a farm without the .osl files.
Compiling goes through Cycles' own `update_script_node` (what the node's Compile button and its
RNA update run), called directly: it needs no operator (so it is allowed outside the UI) and
does not depend on which engine the context scene has. It never runs per frame: only when a
text's source changes or a node has no bytecode yet.

Script nodes make no sockets for OSL arrays, so the displacement shader takes scalars per wave
(see gerstner_displacement.osl); `set_waves` fills them, with phases wrapped in float64.
"""

import hashlib
import pathlib
import sys

import bpy
import numpy as np

from ..core import WaveSet, phase
from .material import GROUP_NAME, apply_lighting
from .nodes import NodeBuilder, group_input, group_output, inp, link_once, linked_source, out

SHADERS = ("gerstner_displacement", "water_bsdf", "caustic_foam")
MAX_WAVES = 32  # OCEAN_MAX_WAVES in gerstner_displacement.osl
TEXT_PREFIX = "ocean_gerstner "
NODE_NAMES = {
    "water_bsdf": "OSL Water BSDF",
    "caustic_foam": "OSL Caustic Foam",
    "gerstner_displacement": "OSL Gerstner Displacement",
}
_WAVE_FIELDS = ("amplitude", "kx", "ky", "omega", "phase", "steepness")
_SOURCE_TAG = "ocean_gerstner_osl_md5"  # md5 of the source the node's bytecode came from
_DISPLACEMENT_TAG = "ocean_gerstner_osl_displacement"  # the method before we changed it

_PACKAGE = pathlib.Path(__file__).resolve().parent.parent


def shader_dirs():
    """Where the .osl files may be: the built extension's package folder first, then the dev
    checkout's `shaders_osl/` at the repository root."""
    return (_PACKAGE / "shaders_osl", _PACKAGE.parent.parent / "shaders_osl")


def shader_path(name):
    """The .osl file of shader `name`, or None when neither folder has it."""
    return next((p for d in shader_dirs() if (p := d / f"{name}.osl").is_file()), None)


def ensure_oslquery():
    """Cycles' script compiler imports `oslquery`, which the bpy wheel ships in its bundled
    Python's site-packages, a folder that is not on sys.path when bpy is a module."""
    try:
        import oslquery  # noqa: F401

        return
    except ImportError:
        pass
    root = pathlib.Path(bpy.utils.system_resource("PYTHON"))
    for site in (*sorted(root.glob("lib/python3*/site-packages")), root / "lib/site-packages"):
        if (site / "oslquery").is_dir() and str(site) not in sys.path:
            sys.path.append(str(site))
            return


def available(scene):
    """Cycles renders this scene with OSL (Shading System "OSL")."""
    return scene.render.engine == "CYCLES" and bool(getattr(scene.cycles, "shading_system", False))


def ensure_text(name):
    """The text data-block holding shader `name`'s source, refreshed from the .osl file when
    the file is found and differs (a saved .blend without the files keeps its own text)."""
    text_name = f"{TEXT_PREFIX}{name}.osl"
    text = bpy.data.texts.get(text_name)
    path = shader_path(name)
    if text is None:
        if path is None:
            raise FileNotFoundError(
                f"{name}.osl not found in {', '.join(str(d) for d in shader_dirs())}"
            )
        text = bpy.data.texts.new(text_name)
    if path is not None:
        source = path.read_text(encoding="utf-8")
        if text.as_string() != source:
            text.from_string(source)
    return text


def compile_node(node):
    """Compile the script node's text now; returns Cycles' messages. Raises RuntimeError with
    them if compilation fails (oslc's own error lines go to stderr)."""
    ensure_oslquery()
    from cycles import osl as cycles_osl

    messages = []
    ok = cycles_osl.update_script_node(
        node, lambda kind, msg: messages.append(f"{'/'.join(sorted(kind))}: {msg}")
    )
    if not ok or not node.bytecode:
        raise RuntimeError(
            f"OSL compilation of {node.script.name!r} failed: " + "; ".join(messages)
        )
    return messages


def ensure_script_node(tree, name, x=0, y=0):
    """The script node NODE_NAMES[name] in `tree` (created once), INTERNAL, compiled from the
    current source. Compiles only when the source changed or there is no bytecode yet."""
    ensure_oslquery()  # before the first assignment below: it may run Cycles' compiler too
    text = ensure_text(name)
    node = tree.nodes.get(NODE_NAMES[name])
    if node is None or node.bl_idname != "ShaderNodeScript":
        node = NodeBuilder(tree).node(
            "ShaderNodeScript", x, y, name=NODE_NAMES[name], label=NODE_NAMES[name]
        )
    digest = hashlib.md5(text.as_string().encode(), usedforsecurity=False).hexdigest()
    if (
        node.mode != "INTERNAL"
        or node.script != text
        or node.get(_SOURCE_TAG) != digest
        or not node.bytecode
    ):
        # Setting these runs Cycles' RNA update, which compiles only if the context scene
        # renders with Cycles; compile explicitly so the result never depends on that.
        node.mode = "INTERNAL"
        node.script = text
        compile_node(node)
        node[_SOURCE_TAG] = digest
    return node


def strongest(waves, count=MAX_WAVES):
    """The `count` waves of largest amplitude (all of them if there are fewer)."""
    if len(waves) <= count:
        return waves
    keep = np.sort(np.argsort(waves.amplitude)[::-1][:count])
    return WaveSet(
        waves.amplitude[keep],
        waves.wavevector[keep],
        waves.omega[keep],
        waves.phase[keep],
        waves.steepness[keep],
    )


def set_waves(node, waves, t):
    """Fill the displacement node with `waves` (a core WaveSet, ≤ MAX_WAVES waves) at time t (s).

    Each phase input gets (φ_i − ω_i t) mod 2π in float64, the offset WaveSet.evaluate uses,
    and Time gets 0: the float32 shader never sees a large ω·t. Cheap (socket values only),
    so it may run in frame handlers."""
    if len(waves) > MAX_WAVES:
        raise ValueError(
            f"{len(waves)} waves: the OSL shader takes at most {MAX_WAVES} (see strongest())"
        )
    columns = {
        "amplitude": waves.amplitude,
        "kx": waves.wavevector[:, 0],
        "ky": waves.wavevector[:, 1],
        "omega": waves.omega,
        "phase": phase.wrapped(waves.phase - waves.omega * float(t)),
        "steepness": waves.steepness,
    }
    inputs = {s.identifier: s for s in node.inputs}  # ~200 sockets: index them once
    inputs["Count"].default_value = len(waves)
    inputs["Time"].default_value = 0.0
    for i in range(MAX_WAVES):
        for field in _WAVE_FIELDS:
            value = float(columns[field][i]) if i < len(waves) else 0.0
            inputs[f"{field}_{i}"].default_value = value


def apply(material, settings=None, scene=None):
    """Use the OSL water BSDF (and foam pattern) for Cycles when `settings.use_osl` is on and
    `scene` renders with Cycles + OSL; otherwise restore the node-group surface. Returns True
    when the OSL surface is in use. Idempotent: nodes and texts are created once, compiled
    only when their source changes. The EEVEE output and the Cycles volume are not touched.
    Runs when a render starts (updater.on_render_init), so it first refreshes the sun and sky
    that the report's shading reads (material.apply_lighting)."""
    scene = scene if scene is not None else bpy.context.scene  # None while files load
    tree = material.node_tree
    group_node = tree.nodes.get(GROUP_NAME)
    output = tree.get_output_node("CYCLES")
    if group_node is None or output is None:
        raise ValueError(
            f"{material.name!r} is not an {GROUP_NAME!r} material "
            "(material.ensure_water_material builds one)"
        )
    if scene is not None:
        apply_lighting(material, scene)
    use = bool(getattr(settings, "use_osl", False)) and scene is not None and available(scene)
    if not use:
        link_once(tree, group_output(group_node, "Surface"), inp(output, "Surface"))
        remove_displacement(material)
        return False

    bsdf = ensure_script_node(tree, "water_bsdf", -150, 450)
    pattern = ensure_script_node(tree, "caustic_foam", -400, 650)

    # The group node's inputs carry the material's values (set by material._apply_settings)
    # and its links the engine's normal and foam attributes: reuse both, copy nothing twice.
    def gi(name):
        return group_input(group_node, name)

    normal, foam = linked_source(gi("Normal")), linked_source(gi("Foam"))
    if normal is not None:
        link_once(tree, normal, inp(bsdf, "Normal"))
    if foam is not None:
        link_once(tree, foam, inp(pattern, "Foam"))
    inp(pattern, "FoamStrength").default_value = gi("Foam Strength").default_value
    inp(pattern, "FoamScale").default_value = gi("Foam Scale").default_value
    inp(pattern, "FoamBreakup").default_value = gi("Foam Breakup").default_value
    link_once(tree, out(pattern, "FoamMask"), inp(bsdf, "Foam"))
    inp(bsdf, "Roughness").default_value = gi("Roughness").default_value
    inp(bsdf, "IOR").default_value = gi("IOR").default_value
    inp(bsdf, "FoamColor").default_value = gi("Foam Color").default_value
    # The group's Cycles volume gives the body colour: leave the refraction untinted.
    inp(bsdf, "WaterColor").default_value = (1.0, 1.0, 1.0, 1.0)
    # The report's shading: the sun as the group has it, the sky from its Sky Texture nodes.
    inp(bsdf, "Report").default_value = int(gi("Report").default_value > 0.5)
    for group_name, name in (
        ("Sun Direction", "SunDirection"),
        ("Sun Color", "SunColor"),
        ("Sun Strength", "SunStrength"),
    ):
        inp(bsdf, name).default_value = gi(group_name).default_value
    link_once(tree, group_output(group_node, "Sky Reflected"), inp(bsdf, "SkyReflected"))
    link_once(tree, group_output(group_node, "Sky Refracted"), inp(bsdf, "SkyRefracted"))
    link_once(tree, out(bsdf, "BSDF"), inp(output, "Surface"))
    return True


def apply_displacement(material, waves, t, method="DISPLACEMENT"):
    """Displace in Cycles by the OSL Gerstner shader (for a flat, finely subdivided mesh: the
    CPU engine must not displace it as well). `waves` is a core WaveSet (≤ MAX_WAVES, see
    strongest()); refresh per frame with set_waves(displacement_node(material), waves, t)."""
    tree = material.node_tree
    node = ensure_script_node(tree, "gerstner_displacement", -150, 900)
    set_waves(node, waves, t)
    link_once(tree, out(node, "Displacement"), inp(tree.get_output_node("CYCLES"), "Displacement"))
    if _DISPLACEMENT_TAG not in material:
        material[_DISPLACEMENT_TAG] = material.displacement_method
    material.displacement_method = method
    return node


def displacement_node(material):
    """The material's OSL displacement node, or None."""
    return material.node_tree.nodes.get(NODE_NAMES["gerstner_displacement"])


def remove_displacement(material):
    """Unlink the OSL displacement and restore the displacement method it replaced."""
    node = displacement_node(material)
    if node is not None:
        for link in list(out(node, "Displacement").links):
            material.node_tree.links.remove(link)
    if _DISPLACEMENT_TAG in material:
        material.displacement_method = material[_DISPLACEMENT_TAG]
        del material[_DISPLACEMENT_TAG]


def set_time(material, t, waves=None):
    """Per-frame refresh (no operators, no compiling): the caustic pattern's looping time and,
    when `waves` is given, the displacement phases at time t (s)."""
    pattern = material.node_tree.nodes.get(NODE_NAMES["caustic_foam"])
    if pattern is not None:
        loop = inp(pattern, "LoopTime").default_value
        inp(pattern, "Time").default_value = float(np.remainder(float(t), loop))
    node = displacement_node(material)
    if waves is not None and node is not None:
        set_waves(node, waves, t)
