"""`python -m ocean_gerstner bake`: bake oceans to OpenEXR sequences (blender/bake.py).

    python -m ocean_gerstner bake --blend scene.blend [--object Ocean] [--frames 1-100]
        [--float32] [--jobs 4] [--chunk 2/4] [--force]

Files go to //ocean_bake/<object>/ beside the .blend (or --out DIR). --jobs N writes the frames
with N worker processes (default one per core, bake_pool.py); --chunk I/N bakes only the I-th
of N contiguous blocks of the range (farm tasks). A re-run skips complete frames. Only the
standard library is imported at module level.
"""

import argparse
import pathlib
import re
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
    b.add_argument(
        "--jobs", type=_jobs, help="worker processes to split frames over (default: one per core)"
    )
    b.add_argument("--chunk", type=_chunk, help="bake only chunk I of N of the range")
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


def _progress(name):
    start = time.perf_counter()

    def report(done, total, frame):
        rate = done / max(time.perf_counter() - start, 1e-9)
        print(f"{name}: frame {done}/{total} (frame {frame}) {rate:.2f} frames/s", flush=True)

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
        bake.bake(
            obj,
            scene,
            args.frames,
            _folder(args, obj, len(oceans)),
            precision,
            args.chunk or (1, 1),
            args.force,
            progress=_progress(obj.name),
            jobs=args.jobs,
        )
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
