"""Our FFT ocean against Blender's own Ocean modifier, in one bpy process and one scene.

Both oceans sit in the same scene; the one not being timed is hidden (hidden objects are not
evaluated, and the updater skips them), and the two are timed in alternating blocks of frames so
that load from other processes falls on both alike. Time is the wall time of scene.frame_set(f)
at consecutive frames (24 fps), i.e. what playback costs.
"""

import cProfile
import pstats
import time

import numpy as np

from .common import median_ms, sea

TILE = 200.0
# vertices per side (cells) -> the modifier resolutions whose grid is resolution² cells per side;
# 512 has no exact one: 22 (484², smaller, the conservative comparison) and 23 (529²).
SIZES = {64: (8,), 256: (16,), 512: (22, 23), 1024: (32,)}
FRAMES = {64: (6, 10), 256: (4, 6), 512: (3, 4), 1024: (3, 3)}  # (blocks, frames per block)
FIELD_SETS = {"height + choppy + normals": False, "+ foam": True}


def _register():
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    import ocean_gerstner

    ocean_gerstner.register()


def _scene(n, resolutions, foam):
    """A fresh scene with our ocean (n cells, vertices on the FFT nodes) and one modifier
    ocean per resolution, all hidden."""
    import bpy
    from bpy_extras import anim_utils

    from ocean_gerstner.blender import runtime

    bpy.ops.wm.read_factory_settings(use_empty=True)
    runtime.clear()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.frame_set(1)
    bpy.ops.ocean_gerstner.add(
        model="FFT",
        preset="moderate_sea",
        add_camera=False,
        add_sun=False,
        add_sky=False,
        size=TILE,
        tile_size=TILE,
        vertex_resolution=n + 1,
        resolution=str(n),
        foam_enabled=foam,
    )
    ours = bpy.context.view_layer.objects.active
    theirs = {}
    for r in resolutions:
        mesh = bpy.data.meshes.new(f"modifier_{r}")
        obj = bpy.data.objects.new(f"modifier_{r}", mesh)
        scene.collection.objects.link(obj)
        md = obj.modifiers.new("Ocean", "OCEAN")
        md.geometry_mode = "GENERATE"
        md.resolution = md.viewport_resolution = r
        md.spatial_size = int(TILE)
        md.size = 1.0
        md.spectrum = "JONSWAP"
        md.fetch_jonswap = 100.0  # km, as the preset's 100e3 m
        md.wind_velocity = 10.0
        md.choppiness = 1.0
        md.use_normals = True
        md.use_foam = foam
        md.time = 0.0
        md.keyframe_insert("time", frame=0)
        md.time = 100000 / 24.0
        md.keyframe_insert("time", frame=100000)
        channels = anim_utils.action_get_channelbag_for_slot(
            obj.animation_data.action, obj.animation_data.action_slot
        )
        for fcurve in channels.fcurves:  # time = frame / 24 s
            for key in fcurve.keyframe_points:
                key.interpolation = "LINEAR"
        obj.hide_viewport = True
        theirs[r] = obj
    ours.hide_viewport = True
    return scene, ours, theirs


def _grid_side(obj):
    import bpy

    depsgraph = bpy.context.evaluated_depsgraph_get()
    count = len(obj.evaluated_get(depsgraph).data.vertices)
    return round(count**0.5)


def _time_frames(scene, obj, others, start, count, warmup=2):
    for o in others:
        o.hide_viewport = True
    obj.hide_viewport = False
    frame = start
    for _ in range(warmup):
        scene.frame_set(frame)
        frame += 1
    samples = []
    for _ in range(count):
        t0 = time.perf_counter()
        scene.frame_set(frame)
        samples.append(time.perf_counter() - t0)
        frame += 1
    return samples, frame


def _profile(scene, ours, theirs, start, count):
    """cProfile of our frame_set over `count` frames: where the time goes (ms per frame)."""
    for o in theirs:
        o.hide_viewport = True
    ours.hide_viewport = False
    scene.frame_set(start)
    profiler = cProfile.Profile()
    t0 = time.perf_counter()
    profiler.enable()
    for f in range(start + 1, start + 1 + count):
        scene.frame_set(f)
    profiler.disable()
    wall = time.perf_counter() - t0
    stats = pstats.Stats(profiler).stats

    def cum(path_end, name):
        return (
            1e3
            * sum(
                v[3]
                for k, v in stats.items()
                if k[0].replace("\\", "/").endswith(path_end) and k[2] == name
            )
            / count
        )

    parts = {
        "frame_set (profiled)": 1e3 * wall / count,
        "handlers (Python)": cum("blender/updater.py", "on_frame_change")
        + cum("blender/updater.py", "on_depsgraph_update"),
        "  on_depsgraph_update": cum("blender/updater.py", "on_depsgraph_update"),
        "  FFTOcean.evaluate": cum("core/fft_ocean.py", "evaluate"),
        "    spectrum (cos/sin)": cum("core/fft_ocean.py", "_spectrum_t")
        or cum("core/fft_ocean.py", "spectrum"),
        "    transforms": cum("core/fft_ocean.py", "spectral_fields")
        - (cum("core/fft_ocean.py", "_spectrum_t") or cum("core/fft_ocean.py", "spectrum")),
        "    normals (unit_vectors)": cum("core/fft_ocean.py", "unit_vectors"),
        "  GridSampler gathers": cum("core/sampling.py", "__call__"),
        "  FoamHistory (foam.py)": cum("core/foam.py", "__call__"),
        "  mesh.write (foreach_set + update)": cum("blender/mesh.py", "write"),
        "  settings → engine inputs (translate)": cum("translate.py", "engine_detail"),
    }
    parts["Blender itself (frame_set − handlers)"] = (
        parts["frame_set (profiled)"] - parts["handlers (Python)"]
    )
    return parts


def _bare_fft_ms(n, count=8):
    stack = np.zeros((count, n, n // 2 + 1), dtype=np.complex128)
    return median_ms(
        lambda i: np.fft.irfft2(stack, s=(n, n), axes=(-2, -1), norm="forward"),
        repeats=max(5, min(30, int(4e6 / n**2))),
    )


def _core_frame_ms(n, foam):
    from ocean_gerstner.core import FFTOcean

    ocean = FFTOcean(sea(resolution=n))
    fields = ("displacement", "normal", "jacobian") if foam else ("displacement", "normal")
    return median_ms(
        lambda i: ocean.evaluate(i / 24.0, fields, np.float32),
        repeats=max(5, min(30, int(4e6 / n**2))),
    )


def run(log=print, quick=False):
    _register()
    rows, profiles = [], []
    for n, resolutions in SIZES.items():
        for label, foam in FIELD_SETS.items():
            scene, ours, theirs = _scene(n, resolutions, foam)
            blocks, per_block = (2, 2) if quick else FRAMES[n]
            samples = {"ours": []} | {r: [] for r in resolutions}
            grids = {}
            frame = 2
            everything = [ours, *theirs.values()]
            for _ in range(blocks):
                for key in samples:
                    obj = ours if key == "ours" else theirs[key]
                    s, frame = _time_frames(
                        scene, obj, [o for o in everything if o is not obj], frame, per_block
                    )
                    samples[key] += s
                    if key not in grids:
                        grids[key] = _grid_side(obj) - 1
            prof = _profile(scene, ours, theirs.values(), frame + 1, 3 if quick else 6)
            bare = _bare_fft_ms(n)
            core = _core_frame_ms(n, foam)
            ours_ms = 1e3 * float(np.median(samples["ours"]))
            row = {
                "n": n,
                "fields": label,
                "ours_ms": ours_ms,
                "ours_mean_ms": 1e3 * float(np.mean(samples["ours"])),
                "ours_grid": grids["ours"],
                "bare_irfft2x8_ms": bare,
                "core_frame_ms": core,
                "theirs": {},
            }
            for r in resolutions:
                theirs_ms = 1e3 * float(np.median(samples[r]))
                row["theirs"][r] = {"ms": theirs_ms, "grid": grids[r], "ratio": theirs_ms / ours_ms}
            rows.append(row)
            profiles.append({"n": n, "fields": label, "parts": prof})
            theirs_text = ", ".join(
                f"r={r} ({v['grid']}²) {v['ms']:.1f} ms" for r, v in row["theirs"].items()
            )
            log(f"  {n}² {label}: ours {ours_ms:.1f} ms, modifier {theirs_text}")
    return rows, profiles
