"""Level of detail: evaluate only the waves a mesh can show, within an error budget.

A mesh with vertex spacing s cannot show waves shorter than 2·s (they alias into false long
waves, and cost time), so the engine never needs more than that. Within what the mesh can show,
a user `tolerance` lets the engine skip more, with a predicted error defined as follows.

The error of leaving out part of the spectrum is the RMS height of the waves left out:
sqrt(m0_cut), m0_cut = ∫ S over the unresolved part of the spectrum (the variance those waves
would add; all modes are independent, so variances add). It is reported relative to the sea's
significant wave height Hs = 4·sqrt(m0): error = sqrt(m0_cut / m0) / 4, so a tolerance of 0.01
means "the left-out waves have an RMS height of 1 % of Hs". Like m0 itself it is an expectation
over the random sea: one seed's realisation scatters around it. "Unresolved" is counted against the
best the mesh can show (the reference), never against waves the mesh would alias anyway:

- FFT tile (side L, N×N): modes sit on the lattice k = (2π/L)·(mx, my), |mx|, |my| ≤ N/2 − 1,
  i.e. cells inside the square |kx|, |ky| < (N/2 − ½)·2π/L. m0_cut is ∫∫ S(k) between that
  square and the reference's: the tile at the full resolution the mesh can show (even
  N ≤ tile_size/s, no power-of-two rounding), or the whole plane without a mesh. Waves
  longer than the tile are a property of tile_size, not of N, and not part of this error.
- Gerstner set from WaveSet.from_spectrum (count waves, one per log-spaced frequency bin): the
  set keeps the variance of its band (Hs is right at any count), but it cannot show frequencies
  outside the span of its waves: their energy is carried by the end waves at the wrong
  wavelength. m0_cut is the expected ∫ S below the lowest wave's frequency and between the
  highest wave's and the mesh's ω(π/s) (∞ without a mesh), over the random draw of those two
  waves inside their bins (from_spectrum draws log-uniformly). It measures the band the set
  reaches, not how finely it samples directions: few waves still look regular.
"""

import functools
import math

import numpy as np

from . import dispersion, ranges, spectra, spreading
from .gerstner import MAX_WAVES, frequency_bins
from .params import MAX_RESOLUTION, MIN_RESOLUTION, check_resolution

_N_THETA = 128  # directions in the polar integral outside the FFT square (midpoint rule)
_N_OMEGA = 384  # log-spaced frequencies per direction, from the edge to 200× it (or ω_p)
_N_DRAWS = 64  # log-uniform positions of a Gerstner set's end waves inside their bins


def mesh_resolution(tile_size, vertex_spacing, power_of_two=True):
    """Largest FFT resolution N a mesh with this vertex spacing can show on a tile of side
    tile_size (both metres): N ≤ tile_size / vertex_spacing, rounded down to a power of two (or
    to an even size with power_of_two=False), clamped to [16, 4096], the engine's range (so a
    mesh coarser than 16 vertices per tile still gets the minimum tile, which it undersamples)."""
    ratio = ranges.check_positive("tile_size", tile_size) / ranges.check_positive(
        "vertex_spacing", vertex_spacing
    )
    if ratio < MIN_RESOLUTION:
        return MIN_RESOLUTION
    if power_of_two:
        n = 2 ** int(math.floor(math.log2(ratio)))
    else:
        n = int(math.floor(ratio))
        n -= n % 2
    return min(n, MAX_RESOLUTION)


def fast_size(limit):
    """Largest even N ≤ limit (and ≥ 16) whose only prime factors are 2, 3 and 5: the sizes
    pocketfft transforms fastest (an even size with a large prime factor, like 254 = 2·127, is
    several times slower than 256)."""
    n = max(MIN_RESOLUTION, min(int(limit), MAX_RESOLUTION))
    n -= n % 2
    while n > MIN_RESOLUTION:
        m = n
        for p in (2, 3, 5):
            while m % p == 0:
                m //= p
        if m == 1:
            return n
        n -= 2
    return MIN_RESOLUTION


def min_wavelength(vertex_spacing):
    """Shortest wavelength (m) a mesh with this vertex spacing shows without aliasing: 2·s."""
    return 2.0 * ranges.check_positive("vertex_spacing", vertex_spacing)


def _square_half_width(tile_size, resolution):
    """Edge |kx| = |ky| (rad/m) of the lattice cells a resolution-N tile keeps."""
    return (resolution / 2 - 0.5) * 2.0 * math.pi / tile_size


@functools.lru_cache(maxsize=256)  # pure in (frozen params, K); UIs ask again and again
def energy_outside_square(params, half_width):
    """∫∫ S(k) dk (m²) over wave vectors with |kx| > K or |ky| > K, K = half_width (rad/m):
    in polar form ∫dθ ∫_{ω(r(θ))}^∞ S(ω)·D(θ; ω) dω with r(θ) = K / max(|cos θ|, |sin θ|)."""
    wp = spectra.peak_frequency(params)
    if wp <= 0 or half_width == math.inf:
        return 0.0
    theta = (np.arange(_N_THETA) + 0.5) * (2.0 * math.pi / _N_THETA) - math.pi
    r = half_width / np.maximum(np.abs(np.cos(theta)), np.abs(np.sin(theta)))
    # Below ω_p/20 every spectrum here is below 1e-9 of m0; 200× above max(edge, ω_p) the ω⁻⁵
    # tail has < 1e-9 of the remainder left. (These grids are within 5e-4 of 4× finer ones.)
    start = np.maximum(dispersion.angular_frequency(r, params.depth), wp / 20.0)
    stop = 200.0 * np.maximum(start, wp)
    u = np.linspace(0.0, 1.0, _N_OMEGA)[None, :]
    log_w = np.log(start)[:, None] + u * np.log(stop / start)[:, None]
    omega = np.exp(log_w)
    s = spectra.frequency_spectrum(params, omega)
    d = spreading.directional_spreading(
        theta[:, None] - params.wind_direction,
        omega,
        wp,
        params.spreading,
        params.swell,
        params.wind_speed,
    )
    f = s * d * omega  # integrand in ln ω
    inner = np.sum(0.5 * (f[:, 1:] + f[:, :-1]) * np.diff(log_w, axis=1), axis=1)
    return float(np.sum(inner) * (2.0 * math.pi / _N_THETA))


def _relative(params, m0_cut):
    m0 = spectra.spectral_moment_m0(params)
    return math.sqrt(max(m0_cut, 0.0) / m0) / 4.0 if m0 > 0 else 0.0


def fft_error(params, resolution=None, vertex_spacing=None):
    """Predicted RMS height error / Hs of an FFT tile at `resolution` (default
    params.resolution) against the same tile at the full resolution the mesh can show
    (mesh_resolution(params.tile_size, vertex_spacing, power_of_two=False)), or against
    unlimited resolution without a mesh. 0 when the resolution reaches the reference."""
    n = check_resolution(params.resolution if resolution is None else resolution)
    ref = math.inf
    if vertex_spacing is not None:
        mesh_n = mesh_resolution(params.tile_size, vertex_spacing, power_of_two=False)
        if n >= mesh_n:
            return 0.0
        ref = _square_half_width(params.tile_size, mesh_n)
    cut = energy_outside_square(params, _square_half_width(params.tile_size, n))
    return _relative(params, cut - energy_outside_square(params, ref))


def fft_resolution(params, tolerance, vertex_spacing=None, power_of_two=True):
    """Smallest FFT resolution whose fft_error ≤ tolerance (a fraction of Hs in (0, 1]), never
    above what the mesh can show (mesh_resolution), nor outside [16, 4096]: powers of two, or
    every even size with power_of_two=False. If even the cap misses the tolerance (no mesh and
    a tiny tolerance, or a power-of-two cap well below the mesh's own resolution), the cap."""
    tol = ranges.check("tolerance", tolerance)
    cap = MAX_RESOLUTION
    if vertex_spacing is not None:
        cap = mesh_resolution(params.tile_size, vertex_spacing, power_of_two)
    if power_of_two:
        sizes = [2**e for e in range(4, 13) if 2**e <= cap]
    else:
        sizes = list(range(MIN_RESOLUTION, cap + 1, 2))
    lo, hi = 0, len(sizes) - 1  # fft_error falls with N: bisect for the first size within tol
    while lo < hi:
        mid = (lo + hi) // 2
        if fft_error(params, sizes[mid], vertex_spacing) <= tol:
            hi = mid
        else:
            lo = mid + 1
    return sizes[lo]


def gerstner_error(params, count, vertex_spacing=None):
    """Predicted RMS height error / Hs of WaveSet.from_spectrum(params, count,
    min_wavelength(vertex_spacing)): the spectrum's expected energy outside the span of its
    waves (see the module docstring), up to the mesh's shortest wave ω(π/s) (∞ without a mesh)."""
    ranges.check_number("count", count, 1, MAX_WAVES, integer=True)
    cut_wl = 0.0 if vertex_spacing is None else min_wavelength(vertex_spacing)
    bins = frequency_bins(params, count, cut_wl)
    if bins is None:  # no sea, or none the mesh can show: nothing is left out of what it shows
        return 0.0
    edges = bins[0]
    wp = spectra.peak_frequency(params)
    grid = spectra.quadrature_grid(wp)
    cdf = spectra.cumulative_energy(params, grid)
    visible = cdf[-1]
    if vertex_spacing is not None:
        omega_mesh = dispersion.angular_frequency(math.pi / vertex_spacing, params.depth)
        visible = float(np.interp(omega_mesh, grid, cdf))
    if count == 1:  # one line carries everything: all the rest is unresolved
        return _relative(params, visible)
    # from_spectrum draws the first and last waves log-uniformly inside their bins: average the
    # energy below the first and above the last over that draw (midpoint rule).
    u = (np.arange(_N_DRAWS) + 0.5) / _N_DRAWS
    first = edges[0] * (edges[1] / edges[0]) ** u
    last = edges[-2] * (edges[-1] / edges[-2]) ** u
    below = np.mean(np.interp(first, grid, cdf))
    above = visible - np.mean(np.interp(last, grid, cdf))
    return _relative(params, below + above)


def gerstner_count(params, tolerance, vertex_spacing=None):
    """Smallest wave count whose gerstner_error ≤ tolerance (fraction of Hs in (0, 1]); use it
    with min_wavelength=min_wavelength(vertex_spacing). MAX_WAVES if none reaches it: without a
    mesh, from_spectrum's 10⁻⁴ quantile tails set a floor of about 0.0035."""
    tol = ranges.check("tolerance", tolerance)
    lo, hi = 1, MAX_WAVES  # the bins' end edges move outwards as the count grows: bisect
    while lo < hi:
        mid = (lo + hi) // 2
        if gerstner_error(params, mid, vertex_spacing) <= tol:
            hi = mid
        else:
            lo = mid + 1
    return lo
