"""Shared helpers of the benchmarks: timing, the benchmark sea, machine and version facts."""

import json
import os
import pathlib
import platform
import subprocess
import time

import numpy as np

from ocean_gerstner.core import OceanParams

ROOT = pathlib.Path(__file__).resolve().parent.parent
PRESET = ROOT / "addon" / "ocean_gerstner" / "presets" / "moderate_sea.json"
TIMES = (1.7, 23.4, 317.9)  # seconds: a few unrelated instants, so no phase is special


def sea(**overrides):
    """OceanParams of the shipped moderate_sea preset (the operator's default), with overrides."""
    settings = json.loads(PRESET.read_text())["settings"]
    fields = {
        "spectrum",
        "wind_speed",
        "wind_direction",
        "fetch",
        "spreading",
        "swell",
        "tile_size",
        "choppiness",
        "seed",
    }
    values = {k: v for k, v in settings.items() if k in fields}
    values["resolution"] = int(settings["render_resolution"])
    values.update(overrides)
    return OceanParams(**values)


def median_ms(fn, repeats, warmup=1):
    """Median wall time of fn(i) over `repeats` calls, in ms (after `warmup` untimed calls)."""
    for i in range(warmup):
        fn(i)
    samples = []
    for i in range(repeats):
        start = time.perf_counter()
        fn(warmup + i)
        samples.append(time.perf_counter() - start)
    return 1e3 * float(np.median(samples))


def frame_set_ms(scene, frames):
    """Median wall time of scene.frame_set over `frames` consecutive frames, in ms, after three
    untimed ones (the engine and the mesh's prepared points are built on the first)."""
    for frame in range(1, 4):
        scene.frame_set(frame)
    samples = []
    for frame in range(4, 4 + frames):
        start = time.perf_counter()
        scene.frame_set(frame)
        samples.append(time.perf_counter() - start)
    return 1e3 * float(np.median(samples))


def interleaved_ms(fns, repeats, warmup=1):
    """Median ms of each fn in `fns` (dict name -> fn(i)), calls interleaved round-robin so that
    load from other processes on the machine falls on all of them alike."""
    for fn in fns.values():
        for i in range(warmup):
            fn(i)
    samples = {name: [] for name in fns}
    for i in range(repeats):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn(warmup + i)
            samples[name].append(time.perf_counter() - start)
    return {name: 1e3 * float(np.median(s)) for name, s in samples.items()}


def machine():
    """CPU model, core count and load averages (as text)."""
    model = platform.processor() or "unknown"
    try:
        for line in pathlib.Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = ", ".join(f"{x:.2f}" for x in os.getloadavg())
    return {"cpu": model, "cores": os.cpu_count(), "load": load}


def versions():
    out = {"python": platform.python_version(), "numpy": np.__version__}
    try:
        import bpy

        out["bpy"] = bpy.app.version_string
    except ImportError:
        out["bpy"] = "not installed"
    return out


def git_revision():
    try:
        rev = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        dirty = subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain"],
            capture_output=True,
            text=True,
            check=True,
        ).stdout.strip()
        return rev + (" + uncommitted changes" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
