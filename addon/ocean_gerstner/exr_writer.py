"""OpenEXR files written with the OpenEXR package: the Academy Software Foundation's own
Python bindings (PyPI `openexr`), shipped as wheels inside the extension zip.

Chosen for bakes over Blender's `Image.save_render` because it needs no bpy, so bake worker
processes (bake_pool.py) write frames without starting Blender, one per core; Blender's writer
holds Python's GIL, so one Blender process writes one file at a time. It is also faster
(measured 11 ms against 20-25 ms for a 256² RGB half ZIP file). The layout is Blender's own:
scanline, ZIP, channels R, G, B (and A), half or float, no time stamp (the bytes are
deterministic); Blender decodes identical pixels from either writer. One-channel fields
(foam, caustics) hold a single channel Y, not three copies: less to compress and store. Where
the package is missing (the add-on run from source without it), blender/bake.py writes with
Blender.
"""

import os

import numpy as np

from .bake_files import BakeError, temporary

try:
    import OpenEXR
except ImportError:
    OpenEXR = None

TYPES = {"half": np.float16, "float": np.float32}


def available():
    return OpenEXR is not None


def write(path, values, precision):
    """Write the (R, R) or (R, R, 3|4) field `values` (indexed [x, y]) to `path` through a
    temporary file in the same folder. A one-channel field is one luminance channel Y, which
    Blender reads as grey (R = G = B = Y), the pixels Blender's own writer stores in three."""
    v = np.asarray(values, dtype=np.float32)
    v = v[..., None] if v.ndim == 2 else v
    # EXR rows run from the top (largest y) down, x fastest
    rows = v.transpose(1, 0, 2)[::-1].astype(TYPES[precision])
    names = "Y" if v.shape[2] == 1 else "RGBA"[: v.shape[2]]
    channels = {name: np.ascontiguousarray(rows[..., i]) for i, name in enumerate(names)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    tmp = temporary(path)
    try:
        save_file(header, channels, tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:
        raise BakeError(f"could not write {str(path)!r}: {exc}") from exc
    finally:
        tmp.unlink(missing_ok=True)


def save_file(header, channels, path):
    """The one call that writes an EXR (tests replace it to simulate a full disk)."""
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))
