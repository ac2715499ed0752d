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
# (vertices per side, FFT resolution typed, modifier resolutions to compare with). The modifier's
# grid is resolution² cells per side. Vertices on the FFT nodes (N + 1 per side over one tile), and
# vertex counts a user types with the FFT left at 256: 256 vertices (255 cells; the FFT takes 250,
# the largest fast size the mesh can show) and 200 vertices (199 cells, a prime; FFT 192).
# 512² has no exact modifier grid: 22 (484², smaller, the conservative comparison) and 23 (529²);
# 200 vertices: 14 (196², smaller).
CASES = (
    (65, 64, (8,)),
    (257, 256, (16,)),
    (256, 256, (16,)),
    (200, 256, (14,)),
    (513, 512, (22, 23)),
    (1025, 1024, (32,)),
)
FRAMES = {65: (6, 10), 257: (4, 6), 256: (4, 6), 200: (4, 6), 513: (3, 4), 1025: (3, 3)}
FIELD_SETS = {"height + choppy + normals": False, "+ foam": True}


def case_label(vertices, fft):
    """How a row names its case: the grid when the vertices sit on the FFT nodes."""
    if vertices == fft + 1:
        return f"{fft}²"
    return f"{vertices} vertices, FFT {fft} typed"


def _register():
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    import ocean_gerstner

    if not hasattr(bpy.types.Object, "ocean_gerstner"):  # the benches share one process
        ocean_gerstner.register()


def _scene(vertices, fft, resolutions, foam):
    """A fresh scene with our ocean (`vertices` per side, FFT resolution `fft` typed) and one
    modifier ocean per resolution, all hidden."""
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
        vertex_resolution=vertices,
        resolution=str(fft),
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
    """cProfile of our frame_set over `count` frames: where the time goes (ms per frame). The
    profiler sees one thread: the evaluator's transforms and assembly run on the calling thread
    here (its two-thread split off), so the parts add up; the profiled frame is slower."""
    from ocean_gerstner.blender import runtime

    for o in theirs:
        o.hide_viewport = True
    ours.hide_viewport = False
    scene.frame_set(start)
    exact = getattr(runtime.of(ours.data).prepared, "exact", None)  # None: an older tree
    threaded = exact._threaded if exact is not None else None
    if exact is not None:
        exact._threaded = False
    profiler = cProfile.Profile()
    t0 = time.perf_counter()
    profiler.enable()
    for f in range(start + 1, start + 1 + count):
        scene.frame_set(f)
    profiler.disable()
    wall = time.perf_counter() - t0
    if exact is not None:
        exact._threaded = threaded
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

    spectrum = cum("core/lattice.py", "spectrum")
    x_pass, y_pass = cum("core/lattice.py", "_x_pass"), cum("core/lattice.py", "_y_pass")
    assemble = cum("core/lattice.py", "finish")  # the evaluator's per-block assembly
    matrix = cum("core/matrix_sum.py", "write")  # the sums by matrix products, where chosen
    parts = {
        "frame_set (profiled)": 1e3 * wall / count,
        "handlers (Python)": cum("blender/updater.py", "on_frame_change")
        + cum("blender/updater.py", "on_depsgraph_update"),
        "  on_depsgraph_update": cum("blender/updater.py", "on_depsgraph_update"),
        "  FFTModel.evaluate": cum("core/models.py", "evaluate"),
        "    spectrum h̃(k, t)": spectrum,
        "    transforms along kx (with the multipliers)": x_pass,
        "    transforms along ky (and the cast to the mesh)": y_pass,
        "    sums by matrix products (spectrum included)": matrix,
        "    displacement, Jacobian, normals": assemble,
        "    rest of GridEvaluator.evaluate": cum("core/lattice.py", "evaluate")
        - spectrum
        - x_pass
        - y_pass
        - matrix
        - assemble,
        "  tile sampling (meshes off any lattice)": cum("core/sampling.py", "__call__"),
        "  FoamHistory (foam.py)": cum("core/foam.py", "__call__"),
        "  mesh.write (foreach_set + update)": cum("blender/mesh.py", "write"),
        "  settings → engine inputs (translate)": cum("translate.py", "engine_detail"),
    }
    parts["Blender itself (frame_set − handlers)"] = (
        parts["frame_set (profiled)"] - parts["handlers (Python)"]
    )
    return parts


def _floor_ms(scene, ours, theirs, start, count):
    """Median frame_set of our ocean with its engine's evaluation replaced by a kept result: what
    Blender, the handler's glue and the mesh write cost alone (the part no engine speed-up
    removes)."""
    from ocean_gerstner.blender import runtime

    for o in theirs:
        o.hide_viewport = True
    ours.hide_viewport = False
    scene.frame_set(start)
    state = runtime.of(ours.data)
    engine = next(reversed(state._engines.values()))  # the one the last frame used
    kept = engine.evaluate(state.prepared, 0.0, state.foam, tile=False, reuse=False)
    engine.evaluate = lambda *args, **kwargs: dict(kept)  # shadows the method on this instance
    try:
        samples, _ = _time_frames(scene, ours, theirs, start + 1, count)
    finally:
        del engine.evaluate
    return 1e3 * float(np.median(samples))


def _bare_fft_ms(n, count=8):
    stack = np.zeros((count, n, n // 2 + 1), dtype=np.complex128)
    return median_ms(
        lambda i: np.fft.irfft2(stack, s=(n, n), axes=(-2, -1), norm="forward"),
        repeats=max(5, min(30, int(4e6 / n**2))),
    )


def _core_frame_ms(vertices, fft, foam):
    """The core's part of one frame, alone: FFTModel.evaluate on the mesh's rest points."""
    from ocean_gerstner.core import models

    axis = np.linspace(-0.5 * TILE, 0.5 * TILE, vertices)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    points = np.stack([x.ravel(), y.ravel()], axis=1)
    params = sea(resolution=fft, tile_size=TILE)  # the scene's tile, so the lattice is the same
    detail = models.FFTModel.choose_detail(params, TILE / (vertices - 1), 64)
    model = models.FFTModel(detail, 0.6)
    prepared = model.prepare(points)
    history = model.foam_history(prepared, 0.87, 2.0) if foam else None
    exact = getattr(prepared, "exact", None)  # an older tree (bench against a baseline) has none
    kwargs = {"tile": False} if exact is not None else {}
    ms = median_ms(
        lambda i: model.evaluate(prepared, 1000.0 + i / 24.0, history, **kwargs),
        repeats=max(5, min(30, int(4e6 / vertices**2))),
    )
    lattice = exact.lattice[0] if exact is not None else None
    return ms, detail.params.resolution, lattice


def run(log=print, quick=False, cases=None, foam=None):
    """Every case of CASES × FIELD_SETS; `cases` (vertex counts) and `foam` (True/False) pick
    some of them."""
    _register()
    rows, profiles = [], []
    for vertices, fft, resolutions in CASES:
        if cases is not None and vertices not in cases:
            continue
        for label, foam_on in FIELD_SETS.items():
            if foam is not None and foam_on != foam:
                continue
            scene, ours, theirs = _scene(vertices, fft, resolutions, foam_on)
            blocks, per_block = (2, 2) if quick else FRAMES[vertices]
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
            floor = _floor_ms(scene, ours, theirs.values(), frame + 20, 4 if quick else 8)
            core, tile, lattice = _core_frame_ms(vertices, fft, foam_on)
            bare = _bare_fft_ms(lattice or tile)
            ours_ms = 1e3 * float(np.median(samples["ours"]))
            row = {
                "n": fft,
                "vertices": vertices,
                "case": case_label(vertices, fft),
                "tile_resolution": tile,
                "lattice": lattice,
                "fields": label,
                "ours_ms": ours_ms,
                "ours_mean_ms": 1e3 * float(np.mean(samples["ours"])),
                "ours_grid": grids["ours"],
                "bare_irfft2x8_ms": bare,
                "floor_ms": floor,
                "core_frame_ms": core,
                "theirs": {},
            }
            for r in resolutions:
                theirs_ms = 1e3 * float(np.median(samples[r]))
                row["theirs"][r] = {"ms": theirs_ms, "grid": grids[r], "ratio": theirs_ms / ours_ms}
            rows.append(row)
            profiles.append({"n": fft, "case": row["case"], "fields": label, "parts": prof})
            theirs_text = ", ".join(
                f"r={r} ({v['grid']}²) {v['ms']:.2f} ms ({v['ratio']:.2f}×)"
                for r, v in row["theirs"].items()
            )
            log(f"  {row['case']} {label}: ours {ours_ms:.2f} ms, modifier {theirs_text}")
    return rows, profiles
