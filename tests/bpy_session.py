"""Shared set-up of the Blender tests (tests/blender, tests/render): the add-on registered
once in this process, a factory-empty scene per test, helpers to run a fresh Python."""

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


def run_python(code_or_args, env=None, timeout=300):
    """Run the venv's Python in a fresh process (a fresh Blender); returns CompletedProcess."""
    args = ["-c", code_or_args] if isinstance(code_or_args, str) else list(code_or_args)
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
