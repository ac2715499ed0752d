"""exr_zip.py's files against the OpenEXR package: its reader decodes exactly the pixels written
(cast to half or float, the lines flipped as exr_writer lays them out), with either deflate,
for any size (a short last chunk, odd widths), 3 or 4 channels and grey; and with the library's
deflate they are no larger than the package's own writer's files of the same pixels."""

import struct

import numpy as np
import pytest

pytestmark = pytest.mark.blender

SHAPES = [(256, 256, 3), (40, 40, 4), (37, 53, 3), (300, 20, 3), (16, 16), (5, 3)]


def _field(shape, rng):
    """Noise (its low bytes stored), with a flat region and a constant channel (deflated)."""
    v = rng.normal(size=shape).astype(np.float32)
    v[: shape[0] // 3] = 0.25
    if v.ndim == 3:
        v[..., -1] = 0.0
    return v


def _read(path):
    import OpenEXR

    with OpenEXR.File(str(path), separate_channels=True) as f:
        return {name: channel.pixels for name, channel in f.channels().items()}


def _package_writes(path, values, precision):
    """The same pixels through the package's own writer (OpenEXR.File) at the same zlib level,
    for its size."""
    import ctypes

    import OpenEXR

    from ocean_gerstner import exr_writer, exr_zip

    ctypes.CDLL(OpenEXR.__file__).exr_set_default_zip_compression_level(exr_zip.LEVEL)

    lines, names = exr_writer.rows(values, precision)
    channels = {n: np.ascontiguousarray(lines[:, i]) for i, n in enumerate(names)}
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, channels) as f:
        f.write(str(path))


@pytest.mark.parametrize("groups", ["one group", "groups of 2 chunks"])
@pytest.mark.parametrize("deflate", ["library", "zlib"])
@pytest.mark.parametrize("precision", ["half", "float"])
@pytest.mark.parametrize("shape", SHAPES, ids=lambda s: "x".join(map(str, s)))
def test_the_package_reads_what_was_written(
    tmp_path, monkeypatch, deflate, precision, shape, groups
):
    from ocean_gerstner import exr_writer, exr_zip

    if groups != "one group":  # what a large image does: its chunks filtered a group at a time
        lines, _ = exr_writer.rows(np.zeros(shape, np.float32), precision)
        monkeypatch.setattr(exr_zip, "_GROUP_BYTES", 2 * exr_zip.LINES * lines[0].nbytes)
    if deflate == "library":
        assert exr_writer.DEFLATE is not exr_zip.zlib_deflate  # the manylinux wheel exports it
    else:
        monkeypatch.setattr(exr_writer, "DEFLATE", exr_zip.zlib_deflate)
    v = _field(shape, np.random.default_rng(len(shape) * 1000 + shape[0]))
    path = tmp_path / "ours.exr"
    exr_writer.write(path, v, precision)
    got = _read(path)
    planes = (
        {"R": v, "G": v, "B": v}
        if v.ndim == 2
        else dict(zip("RGBA", np.moveaxis(v, 2, 0), strict=False))
    )
    assert sorted(got) == sorted(planes)
    dtype = exr_writer.TYPES[precision]
    for name, plane in planes.items():
        want = np.ascontiguousarray(plane[:, ::-1].T).astype(dtype)  # top line = largest y
        assert got[name].dtype == dtype
        assert np.array_equal(got[name].view(np.uint8), want.view(np.uint8)), name
    theirs = tmp_path / "package.exr"
    _package_writes(theirs, v, precision)
    # Python's zlib shrinks less than libdeflate at the same level
    slack = 1.0 if deflate == "library" else 1.1
    assert path.stat().st_size <= theirs.stat().st_size * slack, (
        path.stat().st_size,
        theirs.stat().st_size,
    )


def test_a_chunk_that_does_not_shrink_is_stored_as_it_is(tmp_path):
    """Random bits: no chunk deflates smaller, so each is stored raw (its byte count is that of
    its 16 lines), and it still reads back."""
    from ocean_gerstner import exr_writer, exr_zip

    bits = np.random.default_rng(5).integers(0, 2**30, size=(32, 48, 3), dtype=np.uint32)
    v = bits.view(np.float32)  # finite, below 2
    path = tmp_path / "noise.exr"
    exr_writer.write(path, v, "float")
    data = path.read_bytes()
    table = len(exr_zip.header(["B", "G", "R"], np.float32, 32, 48))
    offsets = struct.unpack_from("<3Q", data, table)
    chunks = [struct.unpack_from("<ii", data, offset) for offset in offsets]
    assert chunks == [(0, 16 * 3 * 32 * 4), (16, 16 * 3 * 32 * 4), (32, 16 * 3 * 32 * 4)]
    assert len(data) == offsets[2] + 8 + 16 * 3 * 32 * 4
    assert np.array_equal(_read(path)["R"], np.ascontiguousarray(v[:, ::-1, 0].T))
