"""The wave engine: numpy only, never bpy (usable and tested in any Python)."""

from . import dispersion, foam, lod, models, ranges, spectra, spreading
from .fft_ocean import FFTOcean, estimate_memory
from .gerstner import WaveSet
from .params import OceanParams
from .sampling import GridSampler

__all__ = [
    "FFTOcean",
    "GridSampler",
    "OceanParams",
    "WaveSet",
    "dispersion",
    "estimate_memory",
    "foam",
    "lod",
    "models",
    "ranges",
    "spectra",
    "spreading",
]
