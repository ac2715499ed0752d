"""A bake's frames over worker processes, one per core: plain Pythons (this interpreter,
`sys.executable`, which inside Blender is its bundled Python) that import this package but not
bpy, so each starts in a fraction of a second and none waits for another's GIL. Where the caller
allows it (Linux, Blender without its UI: blender/bake.py), workers are forked from this process
instead: they start with its imports (no 0.2-0.3 s of start-up each), touch none of Blender's
state and leave by os._exit, so nothing of the copied Blender runs in them; where the system
refuses the fork, that worker is spawned.

A worker imports this package under the name it has here (e.g. `bl_ext.user_default.
ocean_gerstner` for an installed extension) and with this process's `sys.path` (where the
extension's wheels are), so the pickled job's classes resolve to the same modules.
"""

import ctypes
import gc
import json
import os
import pathlib
import pickle
import queue
import signal
import subprocess
import sys
import tempfile
import threading
import traceback

from . import bake_frames
from .bake_files import BakeError

_PACKAGE = __name__.rpartition(".")[0]
_BOOT = """
import importlib.util, json, sys, types
if sys.platform == "linux":  # die with the parent at once (elsewhere: at the next report)
    import ctypes, signal
    ctypes.CDLL(None).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
name, folder, path = sys.argv[1], sys.argv[2], json.loads(sys.argv[3])
sys.path[:] = path
parts = name.split(".")
for i in range(1, len(parts)):  # the empty parents of an extension's package name
    sys.modules.setdefault(".".join(parts[:i]), types.ModuleType(".".join(parts[:i])))
spec = importlib.util.spec_from_file_location(
    name, folder + "/__init__.py", submodule_search_locations=[folder]
)
package = importlib.util.module_from_spec(spec)
sys.modules[name] = package
spec.loader.exec_module(package)
importlib.import_module(name + ".bake_frames").main()
"""


def default_jobs():
    """The cores this process may run on."""
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()


# glibc's malloc returns a large block (a frame's FFT and EXR buffers, 0.5-3 MB) to the kernel
# on free and maps it afresh, page fault by page fault, at the next frame; a worker's heap
# keeping them cuts its CPU per frame by about a tenth (bench/results.md, bake section).
# Other C libraries ignore the variables. One OpenBLAS thread: a worker has one core, and
# OpenBLAS starts one thread per core when numpy is imported (0.1 CPU-s a worker).
_WORKER_ENV = {
    "MALLOC_MMAP_THRESHOLD_": str(64 << 20),
    "MALLOC_TRIM_THRESHOLD_": str(256 << 20),
    "OPENBLAS_NUM_THREADS": "1",
}


def _command():
    folder = str(pathlib.Path(__file__).parent)
    return [sys.executable, "-c", _BOOT, _PACKAGE, folder, json.dumps(sys.path)]


def run(job, precision, jobs, progress=None, fork=False):
    """Write `job`'s frames with `jobs` workers (forked from this process with `fork`, else
    spawned); progress(done, total, frame) is called here (Blender's UI may be touched from it)
    as each worker reports a frame. BakeError with the worker's reason when one fails; the
    others are stopped, and what they completed stays."""
    workers = []
    reports = queue.Queue()  # (worker index, frame) or (worker index, None) at its end
    try:
        for i, part in enumerate(job.split(jobs)):
            errors = tempfile.TemporaryFile()  # a file, not a pipe: a chatty worker never blocks
            proc = _fork(part, precision, errors) if fork else _spawn(part, precision, errors)
            workers.append(proc)
            threading.Thread(target=_relay, args=(i, proc.stdout, reports), daemon=True).start()
        done, running = 0, len(workers)
        while running:
            i, frame = reports.get()
            if frame is None:
                running -= 1
                if workers[i].wait() != 0:
                    raise BakeError(_failure(workers[i]))
                continue
            done += 1
            if progress is not None:
                progress(done, len(job.frames), frame)
    finally:
        for proc in workers:
            if proc.poll() is None:
                proc.kill()
            proc.wait()
            proc.errors.close()


def _spawn(part, precision, errors):
    proc = subprocess.Popen(
        _command(),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=errors,
        env={**os.environ, **_WORKER_ENV},
    )
    proc.errors = errors
    proc.stdin.write(pickle.dumps((part, precision)))
    proc.stdin.close()
    return proc


def _fork(part, precision, errors):
    """A forked worker, or a spawned one where the system refuses the fork (a large Blender
    under strict memory overcommit, a process limit): the bake goes on either way."""
    try:
        return _Forked(part, precision, errors)
    except OSError:
        return _spawn(part, precision, errors)


class _Forked:
    """A worker forked from this process, with what run() uses of a spawned one's Popen."""

    def __init__(self, part, precision, errors):
        read, write = os.pipe()
        for stream in (sys.stdout, sys.stderr):  # nothing buffered here is written twice
            stream.flush()
        try:
            self.pid = os.fork()
        except OSError:
            os.close(read)
            os.close(write)
            raise
        if self.pid == 0:
            status = 1
            try:
                os.close(read)
                # this process's streams may be anyone's (pytest's capture, Blender's console)
                sys.stdout = os.fdopen(write, "w")
                sys.stderr = os.fdopen(os.dup(errors.fileno()), "w")
                _become_worker()
                status = bake_frames.work(part, precision)
            except BaseException:  # anything: the copy of this process must not go on
                traceback.print_exc()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(status)
        os.close(write)
        self.stdout = os.fdopen(read, "rb")
        self.errors = errors
        self.returncode = None

    def poll(self):
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self):
        if self.returncode is None:
            self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
        return self.returncode

    def kill(self):
        os.kill(self.pid, signal.SIGKILL)


def _become_worker():
    """In a forked worker, what a spawned one gets from its start: it dies with its parent, and
    its heap keeps large blocks as _WORKER_ENV's malloc settings do (those are read only at a
    process's start; glibc's mallopt sets them after). The parent's objects, Blender's among
    them, are moved out of the garbage collector's reach: none is freed in the copy."""
    gc.freeze()
    libc = ctypes.CDLL(None)
    libc.prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG
    if hasattr(libc, "mallopt"):  # glibc's; another C library keeps its own ways
        libc.mallopt(-3, int(_WORKER_ENV["MALLOC_MMAP_THRESHOLD_"]))  # M_MMAP_THRESHOLD
        libc.mallopt(-1, int(_WORKER_ENV["MALLOC_TRIM_THRESHOLD_"]))  # M_TRIM_THRESHOLD


def _relay(i, stream, reports):
    for line in stream:
        if line.strip().isdigit():  # a frame written; anything else a library printed is not
            reports.put((i, int(line)))
    stream.close()
    reports.put((i, None))


def _failure(proc):
    proc.errors.seek(0)
    lines = proc.errors.read().decode(errors="replace").strip().splitlines()
    reason = lines[-1] if lines else f"exit status {proc.returncode}"
    # a BakeError's message names the file; other failures keep their exception's name
    if reason.startswith("BakeError: "):
        return reason.removeprefix("BakeError: ")
    return f"a bake worker failed: {reason}"
