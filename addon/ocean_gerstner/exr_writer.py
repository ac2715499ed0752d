"""OpenEXR files for bakes, written without bpy by exr_zip.py: the format's ZIP scanline layout
encoded in numpy, deflated by libdeflate from the OpenEXR package (the Academy Software
Foundation's own Python bindings, PyPI `openexr`, shipped as wheels inside the extension zip).

Chosen for bakes over Blender's `Image.save_render` because it needs no bpy, so bake worker
processes (bake_pool.py) write frames without starting Blender, one per core; Blender's writer
holds Python's GIL, so one Blender process writes one file at a time. It is also faster
(measured 3.6 ms against 20-25 ms for a 256² RGB half file). The layout is Blender's own:
scanline, ZIP, channels R, G, B (and A), half or float, no time stamp (the bytes are
deterministic); Blender decodes identical pixels from either writer. Where the package is
missing (the add-on run from source without its wheels), blender/bake.py writes with Blender.
"""

import os

import numpy as np

from . import exr_zip
from .bake_files import BakeError, temporary

try:
    import OpenEXR
except ImportError:
    OpenEXR = None

TYPES = {"half": np.float16, "float": np.float32}
DEFLATE = exr_zip.library_deflate(OpenEXR) or exr_zip.zlib_deflate


def available():
    return OpenEXR is not None


def rows(values, precision):
    """The EXR lines (height, channels, width) of the (R, R) or (R, R, 3|4) field `values`
    (indexed [x, y]) and their channel names, in name order. Lines run from the top (largest
    y) down, x fastest: each plane [x, y] flipped and transposed, cast in the same pass. A
    one-channel field is grey (R = G = B), as Blender's writer does: ZIP stores the three copies
    in fewer bytes than a lone luminance channel Y (measured on baked foam: 110 kB against
    117 kB at 256²)."""
    v = np.asarray(values)
    names = sorted("RGB" if v.ndim == 2 else "RGBA"[: v.shape[2]])
    out = np.empty((v.shape[1], len(names), v.shape[0]), TYPES[precision])
    if v.ndim == 2:
        np.copyto(out[:, 0], v[:, ::-1].T, casting="unsafe")
        out[:, 1:] = out[:, :1]
        return out, names
    for i, name in enumerate(names):
        np.copyto(out[:, i], v[:, ::-1, "RGBA".index(name)].T, casting="unsafe")
    return out, names


def write(path, values, precision):
    """Write the field `values` (rows()) to `path` through a temporary file in the same
    folder."""
    lines, names = rows(values, precision)
    tmp = temporary(path)
    try:
        save_file(exr_zip.file_bytes(lines, names, DEFLATE, grey=np.ndim(values) == 2), tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as exc:
        raise BakeError(f"could not write {str(path)!r}: {exc}") from exc
    finally:
        tmp.unlink(missing_ok=True)


def save_file(data, path):
    """The one call that writes an EXR (tests replace it to simulate a full disk)."""
    with open(path, "wb") as f:
        f.write(data)
