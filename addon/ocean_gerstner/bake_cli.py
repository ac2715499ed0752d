"""`python -m ocean_gerstner bake`: bake oceans to OpenEXR sequences (blender/bake.py).

    python -m ocean_gerstner bake --blend scene.blend [--object Ocean] [--frames 1-100]
        [--float32] [--jobs 4 | --chunk 2/4] [--force]

Files go to //ocean_bake/<object>/ beside the .blend (or --out DIR). --jobs N splits the range
into N chunks baked by N processes (this one and N − 1 started for it; default one per core);
--chunk I/N bakes one of them (farm tasks). A re-run skips complete frames. Only the standard
library is imported at module level.
"""

import argparse
import os
import pathlib
import re
import subprocess
import sys
import time


def _chunk(text):
    m = re.fullmatch(r"\s*(\d+)\s*/\s*(\d+)\s*", text)
    if not m or not 1 <= int(m.group(1)) <= int(m.group(2)):
        raise argparse.ArgumentTypeError(f"chunk = {text!r} must be I/N with 1 <= I <= N")
    return int(m.group(1)), int(m.group(2))


def _jobs(text):
    if not text.isdigit() or not 1 <= int(text) <= 64:
        raise argparse.ArgumentTypeError(f"jobs = {text!r} must be an integer in [1, 64]")
    return int(text)


def add_parser(sub, frames_type):
    b = sub.add_parser("bake", help="bake oceans of a .blend or preset scene to OpenEXR")
    source = b.add_mutually_exclusive_group(required=True)
    source.add_argument("--blend", type=pathlib.Path, help="the .blend whose oceans to bake")
    source.add_argument("--preset", help="bake a preset scene instead (needs --out)")
    b.add_argument("--object", action="append", help="ocean object to bake (default: all)")
    b.add_argument("--frames", type=frames_type, help="frame range A-B (default the scene's)")
    b.add_argument("--float32", action="store_true", help="full float EXRs (default half float)")
    b.add_argument("--out", help="bake folder (default //ocean_bake/<object> beside the .blend)")
    parallel = b.add_mutually_exclusive_group()
    parallel.add_argument(
        "--jobs", type=_jobs, help="processes to split frames over (default: one per core)"
    )
    parallel.add_argument("--chunk", type=_chunk, help="bake only chunk I of N of the range")
    b.add_argument("--force", action="store_true", help="replace a bake made with other settings")


def _oceans(scene, names):
    from .blender.oceans import ocean_objects

    oceans = ocean_objects(scene)
    if not names:
        if not oceans:
            raise ValueError("the scene has no ocean to bake")
        return oceans
    by_name = {o.name: o for o in oceans}
    missing = [n for n in names if n not in by_name]
    if missing:
        known = ", ".join(by_name) or "none"
        raise ValueError(f"object = {', '.join(missing)}: no such ocean (oceans: {known})")
    return [by_name[n] for n in names]


def _folder(args, obj, count):
    if args.out is None:
        return None
    return args.out if count == 1 else str(pathlib.Path(args.out) / obj.name)


def _self_command():
    """How to start this command again in a fresh process: Blender's own binary under a real
    Blender (blender -b -c), else this Python with -m."""
    import bpy

    binary = bpy.app.binary_path
    if binary and pathlib.Path(binary).name.lower().startswith("blender"):
        return [binary, "-b", "-c", "ocean_gerstner"]
    return [sys.executable, "-m", "ocean_gerstner"]


def default_jobs():
    """One process per core this process may run on: Blender's EXR writer holds Python's GIL,
    so processes, not threads, are what spread a bake over cores."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


def _progress(name):
    start = time.perf_counter()

    def report(done, total, frame):
        rate = done / max(time.perf_counter() - start, 1e-9)
        print(f"{name}: frame {done}/{total} (frame {frame}) {rate:.2f} frames/s", flush=True)

    return report


def _overall_progress(name, out, fields, cascades, frames):
    """A callable printing how many of `frames` are complete on disk (every process's work),
    when that has changed, and the rate since it was made."""
    from .blender import bake

    start = time.perf_counter()
    before = shown = len(frames) - len(bake.missing_frames(out, fields, cascades, frames))

    def report(*_):
        nonlocal shown
        done = len(frames) - len(bake.missing_frames(out, fields, cascades, frames))
        if done != shown:
            shown = done
            rate = (done - before) / max(time.perf_counter() - start, 1e-9)
            print(f"{name}: frame {done}/{len(frames)} {rate:.2f} frames/s", flush=True)

    return report


def run(args, open_blend, build_preset_scene):
    """The bake command; returns the exit code."""
    from .blender import bake

    if args.preset is not None and args.out is None:
        raise ValueError("--preset scenes have no .blend to bake beside: give --out DIR")
    if args.preset is not None:
        scene = build_preset_scene(args.preset)
    else:
        scene = open_blend(args.blend)
    precision = "float" if args.float32 else "half"
    oceans = _oceans(scene, args.object)
    start = time.perf_counter()
    for obj in oceans:
        folder = _folder(args, obj, len(oceans))
        if args.chunk is not None:
            bake.bake(
                obj,
                scene,
                args.frames,
                folder,
                precision,
                args.chunk,
                args.force,
                progress=_progress(obj.name),
            )
            continue
        # The manifest (and any --force clean-up) once, then chunk 1 here, the others each in a
        # process of its own, started first so that they load while this one bakes.
        _plan, out, manifest = bake.prepare(obj, scene, args.frames, folder, precision, args.force)
        first, last = manifest["frames"]
        jobs = min(args.jobs or default_jobs(), last - first + 1)
        base = _self_command() + ["bake", "--object", obj.name, "--frames", f"{first}-{last}"]
        base += ["--blend", str(args.blend)] if args.blend else ["--preset", args.preset]
        # the folder as given here, so that every process writes the same manifest
        base += (["--out", folder] if folder else []) + (["--float32"] if args.float32 else [])
        procs = [
            subprocess.Popen(base + ["--chunk", f"{i}/{jobs}"], stdout=subprocess.DEVNULL)
            for i in range(2, jobs + 1)
        ]
        cascades = [c["index"] for c in manifest["cascades"]]
        report = _overall_progress(
            obj.name, out, manifest["fields"], cascades, range(first, last + 1)
        )
        try:
            bake.bake(obj, scene, (first, last), folder, precision, (1, jobs), progress=report)
            while any(p.poll() is None for p in procs):
                time.sleep(0.2)
                report()
        finally:
            codes = [p.wait() for p in procs]
        report()
        if any(codes):
            raise RuntimeError(f"{obj.name}: chunk processes exited with {codes}")
    elapsed = time.perf_counter() - start
    print(f"baked {len(oceans)} ocean(s) in {elapsed:.1f} s", flush=True)
    return 0


def check_baked(scene, switch=False):
    """BakeError naming the file or the stale bake of any ocean of `scene` playing a bake; with
    `switch`, every ocean is switched to its bake first."""
    from .blender import playback
    from .blender.oceans import ocean_objects

    for obj in ocean_objects(scene):
        if switch:
            playback.use_baked(obj, scene)
        elif obj.ocean_gerstner.playback == "BAKED":
            playback.check(obj, scene)
