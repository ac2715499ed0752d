"""Per-frame float images (Non-Color, tileable with REPEAT): the sea floor's caustic intensity
and the FFT tile's foam coverage, indexed [x, y] like the core's grids, so a lookup at object
coordinates / L tiles like the geometry (foam pixel a holds tile node a, at x = a·L/N). The
updater fills them with the fields it already evaluated for the mesh.
"""

import bpy
import numpy as np


def float_image(name, res, alpha=False):
    """The Non-Color float image `name` of res × res pixels: the existing one, or a new one if
    it is missing or of another size. With `alpha`, A holds data (channel packed, never
    premultiplied)."""
    image = bpy.data.images.get(name)
    if image is not None and tuple(image.size) != (res, res):
        bpy.data.images.remove(image)
        image = None
    if image is None:
        image = bpy.data.images.new(name, res, res, alpha=alpha, float_buffer=True)
        image.colorspace_settings.name = "Non-Color"
        if alpha:
            image.alpha_mode = "CHANNEL_PACKED"
    return image


def write_image(name, values):
    """Create or reuse the float image `name` and fill it with the (R, R) array `values`,
    indexed [x, y] like the core's grids. Returns the image."""
    v = np.asarray(values, dtype=np.float32)
    if v.ndim != 2 or v.shape[0] != v.shape[1]:
        raise ValueError(f"values.shape = {v.shape} is not allowed: expected a square (R, R)")
    res = v.shape[0]
    image = float_image(name, res)
    rgba = np.ones((res, res, 4), dtype=np.float32)
    rgba[..., :3] = v.T[..., None]  # Blender stores rows of constant y, x fastest
    image.pixels.foreach_set(rgba.ravel())
    image.update()
    return image


def foam_image_name(ocean_obj):
    return f"{ocean_obj.name} Foam"


def update_foam_image(image_name, foam):
    """Tileable foam image from the (N, N) foam coverage of the tile (core.foam), in [0, 1]."""
    return write_image(image_name, np.clip(foam, 0.0, 1.0))
