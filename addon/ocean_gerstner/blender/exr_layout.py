"""Is an OpenEXR file whole? A structural check of a scanline file (header, line offset table,
chunk sizes) in plain Python, run before Blender opens a baked file: Blender 4.2's reader spins
forever on some truncated files (measured on the 4.2.23 wheel with a 200-byte RGBA half file).
The layout is that of the OpenEXR file format (openexr.com, "OpenEXR File Layout")."""

import math
import struct

MAGIC = 20000630
_TILED, _DEEP, _MULTIPART = 0x200, 0x800, 0x1000
# Scanlines per chunk by compression code (NONE, RLE, ZIPS, ZIP, PIZ, PXR24, B44, B44A, DWAA,
# DWAB).
LINES_PER_CHUNK = (1, 1, 1, 16, 32, 16, 32, 32, 32, 256)


def _header(data):
    """{name: (type, value bytes)} and the offset just past the header; ValueError if cut."""
    attributes, pos = {}, 8
    while True:
        end = data.index(b"\0", pos)  # ValueError when the header is cut inside a name
        name = data[pos:end].decode("latin-1")
        pos = end + 1
        if not name:
            return attributes, pos
        end = data.index(b"\0", pos)
        kind = data[pos:end].decode("latin-1")
        (size,) = struct.unpack_from("<i", data, end + 1)
        pos = end + 5
        if size < 0 or pos + size > len(data):
            raise ValueError(f"attribute {name!r} runs past the end")
        attributes[name] = (kind, data[pos : pos + size])
        pos += size


def problem(path):
    """Why the EXR at `path` is not whole (a short sentence), or None when its layout is intact.
    Tiled, deep and multi-part files are not inspected (None)."""
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 8 or struct.unpack_from("<i", data)[0] != MAGIC:
        return "not an OpenEXR file"
    (version,) = struct.unpack_from("<i", data, 4)
    if version & (_TILED | _DEEP | _MULTIPART):
        return None
    try:
        attributes, pos = _header(data)
        xmin, ymin, xmax, ymax = struct.unpack("<4i", attributes["dataWindow"][1])
        compression = attributes["compression"][1][0]
    except (ValueError, KeyError, IndexError, struct.error):
        return "its header is cut short or malformed"
    if compression >= len(LINES_PER_CHUNK) or ymax < ymin or xmax < xmin:
        return "its header is malformed"
    chunks = math.ceil((ymax - ymin + 1) / LINES_PER_CHUNK[compression])
    if pos + 8 * chunks > len(data):
        return "its line offset table is cut short"
    for offset in struct.unpack_from(f"<{chunks}Q", data, pos):
        if offset + 8 > len(data):
            return "it is cut short (a chunk lies past its end)"
        (size,) = struct.unpack_from("<i", data, offset + 4)
        if size < 0 or offset + 8 + size > len(data):
            return "it is cut short (a chunk lies past its end)"
    return None
