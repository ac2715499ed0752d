"""What a bake of a textured model (FFT Cascades) holds: per frame and cascade k the two images
the live ocean uploads (core.cascade_images.ImageFrames), each cascade's periodic tile, pixel
(i, j) = the node at (i, j)·L_k/N_k of object space:

- `displacement_c<k>_####.exr` (image A): RGBA = (λDx, λDy, h, λ∂Dx/∂y)
- `slope_c<k>_####.exr` (image B): RGBA = (∂h/∂x, ∂h/∂y, λ∂Dx/∂x, λ∂Dy/∂y)

No mesh is baked: the horizon mesh belongs to a viewpoint, the images to the sea alone.
bake_frames.py writes them; cascade_playback.py plays them.
"""

FIELDS = ("displacement", "slope")
CHANNELS = {
    "displacement": ["λDx", "λDy", "h", "λ∂Dx/∂y"],
    "slope": ["∂h/∂x", "∂h/∂y", "λ∂Dx/∂x", "λ∂Dy/∂y"],
}


def _ocean(plan):
    return plan.model(plan.detail, plan.obj.ocean_gerstner.steepness).ocean


def manifest_entries(plan):
    """The manifest's per-cascade list and the channels of each field."""
    ocean = _ocean(plan)
    cascades = [
        {"index": c, "resolution": n, "tiled": True, "period": size, "origin": [0.0, 0.0]}
        for c, (size, n) in enumerate(zip(ocean.sizes, ocean.resolutions, strict=True))
    ]
    return {"cascades": cascades, "channels": CHANNELS}
