"""Per-frame update time of each wave model at 256² cells (257² vertices), through the updater
(`scene.frame_set`), foam off and on: the cost an artist scrubbing the timeline sees."""

from .blender_side import TILE
from .common import frame_set_ms

N = 256


def run(log=print, quick=False):
    """Needs the add-on registered (blender_side.run does it)."""
    import bpy

    from ocean_gerstner.blender import runtime
    from ocean_gerstner.core import models

    frames = 8 if quick else 40
    rows = []
    for model in models.names():
        for foam in (False, True):
            bpy.ops.wm.read_factory_settings(use_empty=True)
            runtime.clear()
            bpy.ops.ocean_gerstner.add(
                model=model,
                preset="moderate_sea",
                size=TILE,
                tile_size=TILE,
                vertex_resolution=N + 1,
                resolution=str(N),
                wave_count=64,
                foam_enabled=foam,
                add_camera=False,
                add_sun=False,
                add_sky=False,
                add_horizon=False,
            )
            ms = frame_set_ms(bpy.context.scene, frames)
            rows.append({"model": model, "foam": foam, "ms": ms})
            log(f"  {model} foam={foam}: {ms:.2f} ms")
    return rows
