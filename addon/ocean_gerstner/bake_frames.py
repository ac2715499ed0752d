"""A bake's frames, evaluated and written without bpy: blender/bake.py describes the work as a
`Job` (plain data and core classes, picklable), then runs it in its own process or splits it
over worker processes (bake_pool.py), each of which runs `work()`.

What a frame holds, per file `bake_files.field_file(field, frame, cascade)`, images indexed
[x, y]:
- a tiled model (FFT) whose vertices sit on its nodes: the periodic tile's fields
  ([x, y] = node (x·L/N, y·L/N));
- other meshes and models: the vertex grid ([i, j] = vertex i·n + j), displacement as offsets;
- in both, one "normal" file holds the unit normal in octahedral coordinates (R, G) and the
  foam (B, 0 without foam): `normal_file()`;
- a textured model (FFT Cascades): each cascade's two images (core.cascade_images.ImageFrames,
  layout in blender/cascade_bake.py).
"""

import concurrent.futures
import dataclasses
import pathlib
import pickle
import sys

import numpy as np

from . import bake_files
from .core import caustics
from .core.cascade_images import ImageFrames
from .core.sampling import rest_xy


@dataclasses.dataclass
class Job:
    model: type  # a core.models.WaveModel subclass
    detail: object  # its choose_detail() result
    steepness: float
    fields: tuple  # file fields, in writing order
    tiled: bool  # the tile alone (the vertices sit on its nodes)
    n: int  # vertices per side of the mesh
    size: float  # metres the mesh spans
    foam: tuple | None  # (threshold, decay) of persistent foam
    caustics: tuple | None  # (floor depth, object-space unit sun, tile size) with a floor
    out: str  # the bake folder
    frames: list  # scene frames to write
    times: list  # their ocean times (s)

    def split(self, count):
        """`count` jobs over every count-th frame: interleaved, so every worker starts at the
        beginning of the range and the frames complete roughly in order."""
        return [
            dataclasses.replace(self, frames=self.frames[i::count], times=self.times[i::count])
            for i in range(count)
            if self.frames[i::count]
        ]


def _evaluator(job):
    """t -> [(field, cascade, values)] of one frame, fresh arrays each call (the next frame is
    evaluated while the last one is written)."""
    engine = job.model(job.detail, job.steepness)
    if job.model.textured:
        frames = ImageFrames(engine.ocean)
        detail = bool(engine.ocean.detail.levels)

        def images(t):
            out = [
                (field, c, np.array(pixels.transpose(1, 0, 2)))  # [x, y]
                for c, pair in enumerate(frames(t))
                for field, pixels in zip(job.fields, pair, strict=True)
            ]
            if detail:
                out.append((bake_files.DETAIL, 0, np.array(frames.detail.transpose(1, 0, 2))))
            return out

        return images
    with_caustics = job.caustics is not None
    if job.tiled:  # the tile alone: no mesh evaluated only to be reordered into it
        history = None if job.foam is None else engine.tile_foam_history(*job.foam)

        def evaluate(t):
            return {"tile": engine.tile(t, history, jacobian=with_caustics)}

        def grid(result):
            return result["tile"]
    else:
        rest = rest_xy(job.size, job.n)
        prepared = engine.prepare(rest)
        history = None if job.foam is None else engine.foam_history(prepared, *job.foam)
        rest32 = np.zeros((len(rest), 3), np.float32)
        rest32[:, :2] = rest

        def evaluate(t):
            # FFT caustics come from the tile even where the mesh is off its nodes
            result = engine.evaluate(
                prepared, t, history, jacobian=with_caustics, tile=with_caustics
            )
            if "displacement" not in result:  # the model gave positions: the bake stores offsets
                result["displacement"] = np.subtract(result.pop("position"), rest32)
            return result

        def grid(result):  # [i, j] = vertex i·n + j
            shape = (job.n, job.n)
            return {
                k: v.reshape(shape + v.shape[1:])
                for k, v in result.items()
                if isinstance(v, np.ndarray)
            }

    def fields(t):
        result = evaluate(t)
        values = grid(result)
        if with_caustics:
            depth, sun, tile_size = job.caustics
            values["caustics"] = caustics.frame_field(
                result, job.n, tile_size, job.size, depth, sun
            )[0]
        values["normal"] = normal_file(values["normal"], values.get("foam"))
        return [(field, 0, values[field]) for field in job.fields]

    return fields


def normal_file(normal, foam=None):
    """The "normal" file's (..., 3) pixels, so a frame is two files, not three: in R, G the unit
    normals (..., 3) in octahedral coordinates (Meyer et al. 2010, "On floating-point normal
    vectors"), n / (|x| + |y| + |z|), the upper hemisphere on the diamond |u| + |v| <= 1 and the
    lower one folded onto the corners; in B the foam (0 without foam). Two channels keep a
    folded crest's downward normal (z from x and y alone would lose its sign), and store in
    233 kB per 256² half image what x, y, z store in 308 kB (z near 1 compresses badly)."""
    n = np.asarray(normal, dtype=np.float32)
    out = np.empty(n.shape[:-1] + (3,), dtype=np.float32)
    a = np.abs(n)
    s = np.add(a[..., 0], a[..., 1])
    s += a[..., 2]
    np.divide(n[..., 0], s, out=out[..., 0])
    np.divide(n[..., 1], s, out=out[..., 1])
    lower = np.flatnonzero(n[..., 2] < 0.0)  # folded crests only: few
    if lower.size:
        flat = out.reshape(-1, 3)
        u, v = flat[lower, 0], flat[lower, 1]
        flat[lower, 0] = (1.0 - np.abs(v)) * np.where(u >= 0.0, 1.0, -1.0)
        flat[lower, 1] = (1.0 - np.abs(u)) * np.where(v >= 0.0, 1.0, -1.0)
    out[..., 2] = 0.0 if foam is None else foam
    return out


def run(job, write, progress=None, overlap=True):
    """Evaluate and write every frame of `job`: write(path, values) per file, then
    progress(done, total, frame). With `overlap` the next frame is evaluated (numpy, mostly
    outside Python's GIL) on a second thread while this one's files are written; a worker
    process, one of one per core, does one thing at a time."""
    fields = _evaluator(job)
    out = pathlib.Path(job.out)
    pool = (
        concurrent.futures.ThreadPoolExecutor(1, thread_name_prefix="ocean_gerstner_bake")
        if overlap
        else None
    )
    submit = _done_now if pool is None else pool.submit
    try:
        pending = submit(fields, job.times[0])
        for done, frame in enumerate(job.frames, 1):
            images = pending.result()
            if done < len(job.frames):
                pending = submit(fields, job.times[done])
            for field, cascade, values in images:
                write(out / bake_files.field_file(field, frame, cascade), values)
            if progress is not None:
                progress(done, len(job.frames), frame)
    finally:
        if pool is not None:
            pool.shutdown(wait=True, cancel_futures=True)


def _done_now(fn, *args):
    """fn(*args) run here, as a completed future."""
    future = concurrent.futures.Future()
    future.set_result(fn(*args))
    return future


def main():
    """A spawned bake worker (bake_pool.py): the pickled (Job, precision) on stdin, then work()."""
    job, precision = pickle.load(sys.stdin.buffer)
    sys.exit(work(job, precision))


def work(job, precision):
    """A bake worker's frames: prints each frame written on stdout, and on failure the reason on
    stderr's last line; returns the exit status (1 on failure). When the parent dies, the next
    print fails on the closed pipe and the worker stops."""
    from . import exr_writer
    from .core import fft_ocean

    fft_ocean.split_transforms(False)  # the other cores run this worker's siblings
    try:
        run(
            job,
            lambda path, values: exr_writer.write(path, values, precision),
            lambda done, total, frame: print(frame, flush=True),
            overlap=False,
        )
    except (bake_files.BakeError, MemoryError) as exc:
        print(f"{type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
        return 1
    return 0
