"""Build the demo scene and save it as demo_blend/ocean_demo.blend.

    .venv/bin/python demo_blend/build_demo.py            # with the bpy wheel
    blender -b --factory-startup --python demo_blend/build_demo.py   # with a real Blender

A tropical swell seen from a few metres above the water, looking towards the low sun so the
glitter path runs through the frame, with a physical sky. 48 frames at 24 fps.
"""

import math
import pathlib
import sys

import bpy

ROOT = pathlib.Path(__file__).resolve().parent.parent
BLEND = ROOT / "demo_blend" / "ocean_demo.blend"


def build(path=BLEND):
    sys.path.insert(0, str(ROOT / "addon"))
    from ocean_gerstner import cli

    scene = cli.add_ocean(
        preset="tropical_swell",
        size=900.0,
        tile_size=300.0,
        vertex_resolution=160,
        render_vertex_resolution=640,
    )
    cam = scene.camera
    cam.location = (0.0, -20.0, 6.0)
    # Look across the swell with the sun (azimuth 60°, scene_setup) to the right, a few degrees
    # below the horizon.
    cam.rotation_euler = (math.radians(84.0), 0.0, math.radians(150.0 - 90.0))
    cam.data.lens = 32.0
    scene.render.fps = 24
    # 16 samples and OpenImageDenoise: clean frames at a few seconds each on two CPU cores.
    cli.configure(scene, engine="CYCLES", size=(480, 270), samples=16, frames=(1, 48), denoise=True)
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
