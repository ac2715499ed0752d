"""`render --format`: PNG frames, multilayer OpenEXR frames, an MP4/H.264 preview."""

import pytest
from bpy_session import run_python

pytestmark = [pytest.mark.blender, pytest.mark.render]

ARGS = ["--preset", "calm_lake", "--frames", "1-3", "--size", "64x36", "--samples", "1"]


def _render(tmp_path, fmt):
    out = tmp_path / fmt
    proc = run_python(
        ["-m", "ocean_gerstner", "render", *ARGS, "--format", fmt, "--out", str(out)], timeout=180
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert "rendered 3 frames" in proc.stdout
    return out


def test_multilayer_exr_frames_hold_the_render_passes(addon, tmp_path):
    out = _render(tmp_path, "EXR")
    names = sorted(p.name for p in out.iterdir())
    assert names == ["frame_0001.exr", "frame_0002.exr", "frame_0003.exr"]
    header = (out / names[0]).read_bytes()[:4096]
    assert header[:4] == b"\x76\x2f\x31\x01"  # the OpenEXR magic number
    # Multilayer: channels named <view layer>.<pass>.<channel>, float.
    channels = [c.decode("latin-1") for c in header.split(b"\x00") if c.count(b".") >= 2]
    print(f"{names[0]}: channels {channels[:4]}")
    assert any(c.endswith("Combined.R") for c in channels)


def test_mp4_preview_through_blenders_ffmpeg(addon, tmp_path):
    import bpy

    if not bpy.app.build_options.codec_ffmpeg:
        pytest.skip("this Blender was built without FFmpeg")
    out = _render(tmp_path, "MP4")
    (movie,) = out.iterdir()
    assert movie.name == "frame_0001-0003.mp4"
    assert movie.read_bytes()[4:8] == b"ftyp"  # an MPEG-4 container
    clip = bpy.data.movieclips.load(str(movie))
    try:
        print(f"{movie.name}: {clip.frame_duration} frames, {tuple(clip.size)}")
        assert clip.frame_duration == 3 and tuple(clip.size) == (64, 36)
    finally:
        bpy.data.movieclips.remove(clip)
