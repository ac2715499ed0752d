"""The sea to the horizon (FFT Cascades on the horizon mesh: images, and vertex positions read
from them) against today's single tile and Blender's Ocean modifier, in one bpy process and one
scene (bench/blender_side.py's method: the oceans not being timed are hidden, timed in
alternating blocks of consecutive frames).

Rows: our single 256² FFT tile on a 257² grid (normals + chop, no foam); the modifier at
resolution 16 (256²); the default three cascades to the horizon at the default preset's grids,
viewport and render alike (128², 128², 128²; FFT Cascades render at the viewport's), and with
a 256² last cascade (Viewport Resolution 256, as the storm preset), each reaching 20 km and 1 km
(the growth with the sea's extent). The scene camera renders 1920×1080. Standalone:
`PYTHONPATH=addon python -m bench.horizon [--quick]`.
"""

import argparse
import math

import numpy as np

from . import blender_side

ROWS = (
    ("cascades 128/128/128, 20 km", "128", 20e3),
    ("cascades 128/128/128, 1 km", "128", 1e3),
    ("cascades 128/128/256, 20 km", "256", 20e3),
    ("cascades 128/128/256, 1 km", "256", 1e3),
)


def _scene():
    import bpy

    from ocean_gerstner.blender import horizon_mesh

    scene, ours, theirs = blender_side._scene(257, 256, (16,), foam=False)
    cam_data = bpy.data.cameras.new("Bench Camera")
    cam = bpy.data.objects.new("Bench Camera", cam_data)
    cam.location = (0.0, -100.0, 8.0)
    cam.rotation_euler = (math.radians(80.0), 0.0, 0.0)
    scene.collection.objects.link(cam)
    scene.camera = cam
    scene.render.resolution_x, scene.render.resolution_y = 1920, 1080
    oceans = {"single 256² tile (257² vertices)": ours, "Ocean modifier r=16 (256²)": theirs[16]}
    for label, resolution, reach in ROWS:
        bpy.ops.ocean_gerstner.add(
            preset="moderate_sea",
            model="CASCADES",
            add_camera=False,
            add_sun=False,
            add_sky=False,
            resolution=resolution,
            horizon_distance=reach,
            foam_enabled=False,
        )
        obj = bpy.context.view_layer.objects.active
        obj.hide_viewport = True
        oceans[label] = obj
    horizon_mesh.fit_camera(cam, 20e3)
    return scene, oceans


def _vertex_count(obj):
    import bpy

    return len(obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data.vertices)


def run(log=print, quick=False):
    blender_side._register()
    scene, oceans = _scene()
    blocks, per_block = (2, 2) if quick else (5, 6)
    samples = {k: [] for k in oceans}
    counts = {}
    frame = 2
    everything = list(oceans.values())
    for _ in range(blocks):
        for key, obj in oceans.items():
            s, frame = blender_side._time_frames(
                scene, obj, [o for o in everything if o is not obj], frame, per_block
            )
            samples[key] += s
            counts.setdefault(key, _vertex_count(obj))
    base = 1e3 * float(np.median(samples["single 256² tile (257² vertices)"]))
    modifier = 1e3 * float(np.median(samples["Ocean modifier r=16 (256²)"]))
    rows = []
    for key in oceans:
        ms = 1e3 * float(np.median(samples[key]))
        rows.append(
            {
                "ocean": key,
                "ms": ms,
                "vertices": counts[key],
                "vs_single_tile": ms / base,
                "vs_modifier": ms / modifier,
            }
        )
        log(
            f"  {key}: {ms:.2f} ms, {counts[key]} vertices, {ms / base:.2f}× the single tile, "
            f"{ms / modifier:.2f}× the modifier"
        )
    by = {r["ocean"]: r["ms"] for r in rows}
    for grids in ("128/128/128", "128/128/256"):
        far, near = by[f"cascades {grids}, 20 km"], by[f"cascades {grids}, 1 km"]
        log(f"  growth 1 km → 20 km ({grids}): {100 * (far / near - 1):+.1f} %")
    return rows


def table(rows):
    lines = [
        "| ocean | frame_set (ms) | vertices | / single tile | / modifier |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['ocean']} | {r['ms']:.2f} | {r['vertices']} | {r['vs_single_tile']:.2f}× | "
            f"{r['vs_modifier']:.2f}× |"
        )
    return lines


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true")
    run(quick=parser.parse_args().quick)
