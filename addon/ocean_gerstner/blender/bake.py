"""Bake an ocean's per-frame fields to OpenEXR image sequences that stock Blender plays back.

Per frame and field: `<dir>/<field>_c<k>_####.exr` with `<dir>` = `//ocean_bake/<object>/`
beside the .blend (k = cascade index: 0, one tile; FFT Cascades bake one displacement and one
slope image per cascade instead, cascade_bake.py). Fields are those the scene uses:
displacement xyz, the unit normal with the foam (with persistence) in the same file (CHANNELS)
and, with a floor showing them, caustics. A tiled model (FFT) whose vertices sit on its nodes
bakes its periodic tile ([x, y] = node (x·L/N, y·L/N)); other meshes and models bake the vertex
grid ([i, j] = vertex i·n + j). `bake.json` records the parameters, frame range, fps, fields,
cascades and a checksum of everything the pixels depend on; a bake whose checksum differs from
the current settings is stale.

The EXR writer is exr_writer.py's (why there: its own encoder, the OpenEXR package's deflate),
and the frames are split over worker processes (bake_pool.py) that never import bpy. Without
the package the bake runs in this process with Blender's own image API:
`Image.save_render(path, scene=<private scene>)` with that scene's `render.image_settings`
(OPEN_EXR, colour depth "16" (half, the default) or "32", ZIP, RGB), which sets depth and codec
per call, writes no time stamp and writes Non-Color float pixels unchanged; a private scene
keeps the user's render settings untouched.
Blender decodes the same pixels from both writers.

Every file is written to a temporary name in the same folder and renamed into place, so a
killed bake leaves complete frames and no half-written EXR; a re-run skips complete frames.
"""

import hashlib
import json
import math
import os
import pathlib
import sys

import bpy
import numpy as np

from .. import bake_frames, bake_pool, exr_writer, translate
from ..bake_files import (
    BakeError,
    atomic_write_text,
    frame_entries,
    missing_frames,
    remove_orphans,
    temporary,
)
from ..core import GridSampler, cascades, fft_ocean
from . import cascade_bake, floor, sun
from . import mesh as ocean_mesh

BAKE_ROOT = "//ocean_bake"
MANIFEST = "bake.json"
FORMAT_VERSION = 1
DEPTHS = {"half": "16", "float": "32"}
# Frames a worker process must have before the default splits a bake: one costs about as much
# as a worker's start (a fresh Python importing numpy and the engine, about 0.3 s).
FRAMES_PER_WORKER = 16
# What the R, G, B of each file hold (bake_frames.normal_file), recorded in the manifest.
CHANNELS = {
    "displacement": "x, y, z offset from the rest position (m)",
    "normal": "unit normal in octahedral coordinates u, v (n / (|x| + |y| + |z|), the lower "
    "hemisphere folded onto the corners); foam in [0, 1] (0 without foam)",
    "caustics": "caustic intensity on the floor (grey)",
}
_WRITER_SCENE = "ocean_gerstner bake writer"
_IMAGE = "ocean_gerstner bake buffer"


def default_dir(obj):
    """The bake folder of `obj` beside the saved .blend, as a Blender relative path."""
    return f"{BAKE_ROOT}/{bpy.path.clean_name(obj.name)}"


def resolve_dir(path):
    """Absolute folder of a bake path (Blender-relative "//" needs a saved .blend)."""
    if path.startswith("//") and not bpy.data.filepath:
        raise BakeError(f"bake folder {path!r} is relative to the .blend: save the file first")
    return pathlib.Path(bpy.path.abspath(path))


def fps_of(scene):
    return scene.render.fps / scene.render.fps_base


class Plan:
    """What a bake of `obj` holds: the engine, the fields, the image size and the checksum of
    everything the pixels depend on. Built from the current settings (render detail)."""

    def __init__(self, obj, scene, precision="half"):
        if precision not in DEPTHS:
            raise BakeError(f"precision = {precision!r} is not one of {', '.join(DEPTHS)}")
        s = obj.ocean_gerstner
        self.obj, self.scene, self.precision = obj, scene, precision
        self.fps = fps_of(scene)
        translate.check_loop(s, self.fps)
        self.model = translate.model_of(s)
        self.detail = translate.engine_detail(s, render=True)
        self.n = translate.vertex_count(s, render=True)
        self.foam = translate.foam_settings(s)
        # a textured model's floor shows no caustics (the live updater computes none for it)
        self.caustics = floor.caustics_wanted(obj, rendering=True) and not self.model.textured
        self.sun = tuple(sun.scene_sun(scene)) if self.caustics else None
        self.fields = ("displacement", "normal") + ("caustics",) * self.caustics
        if self.model.textured:  # images per cascade, no mesh (blender/cascade_bake.py)
            self.fields = cascade_bake.FIELDS
        # A tile bake plays back exactly only where the vertices sit on the tile's nodes (the
        # live mesh is the Fourier sum at its vertices, between nodes too): else the vertex grid.
        rest = ocean_mesh.rest_xy(s.size, self.n)
        self.tiled = (
            self.model.tiled
            and GridSampler(
                rest, self.detail.params.tile_size, self.detail.params.resolution
            ).on_grid
        )
        self.resolution = self.detail.params.resolution if self.tiled else self.n
        # the manifest's "fields", "cascades", "detail" and "channels"
        self.layout = {
            "fields": list(self.fields),
            "cascades": [
                {
                    "index": 0,
                    "resolution": self.resolution,
                    "tiled": self.tiled,
                    # metres of object space one image spans, and where its pixel 0 rests
                    "period": self.period,
                    "origin": self.origin,
                }
            ],
            "detail": None,
        }
        if self.model.textured:
            self.layout.update(cascade_bake.layout(self))
        else:
            self.layout["channels"] = {f: CHANNELS[f] for f in self.fields}
        # (field, cascade) of each file of a frame
        self.entries = [(field, c) for field, c, _ in frame_entries(self.layout)]
        self.loop_frames = _loop_frames(s, self.fps)
        settings = {
            "format": FORMAT_VERSION,
            "engine": repr(self.model.key(self.detail, s.steepness)),
            "fields": self.fields,
            "foam": self.foam,
            "caustics": (s.floor_depth, self.sun) if self.caustics else None,
            "size": s.size,
            "vertices": self.n,
            "time": (s.time_offset, s.time_speed, self.fps),
            "precision": precision,
        }
        if self.model.textured:  # a bake made before the detail images is stale
            settings["files"] = self.entries
        else:  # and one made before the normal file held octahedral normals and the foam
            settings["channels"] = CHANNELS
        text = json.dumps(settings, sort_keys=True, default=repr)
        self.checksum = hashlib.sha256(text.encode()).hexdigest()
        self.parameters = {
            "model": self.model.name,
            "ocean": self.detail.params.to_dict() if self.detail.params else None,
            "steepness": s.steepness,
            "size": s.size,
            "vertices": self.n,
            "time_offset": s.time_offset,
            "time_speed": s.time_speed,
        }

    def job(self, out, frames):
        """The bpy-free description of writing `frames` into the folder `out`."""
        s = self.obj.ocean_gerstner
        caustics = None
        if self.caustics:
            caustics = (s.floor_depth, floor.local_sun(self.obj, self.sun), s.tile_size)
        return bake_frames.Job(
            model=self.model,
            detail=self.detail,
            steepness=s.steepness,
            fields=tuple(self.fields),
            tiled=self.tiled,
            n=self.n,
            size=s.size,
            foam=self.foam,
            caustics=caustics,
            out=str(out),
            frames=list(frames),
            times=[translate.ocean_time(frame, self.fps, s) for frame in frames],
        )

    def manifest(self, frames, folder):
        manifest = {
            "format": FORMAT_VERSION,
            "object": self.obj.name,
            "folder": folder,
            "checksum": self.checksum,
            "parameters": self.parameters,
            "frames": list(frames),
            "fps": self.fps,
            "loop_frames": self.loop_frames,
            **self.layout,
            "precision": self.precision,
            "files": "{field}_c{cascade}_{frame:04d}.exr",
        }
        return manifest

    @property
    def period(self):
        s = self.obj.ocean_gerstner
        return s.tile_size if self.tiled else s.size * self.n / (self.n - 1)

    @property
    def origin(self):
        half = 0.5 * self.obj.ocean_gerstner.size
        return [0.0, 0.0] if self.tiled else [-half, -half]


def _loop_frames(s, fps):
    """The loop period in whole scene frames, or 0 (no loop, or not a whole number of frames)."""
    if not (s.loop_period and s.time_speed):
        return 0
    frames = s.loop_period * fps / abs(s.time_speed)
    return round(frames) if abs(frames - round(frames)) < 1e-4 else 0


def read_manifest(folder):
    """The manifest in `folder` (a dict), or None when there is none; BakeError naming the file
    when it cannot be read."""
    path = pathlib.Path(folder) / MANIFEST
    if not path.exists():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or "checksum" not in data or "frames" not in data:
            raise ValueError("not an ocean_gerstner bake manifest")
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise BakeError(f"bake manifest {str(path)!r} cannot be read: {exc}") from exc
    return data


def _worker_bytes(plan):
    """An upper bound of one bake worker's engine: its FFT tiles' tables and fields
    (fft_ocean.estimate_memory), every cascade at the larger of its grids."""
    params = plan.detail.params
    if params is None:  # a fixed wave set (the report's): a few waves, no tile
        return 0
    tiles = getattr(plan.detail, "count", 1)
    return tiles * fft_ocean.estimate_memory(max(params.resolution, cascades.DEFAULT_RESOLUTION))


def chunk_frames(frames, chunk):
    """The frames of chunk (i, n), 1 ≤ i ≤ n: the i-th of n contiguous, near-equal blocks."""
    first, last = frames
    i, n = chunk
    if not (isinstance(i, int) and isinstance(n, int) and 1 <= i <= n):
        raise BakeError(f"chunk = {i}/{n} must be I/N with 1 <= I <= N")
    return [int(f) for f in np.array_split(np.arange(first, last + 1), n)[i - 1]]


class _Writer:
    """Float images (one per size) and a private scene whose image settings write them as EXR."""

    def __init__(self, precision):
        self.scene = bpy.data.scenes.new(_WRITER_SCENE)
        settings = self.scene.render.image_settings
        settings.file_format = "OPEN_EXR"
        settings.color_mode = "RGB"
        settings.color_depth = DEPTHS[precision]
        settings.exr_codec = "ZIP"
        self._images = {}  # resolution -> (image, RGBA buffer)

    def _buffer(self, resolution):
        if resolution not in self._images:
            image = bpy.data.images.new(
                _IMAGE, resolution, resolution, alpha=False, float_buffer=True
            )
            image.colorspace_settings.name = "Non-Color"
            rgba = np.ones((resolution, resolution, 4), dtype=np.float32)
            self._images[resolution] = image, rgba
        return self._images[resolution]

    def write(self, path, values):
        """Write the (R, R) or (R, R, 3) field `values` (indexed [x, y]) to `path` through a
        temporary file in the same folder."""
        v = np.asarray(values, dtype=np.float32)
        image, rgba = self._buffer(v.shape[0])
        # Blender stores rows of constant y, x fastest; an (R, R, 4) field keeps its alpha.
        four = v.ndim == 3 and v.shape[2] == 4
        self.scene.render.image_settings.color_mode = "RGBA" if four else "RGB"
        rgba[..., : 4 if four else 3] = v.transpose(1, 0, 2) if v.ndim == 3 else v.T[..., None]
        image.pixels.foreach_set(rgba.ravel())
        tmp = temporary(path)
        try:
            save_image(image, tmp, self.scene)
            if not tmp.is_file() or tmp.stat().st_size == 0:
                raise OSError(f"Blender wrote no file at {str(tmp)!r}")
            os.replace(tmp, path)
        except (OSError, RuntimeError) as exc:
            raise BakeError(f"could not write {str(path)!r}: {exc}") from exc
        finally:
            tmp.unlink(missing_ok=True)

    def close(self):
        for image, _ in self._images.values():
            bpy.data.images.remove(image)
        bpy.data.scenes.remove(self.scene)


def save_image(image, path, scene):
    """The one call that writes an EXR (tests replace it to simulate a full disk)."""
    image.save_render(str(path), scene=scene)


def prepare(obj, scene, frames=None, folder=None, precision="half", overwrite=False):
    """Check a bake of `obj` over `frames` (first, last) (default the scene's range) into
    `folder` (default default_dir(obj)) and write its manifest. A folder holding a bake of
    other settings is refused unless `overwrite` (then its frames are deleted). Returns
    (plan, absolute folder, manifest)."""
    if not obj.ocean_gerstner.is_ocean:
        raise BakeError(f"object {obj.name!r} is not an ocean")
    start, end = scene.frame_start, scene.frame_end
    first, last = frames if frames is not None else (start, end)
    if not (start <= first <= last <= end):
        raise BakeError(f"frames = {first}-{last} is outside the scene's frame range {start}-{end}")
    plan = Plan(obj, scene, precision)
    folder = folder or default_dir(obj)
    out = resolve_dir(folder)
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = temporary(out / "probe")
        probe.write_bytes(b"")
        probe.unlink()
        remove_orphans(out)
    except OSError as exc:
        raise BakeError(f"bake folder {str(out)!r} is not writable: {exc}") from exc
    old = read_manifest(out)
    if old is not None and old["checksum"] != plan.checksum:
        if not overwrite:
            raise BakeError(
                f"{str(out / MANIFEST)!r} holds a bake of other settings (checksum "
                f"{old['checksum'][:12]}, now {plan.checksum[:12]}): re-bake to replace it"
            )
        for path in out.glob("*_c*_*.exr"):
            path.unlink()
    manifest = plan.manifest((first, last), folder)
    atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))
    return plan, out, manifest


def _fork_workers():
    """Whether bake workers are forked from this process (bake_pool.py): on Linux, in Blender
    without its UI (`blender -b`, the CLI, a farm node). A window's GPU contexts and
    window-system threads are not copied into workers, and elsewhere fork is unsafe (macOS) or
    missing (Windows)."""
    return sys.platform == "linux" and bpy.app.background


def bake(
    obj,
    scene,
    frames=None,
    folder=None,
    precision="half",
    chunk=(1, 1),
    overwrite=False,
    progress=None,
    jobs=None,
):
    """prepare(), then write chunk (i, n)'s frames, skipping complete ones, with `jobs` worker
    processes (default: one per core, each with at least FRAMES_PER_WORKER frames; 1 = in this
    process; fewer where their engines together would pass fft_ocean.DEFAULT_MEMORY_BUDGET).
    `progress(done, total, frame)` is called here after each frame written. Returns the
    manifest. The files are the same bytes however the frames were split."""
    plan, out, manifest = prepare(obj, scene, frames, folder, precision, overwrite)
    todo = missing_frames(out, plan.entries, chunk_frames(manifest["frames"], chunk))
    if not todo:
        return manifest
    job = plan.job(out, todo)
    if jobs is None:
        jobs = min(bake_pool.default_jobs(), math.ceil(len(todo) / FRAMES_PER_WORKER))
    # every worker builds its own engine: together they stay within one engine's budget
    jobs = max(1, min(jobs, fft_ocean.DEFAULT_MEMORY_BUDGET // max(_worker_bytes(plan), 1)))
    if not exr_writer.available():  # the add-on run without its wheels: Blender writes
        writer = _Writer(precision)
        try:
            bake_frames.run(job, writer.write, progress)
        finally:
            writer.close()
    elif jobs > 1:
        bake_pool.run(job, precision, jobs, progress, fork=_fork_workers())
    else:
        bake_frames.run(
            job, lambda path, values: exr_writer.write(path, values, precision), progress
        )
    return manifest
