"""Baking against Blender's own Ocean bake, and baked playback against the live add-on.

In one bpy process: Blender's `bpy.ops.object.ocean_bake` (an OCEAN modifier, resolution r,
grid r² per side: displacement, normals and foam, its EXR files) and our bake of the same
fields on the same 256² tile (`blender/bake.py`, half and full float), frames/s over the same
frame count and bytes per frame on disk. Both seas run at t = frame / 24 s (the modifier's
`time` keyframed linearly; Blender's bake reads it per frame from the F-curve). Blender's bake
runs as a job thread: it is timed from the operator call until its last file exists and has
stopped growing. Ours: `bake.bake()` from this process (by default over one worker process
per core, their CPU time included: forked from this process, as on Linux without Blender's UI,
and spawned, as from Blender's UI or on macOS and Windows; in this process alone; with
Blender's own EXR writer, as without the OpenEXR package), and the CLI with its default
`--jobs` (start-up and .blend loading included). CPU time over wall time shows
how many cores each side kept busy. Then playback: `frame_set` of the baked ocean in a fresh
bpy process that never imports the add-on (Geometry Nodes reading the sequences) against the
live add-on's in this one.

    python -m bench.bake [--quick]
"""

import glob
import os
import pathlib
import statistics
import struct
import subprocess
import sys
import tempfile
import time

TILE = 200.0
RESOLUTION = 16  # the modifier's: a 256² grid
N = RESOLUTION**2
FPS = 24
PLAYBACK = """
import sys, time, bpy
bpy.ops.wm.open_mainfile(filepath=sys.argv[1])
scene = bpy.context.scene
times = []
for frame in range(1, int(sys.argv[2]) + 1):
    t0 = time.perf_counter()
    scene.frame_set(frame)
    times.append(time.perf_counter() - t0)
assert not [m for m in sys.modules if m.startswith("ocean_gerstner")]
print("MS", sorted(times[2:])[len(times[2:]) // 2] * 1e3)
"""


def exr_channel_types(path):
    """{channel: "half" | "float" | "uint"} from an OpenEXR header (its `channels` attribute)."""
    data = pathlib.Path(path).read_bytes()[:65536]
    start = data.index(b"channels\x00chlist\x00") + len(b"channels\x00chlist\x00")
    (size,) = struct.unpack_from("<i", data, start)
    body, out, i = data[start + 4 : start + 4 + size], {}, 0
    while i < len(body) and body[i] != 0:
        end = body.index(b"\x00", i)
        (kind,) = struct.unpack_from("<i", body, end + 1)
        out[body[i:end].decode()] = {0: "uint", 1: "half", 2: "float"}[kind]
        i = end + 1 + 16
    return out


def _cpu():
    """CPU seconds of this process and its finished children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def _files(folder, frames, wall, cpu):
    files = sorted(pathlib.Path(folder).glob("*.exr"))
    return {
        "fps": frames / wall,
        "cores": cpu / wall,
        "bytes_per_frame": sum(f.stat().st_size for f in files) / frames,
        "files_per_frame": len(files) // frames,
        "types": sorted(set(exr_channel_types(files[0]).values())),
        "side": exr_side(files[0]),
    }


def exr_side(path):
    """Width of an OpenEXR image (its `dataWindow` box2i), to check both sides' resolution."""
    data = pathlib.Path(path).read_bytes()[:65536]
    start = data.index(b"dataWindow\x00box2i\x00") + len(b"dataWindow\x00box2i\x00") + 4
    xmin, _ymin, xmax, _ymax = struct.unpack_from("<4i", data, start)
    return xmax - xmin + 1


def _blender_bake(folder, frames):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.context.scene.render.fps = FPS
    bpy.ops.mesh.primitive_plane_add()
    obj = bpy.context.object
    md = obj.modifiers.new("Ocean", "OCEAN")
    md.resolution = md.viewport_resolution = RESOLUTION
    md.spatial_size = int(TILE)
    md.spectrum = "JONSWAP"
    md.fetch_jonswap = 100.0
    md.wind_velocity = 10.0
    md.choppiness = 1.0
    md.use_normals = md.use_foam = True
    md.filepath = str(folder) + "/"
    md.frame_start, md.frame_end = 1, frames
    # A moving sea: the bake reads `time` per frame from its F-curve (drivers are ignored).
    bpy.context.preferences.edit.keyframe_new_interpolation_type = "LINEAR"
    for frame in (1, frames):
        md.time = frame / FPS
        obj.keyframe_insert('modifiers["Ocean"].time', frame=frame)
    want = 3 * frames
    c0, t0 = _cpu(), time.perf_counter()
    bpy.ops.object.ocean_bake(modifier="Ocean")
    last = None
    while True:  # the job thread writes the files; done when all exist and stop growing
        files = glob.glob(str(folder / "*.exr"))
        sizes = sum(os.path.getsize(f) for f in files)
        if len(files) >= want and sizes == last:
            break
        last = sizes if len(files) >= want else None
        time.sleep(0.005)
    return _files(folder, frames, time.perf_counter() - t0, _cpu() - c0)


def _our_scene(tmp):
    import bpy

    import ocean_gerstner

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not hasattr(bpy.types.Object, "ocean_gerstner"):
        ocean_gerstner.register()
    bpy.ops.ocean_gerstner.add(
        model="FFT",
        preset="moderate_sea",
        add_camera=False,
        add_sun=False,
        add_sky=False,
        size=TILE,
        tile_size=TILE,
        vertex_resolution=N + 1,
        render_vertex_resolution=N + 1,
        resolution=str(N),
        render_resolution=str(N),
    )
    blend = tmp / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(blend))
    return blend, bpy.context.view_layer.objects.active, bpy.context.scene


def _our_bake(
    obj, scene, folder, precision, frames, jobs=None, blender_writer=False, spawned=False
):
    """bake.bake() in this process, its workers' CPU time included; `blender_writer`: as
    without the OpenEXR package (Blender's Image.save_render in this process); `spawned`:
    workers spawned as from Blender's UI, not forked."""
    from ocean_gerstner import exr_writer
    from ocean_gerstner.blender import bake

    package, fork = exr_writer.OpenEXR, bake._fork_workers
    if blender_writer:
        exr_writer.OpenEXR = None
    if spawned:
        bake._fork_workers = lambda: False
    try:
        c0, t0 = _cpu(), time.perf_counter()
        bake.bake(obj, scene, (1, frames), str(folder), precision, jobs=jobs)
        return _files(folder, frames, time.perf_counter() - t0, _cpu() - c0)
    finally:
        exr_writer.OpenEXR, bake._fork_workers = package, fork


def _our_cli(blend, folder, frames, precision, jobs=None):
    """Our CLI bake, by default with its default --jobs (process start-up and .blend loading
    included)."""
    args = ["-m", "ocean_gerstner", "bake", "--blend", str(blend), "--frames", f"1-{frames}"]
    args += ["--out", str(folder)] + (["--float32"] if precision == "float" else [])
    args += ["--jobs", str(jobs)] if jobs else []
    c0, t0 = _cpu(), time.perf_counter()
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=900)
    wall = time.perf_counter() - t0
    if proc.returncode:
        raise RuntimeError(proc.stderr[-1000:])
    return _files(folder, frames, wall, _cpu() - c0)


def _live_playback_ms(scene, frames):
    times = []
    for frame in range(1, frames + 1):
        t0 = time.perf_counter()
        scene.frame_set(frame)
        times.append(time.perf_counter() - t0)
    return statistics.median(times[2:])


ROWS = {  # what each of our rows runs, for the table
    "half": "`bake.bake()`, default: {jobs} worker processes, {default}",
    "float": "`bake.bake()`, default: {jobs} worker processes, {default}",
    "half, spawned": "`bake.bake()`: {jobs} worker processes, spawned (Blender's UI, macOS, "
    "Windows)",
    "half, jobs 1": "`bake.bake(jobs=1)`: this process, OpenEXR package",
    "half, Blender writer": "`bake.bake()` without the OpenEXR package: this process, "
    "Blender's `Image.save_render`",
    "half, CLI": "CLI, default `--jobs` = {jobs} workers",
    "float, CLI": "CLI `--float32`, default `--jobs` = {jobs} workers",
}


def run(log=print, quick=False):
    import bpy

    from ocean_gerstner import bake_pool

    frames = 12 if quick else 192
    load_start = os.getloadavg()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        rounds = 1 if quick else 3
        theirs, ours = [], {key: [] for key in ROWS}
        for i in range(rounds):  # alternate, so load from other processes falls on all
            theirs.append(_blender_bake(tmp / f"blender{i}", frames))
            blend, obj, scene = _our_scene(tmp)
            scene.render.fps = FPS
            scene.frame_start, scene.frame_end = 1, frames
            bpy.ops.wm.save_mainfile()
            for precision in ("half", "float"):
                ours[precision].append(
                    _our_bake(obj, scene, tmp / f"{precision}{i}", precision, frames)
                )
                ours[f"{precision}, CLI"].append(
                    _our_cli(blend, tmp / f"cli-{precision}{i}", frames, precision)
                )
            ours["half, spawned"].append(
                _our_bake(obj, scene, tmp / f"spawned{i}", "half", frames, spawned=True)
            )
            ours["half, jobs 1"].append(
                _our_bake(obj, scene, tmp / f"one{i}", "half", frames, jobs=1)
            )
            ours["half, Blender writer"].append(
                _our_bake(obj, scene, tmp / f"blw{i}", "half", frames, blender_writer=True)
            )
        live_ms = _live_playback_ms(scene, frames) * 1e3
        from ocean_gerstner.blender import bake, playback

        bake.bake(obj, scene, (1, frames), None, "half")
        playback.use_baked(obj, scene)
        bpy.ops.wm.save_as_mainfile(filepath=str(blend))
        proc = subprocess.run(
            [sys.executable, "-c", PLAYBACK, str(blend), str(frames)],
            capture_output=True,
            text=True,
            timeout=600,
            env=dict(os.environ, PYTHONPATH=""),
        )
        stock = [ln for ln in proc.stdout.splitlines() if ln.startswith("MS ")]
        stock_ms = float(stock[0].split()[1]) if stock else None

    def median(rows):
        """Each number's median over the rounds (the rest are equal in every round)."""
        out = dict(rows[0])
        for key in ("fps", "cores", "bytes_per_frame"):
            out[key] = statistics.median(r[key] for r in rows)
        out["ratios"] = [o["fps"] / b["fps"] for o, b in zip(rows, theirs, strict=True)]
        return out

    result = {
        "frames": frames,
        "rounds": rounds,
        "jobs": bake_pool.default_jobs(),
        "default": "forked (Linux without a UI)" if bake._fork_workers() else "spawned",
        "blender": median(theirs),
        "ours": {key: median(rows) for key, rows in ours.items()},
        "live_ms": live_ms,
        "stock_baked_ms": stock_ms,
        "stock_error": None if stock else proc.stderr[-500:],
        "load": (load_start, os.getloadavg()),
    }
    log(table(result))
    return result


def table(r):
    b = r["blender"]
    lines = [
        f"{r['frames']} frames of a {N}² grid (200 m, JONSWAP 10 m/s, choppiness 1): "
        "displacement, normals, foam, both seas at t = frame / 24 s. Medians of "
        f"{r['rounds']} alternating rounds; × = ratio of the medians to Blender's frames/s "
        "(per-round ratios in brackets). Blender's bake runs in its job thread (its FFTs on its "
        "task pool; it always writes half float RGBA); ours as the row says (`bake.bake()` is "
        "timed from this process like Blender's operator, its workers' CPU included; the CLI "
        "rows include the process's start-up and .blend loading). Cores = CPU time / wall "
        "time; CPU ms / frame = cores / frames/s. Load average (1, 5, 15 min) at the start "
        + ", ".join(f"{x:.2f}" for x in r["load"][0])
        + ", at the end "
        + ", ".join(f"{x:.2f}" for x in r["load"][1])
        + " (other jobs share the 2 cores). The seas differ (Blender "
        "normalises its heights), so bytes per frame compare files of like content, not equal "
        "pixels.",
        "",
        "| bake | runs as | grid | EXR channels | files / frame | frames/s | cores | "
        "CPU ms / frame | MB / frame |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
        f"| Blender `ocean_bake` | 1 job thread | {b['side']}² | {'/'.join(b['types'])} | "
        f"{b['files_per_frame']} | {b['fps']:.1f} | {b['cores']:.2f} | "
        f"{b['cores'] / b['fps'] * 1e3:.0f} | {b['bytes_per_frame'] / 1e6:.3f} |",
    ]
    for key, o in r["ours"].items():
        ratios = ", ".join(f"{x:.2f}" for x in o["ratios"])
        runs_as = ROWS[key].format(jobs=r["jobs"], default=r["default"])
        lines.append(
            f"| ocean_gerstner, {key.split(',')[0]} | {runs_as} | "
            f"{o['side']}² | {'/'.join(o['types'])} | {o['files_per_frame']} | "
            f"{o['fps']:.1f} ({o['fps'] / b['fps']:.2f}× [{ratios}]) | {o['cores']:.2f} | "
            f"{o['cores'] / o['fps'] * 1e3:.0f} | {o['bytes_per_frame'] / 1e6:.3f} |"
        )
    stock = r["stock_baked_ms"]
    lines += [
        "",
        f"Playback (`frame_set`, median): live add-on {r['live_ms']:.2f} ms; the half-float bake "
        "in stock Blender (a fresh process that never imports the add-on) "
        + (f"{stock:.2f} ms." if stock is not None else f"failed: {r['stock_error']}"),
    ]
    return "\n".join(lines)


if __name__ == "__main__":
    run(quick="--quick" in sys.argv)
