"""What the engine evaluates for one ocean mesh: its parameters after level of detail.

The mesh decides what can be seen: with vertex spacing s no wave shorter than 2·s is
evaluated (it would alias, and cost), so the FFT tile never exceeds the resolution the mesh can
show and Gerstner sets stop at wavelength 2·s. With "Auto Detail" on, the core's error budget
(core.lod, a fraction of Hs) picks the FFT resolution or the Gerstner wave count instead of the
user's value. Decisions are cached: the lod integrals take tenths of a second, frames need none.
"""

import functools
from dataclasses import dataclass, replace

from ..core import lod
from .properties import ocean_params


@dataclass(frozen=True)
class Detail:
    params: object  # core.OceanParams with the resolution the tile uses
    wave_count: int  # Gerstner waves drawn from the spectrum
    min_wavelength: float  # m: shorter Gerstner waves are not drawn
    vertex_spacing: float  # m
    limited_by_mesh: bool  # the FFT resolution was lowered to what the mesh can show


def engine_detail(values, render=False):
    """The Detail of an ocean whose settings are `values` (properties.settings_values), for the
    viewport or the render. Raises the core's ValueError on bad values."""
    n = values["render_vertex_resolution" if render else "vertex_resolution"]
    spacing = float(values["size"]) / (n - 1)
    tolerance = float(values["tolerance"]) if values["use_tolerance"] else None
    return _detail(
        ocean_params(values, render), values["model"], spacing, int(values["wave_count"]), tolerance
    )


@functools.lru_cache(maxsize=64)
def _detail(params, model, spacing, wave_count, tolerance):
    shortest = lod.min_wavelength(spacing)
    if model == "GERSTNER" and tolerance is not None:
        wave_count = lod.gerstner_count(params, tolerance, spacing)
    mesh_n = lod.fast_size(lod.mesh_resolution(params.tile_size, spacing, power_of_two=False))
    wanted = params.resolution
    if model == "FFT" and tolerance is not None:
        wanted = lod.fft_resolution(params, tolerance, spacing)
    resolution = min(wanted, mesh_n)
    return Detail(
        replace(params, resolution=resolution),
        wave_count,
        shortest,
        spacing,
        limited_by_mesh=model == "FFT" and resolution < wanted,
    )
