"""Shared set-up of the Blender tests (tests/blender, tests/render): the add-on registered
once in this process, a factory-empty scene per test, helpers to run a fresh Python."""

import atexit
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="session")
def addon():
    bpy = pytest.importorskip("bpy")
    import ocean_gerstner

    bpy.ops.wm.read_factory_settings(use_empty=True)
    ocean_gerstner.register()
    yield ocean_gerstner
    ocean_gerstner.unregister()


@pytest.fixture
def scene(addon, tmp_path, monkeypatch):
    """An empty scene; user presets go to a temporary folder."""
    import bpy

    from ocean_gerstner.blender import presets_io, runtime

    monkeypatch.setattr(presets_io, "user_dir", lambda: tmp_path / "user_presets")
    (tmp_path / "user_presets").mkdir()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    runtime.clear()
    return bpy.context.scene


def positions(obj):
    """(M, 3) float64 vertex positions of obj's mesh, as Blender holds them."""
    data = obj.data
    out = np.empty(len(data.vertices) * 3, dtype=np.float32)
    data.attributes["position"].data.foreach_get("vector", out)
    return out.reshape(-1, 3).astype(np.float64)


def attribute(obj, name, width):
    data = obj.data
    out = np.empty(len(data.vertices) * width, dtype=np.float32)
    data.attributes[name].data.foreach_get("vector" if width == 3 else "value", out)
    return out.reshape(-1, width) if width > 1 else out


def blender_exit_is_unsafe():
    """True on the bpy wheels whose own exit code fails (measured, BLENDER_NOTES.md): 4.2
    segfaults after Python's shutdown once the add-on was registered, even after
    unregister(); 4.5 deadlocks unless everything was unregistered. 5.0 exits cleanly."""
    bpy = sys.modules.get("bpy")
    return bpy is not None and bpy.app.version < (5, 0, 0)


def exit_at_shutdown(session):
    """Where the bpy wheel's exit code is unsafe, end this process with the pytest session's
    exit status once Python starts shutting down, after pytest has done everything, before
    that code runs: registered after `import bpy`, this atexit handler runs before bpy's
    (they run last-in, first-out)."""
    if blender_exit_is_unsafe():

        def _exit():
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(int(session.exitstatus))

        atexit.register(_exit)


# Runs a test's script (code or a file) in the subprocess, then leaves the way the Blender
# under test survives: an error prints its traceback and exits 1, never a crash or a hang.
_RUNNER = r"""
import linecache, os, runpy, sys, traceback
kind, target = sys.argv.pop(1), sys.argv.pop(1)
status = 0
try:
    if kind == "code":
        linecache.cache["<test script>"] = (len(target), None, target.splitlines(True), "")
        exec(compile(target, "<test script>", "exec"), {"__name__": "__main__"})
    else:
        sys.argv[0] = target
        runpy.run_path(target, run_name="__main__")
except SystemExit as exc:
    status = 0 if exc.code is None else exc.code
    if not isinstance(status, int):
        print(status, file=sys.stderr)
        status = 1
except BaseException:
    traceback.print_exc()
    status = 1
sys.stdout.flush()
sys.stderr.flush()
bpy = sys.modules.get("bpy")
if bpy is not None and bpy.app.version < (5, 0, 0):
    os._exit(status)
sys.exit(status)
"""

# A fresh process is given this long: far below a hang's cost, far above any test's needs
# (the slowest, an EEVEE first render compiling its shaders in software, takes up to 80 s).
SUBPROCESS_TIMEOUT = 120


def run_python(code_or_args, env=None, timeout=SUBPROCESS_TIMEOUT):
    """Run the venv's Python in a fresh process (a fresh Blender); returns CompletedProcess.
    `code_or_args`: a script's code, or ["-c", code, *argv], [script.py, *argv] (both run
    through _RUNNER, so they exit safely on every Blender), or ["-m", module, *argv] as is
    (`-m ocean_gerstner` leaves through its own safe exit)."""
    if isinstance(code_or_args, str):
        args = ["-c", _RUNNER, "code", code_or_args]
    elif code_or_args[0] == "-m":
        args = list(code_or_args)
    elif code_or_args[0] == "-c":
        args = ["-c", _RUNNER, "code", *code_or_args[1:]]
    else:
        args = ["-c", _RUNNER, "file", *code_or_args]
    full_env = dict(os.environ, **(env or {}))
    return subprocess.run(
        [sys.executable, *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        env=full_env,
        cwd=ROOT,
    )


def read_png(path):
    """(H, W, 3) float pixels of an image file (PNG, EXR), read with Blender's image loader;
    row 0 is the bottom of the picture (Blender's pixel order)."""
    import bpy

    img = bpy.data.images.load(str(path), check_existing=False)
    try:
        w, h = img.size
        px = np.empty(w * h * 4, dtype=np.float32)
        img.pixels.foreach_get(px)
        return px.reshape(h, w, 4)[..., :3].copy()
    finally:
        bpy.data.images.remove(img)


def water_fresnel(cos_i, n=1.333):
    """Unpolarised reflectance air -> water from Snell's law and Fresnel's equations, written
    out here independently of the add-on."""
    cos_i = np.asarray(cos_i, dtype=np.float64)
    sin_t = np.sqrt(1 - cos_i**2) / n
    cos_t = np.sqrt(1 - sin_t**2)
    rs = (cos_i - n * cos_t) / (cos_i + n * cos_t)
    rp = (n * cos_i - cos_t) / (n * cos_i + cos_t)
    return 0.5 * (rs**2 + rp**2)
