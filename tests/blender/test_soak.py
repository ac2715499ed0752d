"""2000 frames through the Blender updater: no memory growth, no handler or data-block leaks."""

import tracemalloc

import numpy as np
import pytest
from bpy_session import positions

pytestmark = pytest.mark.blender


def _rss_bytes():
    with open("/proc/self/status", encoding="ascii") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) * 1024
    raise RuntimeError("no VmRSS in /proc/self/status")


def _inventory():
    import bpy

    blocks = {
        name: len(getattr(bpy.data, name))
        for name in ("objects", "meshes", "materials", "images", "node_groups", "texts", "lights")
    }
    handlers = {
        name: len(getattr(bpy.app.handlers, name))
        for name in ("frame_change_post", "depsgraph_update_post", "load_post", "render_init")
    }
    return blocks, handlers


def test_two_thousand_frames_leak_nothing(scene):
    import bpy

    # Every per-frame path at once: FFT geometry, persistent foam, the tile foam image and the
    # floor's caustics; small grids so the 2000 frames take seconds.
    assert bpy.ops.ocean_gerstner.add(
        preset="shallow_lagoon", vertex_resolution=33, resolution="32", foam_enabled=True
    ) == {"FINISHED"}
    obj = bpy.context.object
    obj.ocean_gerstner.foam_image = True
    # Warm up until the foam history holds its 64 lattice times (0.5 s apart: 768 frames).
    # tracemalloc runs from the start: blocks allocated before it started and freed later
    # would not be subtracted, and their replacements would look like growth.
    tracemalloc.start()
    for frame in range(1, 801):
        scene.frame_set(frame)
    before = _inventory()
    traced_before = tracemalloc.get_traced_memory()[0]
    rss_before = _rss_bytes()
    for frame in range(801, 2801):
        scene.frame_set(frame)
    traced_growth = tracemalloc.get_traced_memory()[0] - traced_before
    tracemalloc.stop()
    rss_growth = _rss_bytes() - rss_before
    print(
        f"soak: 2000 frames after warm-up, Python heap {traced_growth / 2**10:+.0f} KiB, "
        f"RSS {rss_growth / 2**20:+.1f} MiB"
    )
    assert _inventory() == before
    # Python keeps up to 2000 freed tuples of each size on free lists, which tracemalloc still
    # counts (seen: ~2000 × 128 B + 2000 × 64 B); a leak of one 32² foam array per frame would
    # be 8 MiB.
    assert traced_growth < 512 * 2**10, f"Python heap grew {traced_growth / 2**10:.0f} KiB"
    assert rss_growth < 32 * 2**20, f"RSS grew {rss_growth / 2**20:.1f} MiB"
    assert np.all(np.isfinite(positions(obj)))
    assert obj.ocean_gerstner.last_error == ""
