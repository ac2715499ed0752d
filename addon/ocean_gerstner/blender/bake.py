"""Bake an ocean's per-frame fields to OpenEXR image sequences that stock Blender plays back.

Per frame and field: `<dir>/<field>_c<k>_####.exr` with `<dir>` = `//ocean_bake/<object>/`
beside the .blend (k = cascade index: 0, one tile; FFT Cascades bake one displacement and one
slope image per cascade instead, cascade_bake.py). Fields are those the scene uses:
displacement xyz, the unit normal, foam (with persistence) and, with a floor showing them,
caustics. A tiled model (FFT) whose vertices sit on its nodes bakes its periodic tile
([x, y] = node (x·L/N, y·L/N)); other meshes and models bake the vertex grid ([i, j] = vertex
i·n + j). `bake.json` records the
parameters, frame range, fps, fields, cascades and a checksum of everything the pixels depend
on; a bake whose checksum differs from the current settings is stale.

The EXR writer is Blender's own image API: `Image.save_render(path, scene=<private scene>)`
with that scene's `render.image_settings` (OPEN_EXR, colour depth "16" (half, the default) or
"32", ZIP, RGB). Chosen over `Image.save()` because the depth and codec are set explicitly per
call instead of inherited from the image, the bytes are deterministic (no time stamp in the
header: 1 and 4 chunks give identical files) and Non-Color float pixels are written unchanged
(EXR output applies no view transform). A private scene keeps the user's render settings
untouched. Blender ignores the BW colour mode for EXR, so one-channel fields are written grey.

Every file is written to a temporary name in the same folder and renamed into place, so a
killed bake leaves complete frames and no half-written EXR; a re-run skips complete frames.
"""

import concurrent.futures
import hashlib
import json
import os
import pathlib
import socket

import bpy
import numpy as np

from .. import translate
from ..core import GridSampler
from . import cascade_bake, floor, sun
from . import mesh as ocean_mesh

BAKE_ROOT = "//ocean_bake"
MANIFEST = "bake.json"
FORMAT_VERSION = 1
DEPTHS = {"half": "16", "float": "32"}
_TMP_SUFFIX = ".partial-"
_WRITER_SCENE = "ocean_gerstner bake writer"
_IMAGE = "ocean_gerstner bake buffer"


class BakeError(ValueError):
    """A bake or a baked playback that cannot go on; the message names the file or setting."""


def field_file(field, frame, cascade=0):
    return f"{field}_c{cascade}_{frame:04d}.exr"


def frame_files(fields, cascades, frame):
    """The file names of one baked frame: every field of every cascade index."""
    return [field_file(field, frame, c) for c in cascades for field in fields]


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
        self.fields = ("displacement", "normal") + ("foam",) * (self.foam is not None)
        self.fields += ("caustics",) * self.caustics
        self.cascade_indices = (0,)
        if self.model.textured:  # images per cascade, no mesh (blender/cascade_bake.py)
            self.fields, self.cascade_indices = cascade_bake.FIELDS, range(self.detail.count)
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
            "precision": self.precision,
            "files": "{field}_c{cascade}_{frame:04d}.exr",
        }
        if self.model.textured:
            manifest.update(cascade_bake.manifest_entries(self))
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


def _temporary(path):
    """A hidden name beside `path` for this process, not ending in .exr or .json: nothing that
    reads the bake ever takes a half-written file for a frame."""
    return path.with_name(f".{path.name}{_tmp_suffix()}{os.getpid()}")


def _tmp_suffix():
    return f"{_TMP_SUFFIX}{socket.gethostname()}-"


def _remove_orphans(folder):
    """Delete temporary files of this host's bake processes that no longer run (a killed
    bake); other hosts' (a farm's shared folder) are theirs to finish."""
    suffix = _tmp_suffix()
    for tmp in folder.glob(f".*{suffix}*"):
        pid = tmp.name.rpartition(suffix)[2]
        if pid.isdigit() and not _alive(int(pid)):
            tmp.unlink(missing_ok=True)


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _atomic_write_text(path, text):
    tmp = _temporary(path)
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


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
        tmp = _temporary(path)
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
        probe = _temporary(out / "probe")
        probe.write_bytes(b"")
        probe.unlink()
        _remove_orphans(out)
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
    _atomic_write_text(out / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))
    return plan, out, manifest


def bake(
    obj,
    scene,
    frames=None,
    folder=None,
    precision="half",
    chunk=(1, 1),
    overwrite=False,
    progress=None,
):
    """prepare(), then write chunk (i, n)'s frames, skipping complete ones. `progress(done,
    total, frame)` is called after each frame written. Returns the manifest."""
    plan, out, manifest = prepare(obj, scene, frames, folder, precision, overwrite)
    todo = missing_frames(
        out, plan.fields, plan.cascade_indices, chunk_frames(manifest["frames"], chunk)
    )
    if todo:
        write = _bake_textured if plan.model.textured else _bake_frames
        write(plan, out, todo, progress)
    return manifest


def missing_frames(out, fields, cascades, frames):
    """The frames of `frames` that lack a file of one of `fields` of one of `cascades` (indices)
    in the folder `out`."""
    names = set(os.listdir(out))
    return [f for f in frames if not names.issuperset(frame_files(fields, cascades, f))]


def _bake_frames(plan, out, frames, progress):
    """Evaluate and write `frames`. The next frame is evaluated (numpy only, no bpy) on a worker
    thread while this one's EXRs are written; `Image.save_render` holds the GIL, so the two
    overlap only outside it (the CLI spreads a bake over cores with processes instead)."""
    s = plan.obj.ocean_gerstner
    engine = plan.model(plan.detail, s.steepness)
    times = [translate.ocean_time(frame, plan.fps, s) for frame in frames]
    if plan.tiled:  # the tile alone: no mesh evaluated only to be reordered into it
        history = None if plan.foam is None else engine.tile_foam_history(*plan.foam)

        def evaluate(t):
            return {"tile": engine.tile(t, history, jacobian=plan.caustics)}
    else:
        rest = ocean_mesh.rest_xy(s.size, plan.n)
        prepared = engine.prepare(rest)
        history = None if plan.foam is None else engine.foam_history(prepared, *plan.foam)
        rest32 = np.zeros((len(rest), 3), np.float32)
        rest32[:, :2] = rest

        def evaluate(t):
            # FFT caustics come from the tile even where the mesh is off its nodes
            c = plan.caustics
            result = engine.evaluate(prepared, t, history, jacobian=c, tile=c)
            if "displacement" not in result:  # the model gave positions: the bake stores offsets
                result["displacement"] = np.subtract(result.pop("position"), rest32)
            return result

    writer = _Writer(plan.precision)
    pool = concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="ocean_gerstner_bake")
    try:
        pending = pool.submit(evaluate, times[0])
        for done, frame in enumerate(frames, 1):
            result = pending.result()
            if done < len(frames):
                pending = pool.submit(evaluate, times[done])
            grid = result["tile"] if plan.tiled else _vertex_grid(result, plan.n)
            for name in plan.fields:
                if name == "caustics":
                    values = floor.caustic_field(plan.obj, plan.sun, result, plan.n)[0]
                else:
                    values = grid[name]
                writer.write(out / field_file(name, frame), values)
            if progress is not None:
                progress(done, len(frames), frame)
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        writer.close()


def _vertex_grid(result, n):
    """The mesh fields as (n, n, ...) grids, [i, j] = vertex i·n + j."""
    return {
        name: value.reshape((n, n) + value.shape[1:])
        for name, value in result.items()
        if isinstance(value, np.ndarray)
    }


def _bake_textured(plan, out, frames, progress):
    """A textured model's frames: every cascade's images (cascade_bake.Images) through the same
    writer, one frame after another."""
    images = cascade_bake.Images(plan)
    writer = _Writer(plan.precision)
    try:
        for done, frame in enumerate(frames, 1):
            for field, cascade, pixels in images(frame):
                writer.write(out / field_file(field, frame, cascade), pixels)
            if progress is not None:
                progress(done, len(frames), frame)
    finally:
        writer.close()
