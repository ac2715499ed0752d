"""A scanline OpenEXR file with ZIP compression, encoded here in numpy: the header, the line
offset table and the chunks, each chunk's bytes split and delta-predicted as the format's ZIP
requires, then made a zlib stream. Faster than the OpenEXR package's `OpenEXR.File` (measured
6.8-7.4 against 10.4 ms for a 256² frame's two RGB half files) and no larger (0.629 against
0.674 MB), for two reasons:
- its C++ writer copies every pixel through per-line frame-buffer slices before compressing;
- the filtered low bytes of every value, noise, are stored, not deflated (_chunk_data).
The deflate is libdeflate's, as in the library, through the package's extension module's
`exr_compress_buffer` (ctypes); where that is not exported (the Windows wheel's module: its
name is not in the file), Python's zlib, about 2.5 times slower. OpenEXR and Blender decode the
files to the same pixels (tests/blender/test_exr_zip.py, test_bake.py).

Layout (openexr.com, "OpenEXR File Layout"): magic and version, the attributes, a 0 byte, one
uint64 file offset per chunk, then per chunk its first line's y, its byte count and its data:
16 lines, each line's channels in name order, each channel's pixels x fastest. Data that does
not deflate smaller is stored as it is, as the library does (a decoder tells by its size)."""

import ctypes
import struct
import zlib

import numpy as np

LINES = 16  # scanlines per ZIP chunk
# zlib level 1: a 256² frame's files compress in 8.6 ms instead of 14 ms and grow 5 %
# (bench/results.md, bake section)
LEVEL = 1
_GROUP_BYTES = 4 << 20  # raw bytes per group of chunks filtered at once
_PIXEL_TYPE = {np.dtype(np.float16): 1, np.dtype(np.float32): 2}  # HALF, FLOAT
_ZIP = 3


def library_deflate(module):
    """data -> raw deflate stream (bytes), by the OpenEXR package's library (libdeflate) at zlib
    level LEVEL, or None where its extension module does not export exr_compress_buffer."""
    if module is None:
        return None
    try:
        lib = ctypes.CDLL(module.__file__)
        compress, bound = lib.exr_compress_buffer, lib.exr_compress_max_buffer_size
    except (OSError, AttributeError):
        return None
    # exr_result_t exr_compress_buffer(ctxt, level, in, in_bytes, out, out_avail, *actual_out),
    # the same since OpenEXR 3.2; a null context takes the library's allocator
    compress.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_void_p, ctypes.c_size_t]
    compress.argtypes += [ctypes.c_void_p, ctypes.c_size_t, ctypes.POINTER(ctypes.c_size_t)]
    compress.restype = ctypes.c_int
    bound.argtypes, bound.restype = [ctypes.c_size_t], ctypes.c_size_t

    def deflate(data):
        out = np.empty(bound(data.size), np.uint8)
        size = ctypes.c_size_t()
        status = compress(
            None, LEVEL, data.ctypes.data, data.size, out.ctypes.data, out.size,
            ctypes.byref(size),
        )  # fmt: skip
        if status:
            raise RuntimeError(f"OpenEXR's deflate failed (code {status})")
        return out[2 : size.value - 4].tobytes()  # its zlib stream without header and Adler-32

    return deflate


def zlib_deflate(data):
    """data -> raw deflate stream by Python's zlib (about 2.5 times slower than libdeflate)."""
    z = zlib.compressobj(LEVEL, zlib.DEFLATED, -15)
    return z.compress(data) + z.flush()


def _attribute(name, kind, value):
    return b"%s\0%s\0" % (name, kind) + struct.pack("<i", len(value)) + value


def header(names, dtype, width, height):
    """The header of a ZIP scanline image of channels `names` (in name order), as the package's
    OpenEXR.File writes it for {"compression": ZIP, "type": scanlineimage}."""
    kind = _PIXEL_TYPE[np.dtype(dtype)]
    # per channel: name, pixel type, pLinear, 3 reserved bytes, x and y sampling
    channels = b"".join(n.encode() + b"\0" + struct.pack("<iB3xii", kind, 0, 1, 1) for n in names)
    box = struct.pack("<4i", 0, 0, width - 1, height - 1)
    return b"".join(
        [
            struct.pack("<ii", 20000630, 2),  # magic, version 2 (single part, scanline)
            _attribute(b"channels", b"chlist", channels + b"\0"),
            _attribute(b"compression", b"compression", bytes([_ZIP])),
            _attribute(b"dataWindow", b"box2i", box),
            _attribute(b"displayWindow", b"box2i", box),
            _attribute(b"lineOrder", b"lineOrder", b"\0"),  # increasing y
            _attribute(b"pixelAspectRatio", b"float", struct.pack("<f", 1.0)),
            _attribute(b"screenWindowCenter", b"v2f", struct.pack("<2f", 0.0, 0.0)),
            _attribute(b"screenWindowWidth", b"float", struct.pack("<f", 1.0)),
            _attribute(b"type", b"string", b"scanlineimage"),
            b"\0",
        ]
    )


def _predicted(raw):
    """The ZIP filter of each row of `raw` (chunks, bytes) uint8: even bytes, then odd ones,
    then each byte minus the one before it, plus 128 (mod 256); the first byte kept."""
    n = raw.shape[1]
    split = np.empty_like(raw)
    split[:, : (n + 1) // 2] = raw[:, 0::2]
    split[:, (n + 1) // 2 :] = raw[:, 1::2]
    out = np.empty_like(raw)
    out[:, 0] = split[:, 0]
    np.subtract(split[:, 1:], split[:, :-1], out=out[:, 1:])
    out[:, 1:] += 128
    return out


def _chunk_data(filtered, deflate, grey):
    """One chunk's zlib stream (RFC 1950) of its filtered bytes. Their first half holds the even
    bytes of every value, mantissa bits (a float's byte 2 also holds its exponent's lowest bit):
    noise that deflate does not shrink, deflated in vain in half its time. So it goes into
    stored deflate blocks and only the second half (signs, exponents, the top of the mantissa)
    is deflated, unless the channels are `grey` copies of one plane or more than 1/16 of the
    first half repeats the byte before (filtered to 128: a constant channel, a flat region);
    then the whole chunk is deflated. A decoder reads the blocks as one stream."""
    half = (filtered.size + 1) // 2
    low = filtered[:half]
    if grey or np.count_nonzero(low == 128) * 16 > half:
        body = deflate(filtered)
    else:
        low = low.tobytes()
        stored = [
            b"\0" + struct.pack("<HH", len(block), len(block) ^ 0xFFFF) + block
            for block in (low[i : i + 0xFFFF] for i in range(0, len(low), 0xFFFF))
        ]  # per block: BFINAL 0, BTYPE 00 (stored), then its length and the length's complement
        body = b"".join(stored) + deflate(filtered[half:])
    # CMF 0x78 (deflate, 32 KiB window), FLG 0x01 (fastest; CMF·256 + FLG a multiple of 31)
    return b"\x78\x01" + body + struct.pack(">I", zlib.adler32(filtered))


def file_bytes(rows, names, deflate, grey=False):
    """The file of `rows` (height, channels, width), float16 or float32, C-ordered, top line
    first, its channels `names` in name order: bytes. `deflate`: library_deflate()'s or
    zlib_deflate; `grey`: the channels are copies of one plane. Chunks are filtered a few MB at
    a time, so the work buffers stay small beside a large image (written as one piece: a
    256² frame's 34 pieces took 0.9 ms to write, joined 0.4)."""
    height = rows.shape[0]
    raw = rows.reshape(height, -1).view(np.uint8)
    chunk_bytes = LINES * raw.shape[1]
    group = max(1, _GROUP_BYTES // chunk_bytes) * LINES  # lines filtered together
    pieces, sizes = [], []
    for g in range(0, height, group):
        block = raw[g : g + group]
        full = len(block) // LINES  # a short last chunk is filtered alone
        filtered = list(_predicted(block[: full * LINES].reshape(full, -1))) if full else []
        if len(block) % LINES:
            filtered += list(_predicted(block[full * LINES :].reshape(1, -1)))
        for i, chunk in enumerate(filtered):
            y = g + i * LINES
            data = _chunk_data(chunk, deflate, grey)
            if len(data) >= chunk.size:  # not smaller: stored as it is, as the library does
                data = raw[y : y + LINES].tobytes()
            pieces += [struct.pack("<ii", y, len(data)), data]
            sizes.append(8 + len(data))
    head = header(names, rows.dtype, rows.shape[2], height)
    offsets = len(head) + 8 * len(sizes) + np.cumsum([0] + sizes[:-1], dtype=np.uint64)
    return b"".join([head, offsets.astype("<u8").tobytes(), *pieces])
