"""Render output formats of the CLI: PNG frames, multilayer OpenEXR frames (every enabled
pass, float), or an MP4/H.264 preview through Blender's FFmpeg output when the Blender has it
(`bpy.app.build_options.codec_ffmpeg`; the bpy 4.2.23 and 5.0.1 wheels do)."""

import bpy

FORMATS = ("PNG", "EXR", "MP4")
_FILE_FORMAT = {"PNG": "PNG", "EXR": "OPEN_EXR_MULTILAYER", "MP4": "FFMPEG"}
_MEDIA_TYPE = {"PNG": "IMAGE", "EXR": "MULTI_LAYER_IMAGE", "MP4": "VIDEO"}  # Blender 5.0+


def set_format(scene, name):
    """Make `scene` write `name` (one of FORMATS); ValueError if this Blender cannot."""
    if name not in FORMATS:
        raise ValueError(f"format = {name!r} is not one of {', '.join(FORMATS)}")
    if name == "MP4" and not bpy.app.build_options.codec_ffmpeg:
        raise ValueError("format = 'MP4' needs FFmpeg, which this Blender was built without")
    settings = scene.render.image_settings
    if hasattr(settings, "media_type"):  # 5.0 groups file formats by media type
        settings.media_type = _MEDIA_TYPE[name]
    settings.file_format = _FILE_FORMAT[name]
    if name == "PNG":
        settings.color_mode = "RGB"
    elif name == "EXR":
        settings.color_depth = "32"
        settings.exr_codec = "ZIP"
    else:
        ffmpeg = scene.render.ffmpeg
        ffmpeg.format = "MPEG4"
        ffmpeg.codec = "H264"
        ffmpeg.constant_rate_factor = "MEDIUM"
        ffmpeg.audio_codec = "NONE"
        settings.color_mode = "RGB"


def is_video(scene):
    return scene.render.image_settings.file_format == "FFMPEG"
