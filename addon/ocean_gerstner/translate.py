"""An ocean's settings translated into what the engine takes, without bpy.

`s` is anything that has the ocean settings as attributes under the Blender property names:
an object's `obj.ocean_gerstner`, or a namespace of preset values (presets are validated
through here before anything is applied).
"""

import functools
import math

from .core import OceanParams, loop, models


def ocean_params(s, render=False):
    """OceanParams of the settings (the render FFT resolution with render=True, for models that
    render finer); raises the core's ValueError on bad values."""
    finer = render and model_of(s).finer_render
    return _params(
        s.spectrum,
        float(s.wind_speed),
        float(s.wind_direction),
        float(s.fetch),
        float(s.depth) if s.use_finite_depth else math.inf,
        s.spreading,
        float(s.swell),
        float(s.tile_size),
        int(s.render_resolution if finer else s.resolution),
        float(s.choppiness),
        int(s.seed),
        s.jonswap_normalisation,
        float(s.loop_period),
    )


@functools.lru_cache(maxsize=32)  # frames rebuild the same parameters: validate them once
def _params(
    spectrum,
    wind_speed,
    wind_direction,
    fetch,
    depth,
    spreading,
    swell,
    tile_size,
    resolution,
    choppiness,
    seed,
    jonswap_normalisation,
    loop_period,
):
    return OceanParams(
        spectrum=spectrum,
        wind_speed=wind_speed,
        wind_direction=wind_direction,
        fetch=fetch,
        depth=depth,
        spreading=spreading,
        swell=swell,
        tile_size=tile_size,
        resolution=resolution,
        choppiness=choppiness,
        seed=seed,
        jonswap_normalisation=jonswap_normalisation,
        loop_period=loop_period,
    )


def model_of(s):
    """The core model class the settings select."""
    return models.get(s.model)


def vertex_count(s, render=False):
    """Vertices per side of the ocean's grid."""
    return s.render_vertex_resolution if render else s.vertex_resolution


def engine_detail(s, render=False):
    """What the selected model evaluates for the ocean's mesh (core.models.Detail), for the
    viewport or the render. Raises the core's ValueError on bad values."""
    spacing = float(s.size) / (vertex_count(s, render) - 1)
    tolerance = float(s.tolerance) if s.use_tolerance else None
    model = model_of(s)
    options = {name: getattr(s, name) for name in model.options}  # the model's own settings
    return model.choose_detail(
        ocean_params(s, render),
        spacing,
        int(s.wave_count),
        tolerance,
        plane_size=float(s.size),
        **options,
    )


def engine_summary(s, render=False):
    """The model and what its engine evaluates (the panel's line), e.g. "SEED_REPORT, Froude
    scale s = 64: lengths × 64, time × 8"; raises the core's ValueError on bad values."""
    text = model_of(s).describe(engine_detail(s, render))
    return f"{s.model}, {text}" if text else s.model


def foam_settings(s):
    """(threshold, decay time) of the persistent foam, or None with foam off."""
    return (s.foam_threshold, s.foam_decay_time) if s.foam_enabled else None


def check_loop(s, fps):
    """ValueError naming loop_period unless the loop (if on) spans at least 2 scene frames."""
    if s.loop_period and s.time_speed:
        loop.check_period(float(s.loop_period), fps / abs(s.time_speed))


def ocean_time(frame, fps, s):
    """Ocean time in seconds at a (sub)frame of a scene running at `fps`."""
    return frame / fps * s.time_speed + s.time_offset
