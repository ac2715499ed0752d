"""What a bake of a textured model (FFT Cascades) holds: per frame and cascade k the two images
the live ocean uploads (core.cascade_images.ImageFrames), each cascade's periodic tile, pixel
(i, j) = the node at (i, j)·L_k/N_k of object space:

- `displacement_c<k>_####.exr` (image A): RGBA = (λDx, λDy, h, λ∂Dx/∂y)
- `slope_c<k>_####.exr` (image B): RGBA = (∂h/∂x, ∂h/∂y, λ∂Dx/∂x, λ∂Dy/∂y)

and, when the sea has detail levels (core.detail), one `detail_c0_####.exr`: RGBA = (∂h/∂x,
∂h/∂y) of level 0 and of level 1, pixel (i, j) = the node at (i, j)·L_l/N of each level.

No mesh is baked: the horizon mesh belongs to a viewpoint, the images to the sea alone.
bake_frames.py writes them; cascade_playback.py plays them.
"""

from ..bake_files import DETAIL

FIELDS = ("displacement", "slope")
CHANNELS = {
    "displacement": ["λDx", "λDy", "h", "λ∂Dx/∂y"],
    "slope": ["∂h/∂x", "∂h/∂y", "λ∂Dx/∂x", "λ∂Dy/∂y"],
    DETAIL: ["∂h/∂x level 0", "∂h/∂y level 0", "∂h/∂x level 1", "∂h/∂y level 1"],
}


def _ocean(plan):
    return plan.model(plan.detail, plan.obj.ocean_gerstner.steepness).ocean


def layout(plan):
    """The manifest's per-cascade list, its detail levels and the channels of each field."""
    ocean = _ocean(plan)
    cascades = [
        {"index": c, "resolution": n, "tiled": True, "period": size, "origin": [0.0, 0.0]}
        for c, (size, n) in enumerate(zip(ocean.sizes, ocean.resolutions, strict=True))
    ]
    detail = ocean.detail
    levels = [{"period": lv.size, "band": list(lv.band)} for lv in detail.levels]
    return {
        "cascades": cascades,
        "detail": {"resolution": detail.resolution, "levels": levels} if levels else None,
        "channels": CHANNELS,
    }
