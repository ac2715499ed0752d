"""Build the boat demo scene and save it as demo_blend/boat_demo.blend.

    .venv/bin/python demo_blend/build_boat_demo.py       # with the bpy wheel
    bash scripts/demo.sh --scene boat                    # build and render to out/boat/

A small motor boat (a pointed hull and a cabin made here) crosses a moderate sea (5 m/s wind)
at 6 m/s, floating on it (Float on Ocean) and leaving a Kelvin wake and foam trail; it has been
under way for the wake's history before frame 1. 24 frames at 24 fps, seen from its port
quarter.
"""

import math
import pathlib
import sys

import bpy

ROOT = pathlib.Path(__file__).resolve().parent.parent
BLEND = ROOT / "demo_blend" / "boat_demo.blend"
SPEED = 6.0  # m/s along +x
START_X = -6.0  # boat's x at frame 1


def _hull():
    """A 7 m × 2.6 m hull, pointed bow at +x, flat transom, with a cabin; origin at the
    waterline (0.4 m of hull below it)."""
    length, beam, keel, deck = 7.0, 2.6, -0.4, 0.8
    half, bow = beam / 2, length / 2
    aft = -length / 2
    shoulder = bow - 2.2
    verts = [
        (aft, -half, keel), (aft, half, keel), (shoulder, half, keel), (bow, 0.0, keel + 0.3),
        (shoulder, -half, keel),
        (aft, -half, deck), (aft, half, deck), (shoulder, half, deck), (bow, 0.0, deck + 0.2),
        (shoulder, -half, deck),
    ]  # fmt: skip
    faces = [(0, 4, 3, 2, 1), (5, 6, 7, 8, 9)] + [
        (i, (i + 1) % 5, (i + 1) % 5 + 5, i + 5) for i in range(5)
    ]
    cx0, cx1, cy, cz = aft + 1.0, aft + 3.6, 0.9, deck + 1.1
    cabin = [
        (cx0, -cy, deck), (cx1, -cy, deck), (cx1, cy, deck), (cx0, cy, deck),
        (cx0, -cy, cz), (cx1 - 0.4, -cy, cz), (cx1 - 0.4, cy, cz), (cx0, cy, cz),
    ]  # fmt: skip
    o = len(verts)
    verts += cabin
    faces += [
        tuple(o + i for i in f)
        for f in (
            (0, 3, 2, 1),
            (4, 5, 6, 7),
            (0, 1, 5, 4),
            (1, 2, 6, 5),
            (2, 3, 7, 6),
            (3, 0, 4, 7),
        )
    ]
    mesh = bpy.data.meshes.new("Boat")
    mesh.from_pydata(verts, [], faces)
    mesh.update(calc_edges=True)
    mesh.validate()
    paint = bpy.data.materials.new("Boat Paint")
    paint.diffuse_color = (0.8, 0.12, 0.08, 1.0)
    paint.use_nodes = True
    bsdf = next(n for n in paint.node_tree.nodes if n.bl_idname == "ShaderNodeBsdfPrincipled")
    bsdf.inputs["Base Color"].default_value = (0.75, 0.1, 0.06, 1.0)
    bsdf.inputs["Roughness"].default_value = 0.4
    mesh.materials.append(paint)
    return mesh


def build(path=BLEND):
    sys.path.insert(0, str(ROOT / "addon"))
    from ocean_gerstner import cli
    from ocean_gerstner.blender import animation

    # 0.3 m vertices over 120 m: the wake's shortest waves (about a metre) show.
    scene = cli.add_ocean(
        preset="moderate_sea",
        size=120.0,
        tile_size=120.0,
        vertex_resolution=161,
        render_vertex_resolution=401,
        resolution="128",
        render_resolution="256",
        wind_speed=5.0,
    )
    ocean = bpy.context.object
    scene.render.fps = 24
    scene.frame_start, scene.frame_end = 1, 24
    boat = bpy.data.objects.new("Boat", _hull())
    scene.collection.objects.link(boat)
    for frame in (1, 24):
        boat.location = (START_X + SPEED * (frame - 1) / 24, 4.0, 0.0)
        boat.keyframe_insert("location", frame=frame)
    for fc in animation._fcurves(boat):  # under way before frame 1 and after the last
        fc.extrapolation = "LINEAR"
        for key in fc.keyframe_points:
            key.interpolation = "LINEAR"
    for o in scene.objects:
        o.select_set(o in (boat, ocean))
    bpy.context.view_layer.objects.active = ocean
    if bpy.ops.ocean_gerstner.float(wake=True) != {"FINISHED"}:
        raise RuntimeError("could not float the boat")
    fs = boat.ocean_float
    fs.response_time = 0.5
    fs.wake_radius = 1.3
    fs.wake_depth = 0.5
    fs.wake_history = 10.0
    cam = scene.camera
    # Above the boat's port quarter, looking down 26° along the wake towards the boat.
    cam.location = (START_X - 24.0, -22.0, 16.0)
    cam.rotation_euler = (math.radians(64.0), 0.0, math.radians(-37.6))
    cam.data.lens = 38.0
    cli.configure(scene, engine="CYCLES", size=(480, 270), samples=16, frames=(1, 24), denoise=True)
    scene.cycles.max_bounces = 6
    path.parent.mkdir(parents=True, exist_ok=True)
    bpy.ops.wm.save_as_mainfile(filepath=str(path), compress=True)
    print(f"saved {path}")
    return path


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT / "addon"))
    from ocean_gerstner import cli

    out = pathlib.Path(sys.argv[sys.argv.index("--") + 1]) if "--" in sys.argv else BLEND
    cli.run_as_process(lambda: build(out) and 0)
