"""Normal-map detail past the cascades: slopes of the waves too short for any cascade's grid.

The last cascade's grid stops at (N/2 − ½)·2π/L_last: 0.8 m waves on the moderate sea, 2.7 m in
the storm. From a camera a few metres up those are many pixels long, so without more the near
field shows a smooth, satin surface whose missing slope sits in the roughness. Two normals-only
FFT tiles continue the spectrum (the same one, the same directional spreading) up to 13× that
wavenumber: level i has side L_last/r^(i+1), r = 2 + φ (the first cascade ratio, irrational
against the other sizes), and keeps the modes of its grid between the previous level's top and
its own disc, so every wave vector still belongs to exactly one tile (the bands continue
cascades.band_limits' chain). Level i starts on ring (N_last/2 − ½)/r ≈ 17.5 of its lattice.

They carry slope only (∂h/∂x, ∂h/∂y), no height, displacement or Jacobian: they shade, they do
not move vertices or make foam (Monahan's whitecap threshold is calibrated on the cascades'
Jacobian). Both levels share one RGBA image of the same resolution, channels (∂h/∂x, ∂h/∂y) of
level 0 in RG and of level 1 in BA, each sampled at its own scale.

Capillarity. dispersion.py is the gravity relation ω² = gk·tanh(kh); above K_M = 370 rad/m
(1.7 cm waves) capillarity dominates, so the detail ends there: a level whose band would start
above it is dropped and the last one is cut at it (the calm lake's 5.4 m finest tile would
otherwise reach 7 mm). The roughness carries what lies beyond (core.slopes)."""

import dataclasses
import math

import numpy as np

from . import checks
from .fft_ocean import DEFAULT_MEMORY_BUDGET, FFTOcean
from .fft_ocean import estimate_memory as tile_memory
from .slopes import K_M

LEVELS = 2  # detail tiles (one RGBA image holds two slope pairs)
RESOLUTION = 128
RATIO = 2.0 + (1.0 + math.sqrt(5.0)) / 2.0  # 2 + φ ≈ 3.618
K_TOP = K_M  # rad/m: gravity waves only
_FIELDS = ("h_x", "h_y")


def plan(last_size, last_top, levels=LEVELS, resolution=RESOLUTION):
    """[(size, (k_min, k_max))] of the detail levels after a last cascade of side `last_size`
    (m) whose band ends at `last_top` (rad/m); shorter than `levels` where the capillary cut
    K_TOP ends the spectrum first."""
    if not (isinstance(levels, (int, np.integer)) and not isinstance(levels, bool)):
        raise ValueError(f"levels = {levels!r} must be an integer in [0, {LEVELS}]")
    if not 0 <= levels <= LEVELS:
        raise ValueError(f"levels = {levels!r} is outside the allowed range [0, {LEVELS}]")
    out, size, low = [], float(last_size), float(last_top)
    for _ in range(levels):
        size /= RATIO
        if low >= K_TOP:
            break
        top = min((resolution / 2 - 0.5) * 2.0 * math.pi / size, K_TOP)
        out.append((size, (low, top)))
        low = top
    return out


def estimate_memory(levels, resolution=RESOLUTION):
    """Bytes of `levels` detail tiles (fft_ocean.estimate_memory, no chop) and their image."""
    return levels * tile_memory(resolution, ("normal",), False) + 16 * resolution**2


@dataclasses.dataclass(frozen=True)
class Level:
    size: float  # m, the tile's side
    band: tuple  # (k_min, k_max) rad/m


class DetailTiles:
    """The detail levels of a sea `params` (an OceanParams) after its last cascade (side
    `last_size` m, band top `last_top` rad/m), with `seeds` (one per level: streams apart from
    the cascades'). Call with t to fill `image`, an (N, N, 4) float32 buffer in Blender's pixel
    order (texel [j, i] = the node at (i, j)·L_i/N of each level), kept between calls."""

    def __init__(
        self,
        params,
        last_size,
        last_top,
        seeds,
        levels=LEVELS,
        resolution=RESOLUTION,
        memory_budget=DEFAULT_MEMORY_BUDGET,
    ):
        self.levels = tuple(Level(s, b) for s, b in plan(last_size, last_top, levels, resolution))
        self.resolution = resolution
        self.tiles = tuple(
            FFTOcean(
                dataclasses.replace(
                    params, tile_size=lv.size, resolution=resolution, seed=seed, choppiness=0.0
                ),
                memory_budget=memory_budget,
                band=lv.band,
            )
            for lv, seed in zip(self.levels, seeds, strict=False)
        )
        self.image = np.zeros((resolution, resolution, 4), np.float32)
        self._targets = [
            {name: (self.image[..., 2 * i + ch], 1.0) for ch, name in enumerate(_FIELDS)}
            for i in range(len(self.tiles))
        ]

    @property
    def top(self):
        """The last level's band top (rad/m), None without levels."""
        return self.levels[-1].band[1] if self.levels else None

    def __call__(self, t):
        t = checks.time(t)
        for tile, targets in zip(self.tiles, self._targets, strict=True):
            tile.write_fields(t, targets)
        return self.image
