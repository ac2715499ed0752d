"""Baking against Blender's own Ocean bake, and baked playback against the live add-on.

In one bpy process: Blender's `bpy.ops.object.ocean_bake` (an OCEAN modifier, resolution r,
grid r² per side: displacement, normals and foam, its EXR files) and our bake of the same
fields on the same 256² tile (`blender/bake.py`, half and full float), frames/s over the same
frame count and bytes per frame on disk. Blender's bake runs as a job thread: it is timed from
the operator call until its last file exists and has stopped growing. Then playback:
`frame_set` of the baked ocean in a fresh bpy process that never imports the add-on (Geometry
Nodes reading the sequences) against the live add-on's in this one.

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


def _blender_bake(folder, frames):
    import bpy

    bpy.ops.wm.read_factory_settings(use_empty=True)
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
    want = 3 * frames
    t0 = time.perf_counter()
    bpy.ops.object.ocean_bake(modifier="Ocean")
    last = None
    while True:  # the job thread writes the files; done when all exist and stop growing
        files = glob.glob(str(folder / "*.exr"))
        sizes = sum(os.path.getsize(f) for f in files)
        if len(files) >= want and sizes == last:
            break
        last = sizes if len(files) >= want else None
        time.sleep(0.005)
    elapsed = time.perf_counter() - t0
    files = sorted(files)
    return {
        "fps": frames / elapsed,
        "bytes_per_frame": sizes / frames,
        "files_per_frame": len(files) // frames,
        "types": sorted(set(exr_channel_types(files[0]).values())),
        "side": N,
    }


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


def _our_bake(obj, scene, folder, precision, frames):
    from ocean_gerstner.blender import bake

    t0 = time.perf_counter()
    manifest = bake.bake(obj, scene, (1, frames), str(folder), precision)
    elapsed = time.perf_counter() - t0
    files = sorted(folder.glob("*.exr"))
    return {
        "fps": frames / elapsed,
        "bytes_per_frame": sum(f.stat().st_size for f in files) / frames,
        "files_per_frame": len(files) // frames,
        "types": sorted(set(exr_channel_types(files[0]).values())),
        "side": manifest["cascades"][0]["resolution"],
    }


def _our_jobs(blend, folder, frames, jobs):
    """Our CLI bake with --jobs (process start-up and .blend loading included)."""
    args = ["-m", "ocean_gerstner", "bake", "--blend", str(blend), "--frames", f"1-{frames}"]
    args += ["--out", str(folder), "--jobs", str(jobs)]
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, *args], capture_output=True, text=True, timeout=900)
    elapsed = time.perf_counter() - t0
    if proc.returncode:
        raise RuntimeError(proc.stderr[-1000:])
    files = sorted(folder.glob("*.exr"))
    return {
        "fps": frames / elapsed,
        "bytes_per_frame": sum(f.stat().st_size for f in files) / frames,
        "files_per_frame": len(files) // frames,
        "types": sorted(set(exr_channel_types(files[0]).values())),
        "side": N,
    }


def _live_playback_ms(scene, frames):
    times = []
    for frame in range(1, frames + 1):
        t0 = time.perf_counter()
        scene.frame_set(frame)
        times.append(time.perf_counter() - t0)
    return statistics.median(times[2:])


def run(log=print, quick=False):
    import bpy

    frames = 12 if quick else 192
    with tempfile.TemporaryDirectory() as tmp:
        tmp = pathlib.Path(tmp)
        rounds = 1 if quick else 3
        theirs, ours, jobs = [], {"half": [], "float": []}, []
        for i in range(rounds):  # alternate, so load from other processes falls on both
            theirs.append(_blender_bake(tmp / f"blender{i}", frames))
            blend, obj, scene = _our_scene(tmp)
            scene.frame_start, scene.frame_end = 1, frames
            bpy.ops.wm.save_mainfile()
            for precision in ("half", "float"):
                ours[precision].append(
                    _our_bake(obj, scene, tmp / f"{precision}{i}", precision, frames)
                )
            jobs.append(_our_jobs(blend, tmp / f"jobs{i}", frames, 2))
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

    def best(rows):
        return max(rows, key=lambda r: r["fps"])

    result = {
        "frames": frames,
        "blender": best(theirs),
        "ours": {p: best(rows) for p, rows in ours.items()} | {"half, --jobs 2": best(jobs)},
        "live_ms": live_ms,
        "stock_baked_ms": stock_ms,
        "stock_error": None if stock else proc.stderr[-500:],
    }
    log(table(result))
    return result


def table(r):
    b = r["blender"]
    lines = [
        f"{r['frames']} frames of a {N}² grid (200 m, JONSWAP 10 m/s, choppiness 1): "
        "displacement, normals, foam. Best of the rounds (alternating). Blender's bake runs in "
        "its job thread; ours in this process, and with `--jobs 2` as two CLI processes "
        "(their start-up and .blend loading included). The seas differ (Blender normalises "
        "its heights), so bytes per frame compare files of like content, not equal pixels.",
        "",
        "| bake | grid | EXR channels | files / frame | frames/s | MB / frame |",
        "| --- | --- | --- | --- | --- | --- |",
        f"| Blender `ocean_bake` | {b['side']}² | {'/'.join(b['types'])} | "
        f"{b['files_per_frame']} | {b['fps']:.1f} | {b['bytes_per_frame'] / 1e6:.3f} |",
    ]
    for precision, o in r["ours"].items():
        lines.append(
            f"| ocean_gerstner, {precision} | {o['side']}² | {'/'.join(o['types'])} | "
            f"{o['files_per_frame']} | {o['fps']:.1f} ({o['fps'] / b['fps']:.2f}×) | "
            f"{o['bytes_per_frame'] / 1e6:.3f} |"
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
