"""OpenEXR files written with the OpenEXR package: the Academy Software Foundation's own
Python bindings (PyPI `openexr`), shipped as wheels inside the extension zip.

Chosen for bakes over Blender's `Image.save_render` because it needs no bpy, so bake worker
processes (bake_pool.py) write frames without starting Blender, one per core; Blender's writer
holds Python's GIL, so one Blender process writes one file at a time. It is also faster
(measured 11 ms against 20-25 ms for a 256² RGB half ZIP file). The layout is Blender's own:
scanline, ZIP, channels R, G, B (and A), half or float, no time stamp (the bytes are
deterministic); Blender decodes identical pixels from either writer. Where the package is
missing (the add-on run from source without it), blender/bake.py writes with Blender.
"""

import ctypes
import os

import numpy as np

from .bake_files import BakeError, temporary

try:
    import OpenEXR
except ImportError:
    OpenEXR = None

TYPES = {"half": np.float16, "float": np.float32}
# zlib level 1 for ZIP: a 256² frame's files compress in 8.6 ms instead of 14 ms and grow 5 %
# (bench/results.md, bake section). OpenEXR's C API sets it (exr_set_default_zip_compression_level);
# the package's Python API has no setting, so it is called in the package's own library where
# that exports it (the manylinux wheel does), else the files keep the library's default level.
ZIP_LEVEL = 1


if OpenEXR is not None:
    try:
        ctypes.CDLL(OpenEXR.__file__).exr_set_default_zip_compression_level(ctypes.c_int(ZIP_LEVEL))
    except (OSError, AttributeError):  # not exported by this build
        pass


def available():
    return OpenEXR is not None


def write(path, values, precision):
    """Write the (R, R) or (R, R, 3|4) field `values` (indexed [x, y]) to `path` through a
    temporary file in the same folder. A one-channel field is written grey (R = G = B), as
    Blender's writer does: ZIP stores the three copies in fewer bytes than a lone luminance
    channel Y (measured on baked foam: 110 kB against 117 kB at 256²)."""
    v = np.asarray(values)
    planes = [v] if v.ndim == 2 else [v[..., i] for i in range(v.shape[2])]
    # EXR rows run from the top (largest y) down, x fastest: each plane [x, y] flipped and
    # transposed, cast in the same pass; a grey field's one plane serves R, G and B
    rows = [np.ascontiguousarray(p[:, ::-1].T, dtype=TYPES[precision]) for p in planes]
    channels = dict(zip("RGBA", rows * 3 if v.ndim == 2 else rows, strict=False))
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
