"""The sea to the horizon (FFT Cascades on the horizon mesh: images, and vertex positions read
from them) against today's single tile and Blender's Ocean modifier, in one bpy process and one
scene (bench/blender_side.py's method: the oceans not being timed are hidden, timed in
alternating blocks of consecutive frames).

Rows: our single 256² FFT tile on a 257² grid (normals + chop, no foam); the modifier at
resolution 16 (256²); the default three cascades to the horizon at the default preset's grids,
viewport and render alike (128², 128², 128²; FFT Cascades render at the viewport's), and with
a 256² last cascade (Viewport Resolution 256, as the storm preset), each reaching 20 km and 1 km
(the growth with the sea's extent), and four 128² cascades (the wind-sea presets' count: the
fourth resolves the near field's metre-scale waves) to 20 km. The scene camera renders
1920×1080. Standalone: `PYTHONPATH=addon python -m bench.horizon [--quick]`.
"""

import argparse
import math

import numpy as np

from . import blender_side

ROWS = (  # label, last cascade's resolution, cascades, reach (m)
    ("cascades 128/128/128, 20 km", "128", 3, 20e3),
    ("cascades 128/128/128, 1 km", "128", 3, 1e3),
    ("cascades 128/128/256, 20 km", "256", 3, 20e3),
    ("cascades 128/128/256, 1 km", "256", 3, 1e3),
    ("cascades 128/128/128/128, 20 km", "128", 4, 20e3),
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
    for label, resolution, count, reach in ROWS:
        bpy.ops.ocean_gerstner.add(
            preset="moderate_sea",
            model="CASCADES",
            cascade_count=count,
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
    """Per ocean: the median frame over all blocks; its ratios to the single tile and the
    modifier and the growth with extent as medians over rounds of the ratio of block medians
    within one round (each round times every ocean once, alternately forwards and backwards):
    on a shared machine the load drifts between rounds, paired ratios cancel most of it."""
    blender_side._register()
    scene, oceans = _scene()
    blocks, per_block = (2, 2) if quick else (12, 6)
    samples = {k: [] for k in oceans}
    rounds = {k: [] for k in oceans}  # block medians, one per round
    counts = {}
    frame = 2
    everything = list(oceans.values())
    for r in range(blocks):
        for key in list(oceans) if r % 2 == 0 else list(oceans)[::-1]:
            obj = oceans[key]
            s, frame = blender_side._time_frames(
                scene, obj, [o for o in everything if o is not obj], frame, per_block
            )
            samples[key] += s
            rounds[key].append(float(np.median(s)))
            counts.setdefault(key, _vertex_count(obj))

    def paired(a, b):
        return float(np.median(np.divide(rounds[a], rounds[b])))

    single, modifier = "single 256² tile (257² vertices)", "Ocean modifier r=16 (256²)"
    rows = []
    for key in oceans:
        ms = 1e3 * float(np.median(samples[key]))
        row = {
            "ocean": key,
            "ms": ms,
            "vertices": counts[key],
            "vs_single_tile": paired(key, single),
            "vs_modifier": paired(key, modifier),
        }
        rows.append(row)
        log(
            f"  {key}: {ms:.2f} ms, {counts[key]} vertices, {row['vs_single_tile']:.2f}× the "
            f"single tile, {row['vs_modifier']:.2f}× the modifier"
        )
    for grids in ("128/128/128", "128/128/256"):
        growth = paired(f"cascades {grids}, 20 km", f"cascades {grids}, 1 km") - 1
        log(f"  growth 1 km → 20 km ({grids}): {100 * growth:+.1f} %")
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
