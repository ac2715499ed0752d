"""The structural EXR check baked playback runs before Blender opens a file: whole files pass
(and Blender reads them), every truncation and foreign bytes are named."""

import numpy as np
import pytest

pytestmark = pytest.mark.blender


@pytest.mark.parametrize("writer", ["OpenEXR", "Blender"])
@pytest.mark.parametrize("precision, channels", [("half", 4), ("half", 3), ("float", 3)])
def test_whole_files_pass_and_every_cut_is_found(scene, tmp_path, precision, channels, writer):
    import bpy

    from ocean_gerstner import exr_writer
    from ocean_gerstner.blender import bake, exr_layout

    values = np.random.default_rng(1).normal(size=(40, 40, channels)).astype(np.float32)
    path = tmp_path / "field.exr"
    if writer == "OpenEXR":
        exr_writer.write(path, values, precision)
    else:
        blender = bake._Writer(precision)
        try:
            blender.write(path, values)
        finally:
            blender.close()
    assert exr_layout.problem(path) is None
    image = bpy.data.images.load(str(path))
    assert tuple(image.size) == (40, 40)  # Blender reads what the check called whole
    data = path.read_bytes()
    cut = tmp_path / "cut.exr"
    for length in sorted({4, 8, 20, 200, len(data) // 3, len(data) // 2, len(data) - 1}):
        cut.write_bytes(data[:length])
        assert exr_layout.problem(cut) is not None, length
    cut.write_bytes(b"\x89PNG\r\n\x1a\n" + data[8:])
    assert exr_layout.problem(cut) == "not an OpenEXR file"
