"""A large body of water: one spectrum split over up to four FFT tiles ("cascades") of
incommensurate sizes, summed as one surface with exact normals and Jacobian.

Bands. Cascade c is an FFTOcean on a tile of side L_c (L_0 > L_1 > ...) that keeps only the
modes of its lattice with b_c ≤ |k| < b_{c+1}: every wave vector belongs to exactly one
cascade, the bands share their bounds (no overlap, no gap). b_0 = 0 (the largest tile also
keeps everything below its band); b_c = ν·2π/L_c for c ≥ 1: a tile hands the wave vectors
inside its ring ν = BAND_RINGS = 8.4 to the larger tile, whose lattice is L_{c−1}/L_c ≈ 3.6
times finer there (8.4, not 8: a lattice holds 221 points inside radius 8.4 against an area of
221.7, but only 193 inside radius 8 against 201, which makes a band's lattice sum ≈ 4 % high;
at 8.4 every band is within 1 % of its integral). The last cascade keeps everything up to the
disc its grid holds, (N/2 − ½)·2π/L. Bands depend on the sizes only, never on the resolutions,
and each cascade draws its modes per lattice index from its own seed stream (cascade 0 from
`seed` itself): the same seed gives the same waves at every resolution, only the last cascade's
shortest ones come and go. The variance of the sum is the sum of the bands' energies,
∫ S(ω) dω between ω(b_c) and ω(b_{c+1}).

Sizes. L_c/L_{c+1} = 2 + φ, 3 + 1/√2, 1 + √6 (≈ 3.618, 3.707, 3.449: L, L/3.62, L/13.4,
L/46.3): quadratic irrationals from three different fields (√5, √2, √6) whose continued
fractions have only small partial quotients, so no ratio between two sizes is near a rational
with a small denominator: n·‖n·L_i/L_j‖ ≥ 0.108 for every pair and n ≤ 3000 (‖·‖: distance to
the nearest integer; 3.7 = 37/10, say, repeats exactly after 10 tiles). The sum has no period.

Repetition, honestly. A periodic tile repeats its own share f_c of the height variance exactly
at its period, so the height correlation one tile apart is about f_c whatever the other tiles
do. With the peak in the largest tile (the usual split, L_0 ≈ 8 peak wavelengths λ_p) f_0 ≈ 0.9.
Two measures bring every tile's repetition down:
- The largest tile holds only the long flank below the peak: by default b_1 sits where the
  spectrum's cumulative energy reaches LONG_WAVE_SHARE = 10 %, L_1 = ν·2π/b_1 (≈ 10 λ_p; the
  peak on ring ≈ 10.5 of cascade 1) and L_0 = 3.618·L_1 ≈ 38 λ_p (never below 8 λ_p). The
  correlation one L_0 apart is then ≈ f_0 ≈ 0.1. Cost: the largest tile spends its grid on 10 %
  of the energy, so with three cascades the finest tile is ≈ 4.8× larger than in the usual
  split and its grid stops at 4.8× longer waves (a fourth cascade gets to 0.8 λ_p tiles, the
  usual split's three 0.6 λ_p); the slope budget (slopes.py) puts the rest into roughness.
- That moves the peak into cascade 1, which would then repeat every L_1 at a correlation
  ≈ 0.8. So each cascade c ≥ 1 is shown as a smooth blend of its tile T_c and the same tile
  shifted by o_c: cos Φ_c(x)·T_c(x) + sin Φ_c(x)·T_c(x + o_c). The weights have cos² + sin² = 1
  and the copies are decorrelated (o_c is an irrational fraction (0.618, 0.382) of the tile, a
  few peak wavelengths), so the variance is kept; one tile apart Φ has changed by ΔΦ and the
  correlation falls to the mean of cos ΔΦ. Φ_c sums five sinusoids of 0.25–0.6 cycles per tile
  (below). No extra transform: the same texture is fetched twice. The price: the blend is a
  static modulation, so each cascade's spectrum is smeared in k by |∇Φ| (RMS 0.1 of its band's
  lowest wavenumber, less above it), and a wave group crossing a blend zone fades into the
  other copy instead of keeping its envelope; every wave still advances at ω(|k|) of its own
  k. Cascade 0 is not blended: its long waves (rings < 31) would be smeared by a large fraction
  of their k, and its 10 % share repeats at a correlation of only ≈ 0.1.
Measured over 4×4 largest tiles (tests/core/test_cascades.py, U10 = 10 JONSWAP, 4 seeds): one
tile apart a single tile correlates 1.00; the default three cascades 0.06–0.09 one L_0 apart,
≤ 0.10 one L_1 apart, ≤ 0.08 one L_2 apart; without the blend 0.81–0.85 one L_1 apart.

Normals and Jacobian of the sum. Displacements add; the Jacobian of the summed horizontal map
is assembled from the summed derivative fields ∂Dx/∂x, ∂Dx/∂y, ∂Dy/∂x, ∂Dy/∂y (with the
blend's ∂w/∂x terms), not summed per cascade; normals are ∂r/∂x × ∂r/∂y of the summed surface;
foam comes from the summed Jacobian.
"""

import dataclasses
import hashlib
import math

import numpy as np

from . import checks, detail, dispersion, foam, phase, ranges, spectra
from .fft_ocean import DEFAULT_MEMORY_BUDGET, FFTOcean, unit_vectors
from .fft_ocean import estimate_memory as tile_memory
from .params import MAX_RESOLUTION, MIN_RESOLUTION, OceanParams

FIELDS = ("displacement", "normal", "jacobian")
MAX_CASCADES = 4
DEFAULT_COUNT = 3
_PHI = (1.0 + math.sqrt(5.0)) / 2.0
SIZE_RATIOS = (2.0 + _PHI, 3.0 + 1.0 / math.sqrt(2.0), 1.0 + math.sqrt(6.0))
WHITECAP_SAMPLES = 2**15  # points per time of whitecap_threshold's J quantile
BAND_RINGS = 8.4  # ν: a cascade's band starts on ring ν of its lattice (module docstring)
PEAK_WAVELENGTHS = 8.0  # the largest tile spans at least this many peak wavelengths
LONG_WAVE_SHARE = 0.10  # default energy share of the largest tile (the flank below the peak)
DEFAULT_RESOLUTION = 128  # every cascade but the last: its band ends on ring ≤ 31.1, 4.1 texels
# Tile sizes are OceanParams tile sizes.
_SIZE_RANGE = (0.01, 1e5)

# The blend phase Φ_c(u) = A·Σ_j sin(2π q_j·u + θ_cj), u = x/L_c in tiles, phases θ_cj drawn
# from (seed, c). For independent uniform phases the expected height correlation of a blended
# tile at a lattice lag ℓ (whole tiles) is Π_j J0(2A·|sin(π q_j·ℓ)|). These five wave vectors
# (0.25–0.6 cycles per tile, magnitudes irrational multiples of each other, so Φ has no period)
# came from a random search minimising the worst of it over all lags of 1–4 tiles at an RMS
# |∇Φ| of 0.1 of the band's lowest wavenumber ν·2π/L_c: worst 0.013 (lags ≤ 2 tiles: 0.003).
_BLEND_Q = (0.250, 0.410, 0.331, 0.319, 0.598)  # cycles per tile
_BLEND_ANGLES = (0.594, 0.404, 1.592, 3.105, 2.049)  # rad from +x
BLEND_WAVES = len(_BLEND_Q)
BLEND_AMPLITUDE = 1.328  # rad: 0.1·ν / sqrt(Σ q_j²/2)
# The copy's shift, in tiles: the golden ratio's fractions (never a rational point of the tile).
_BLEND_SHIFT = (1.0 / _PHI, 1.0 / _PHI**2)

# Spectral fields of a tile (FFTOcean.spectral_fields names) and what each output needs.
_BASE = ("h", "dx", "dy")
_DERIV = ("h_x", "h_y", "dx_x", "dy_y", "dx_y")


def _check_count(count):
    ok = isinstance(count, (int, np.integer)) and not isinstance(count, bool)
    if not (ok and 1 <= count <= MAX_CASCADES):
        raise ValueError(f"count = {count!r} must be an integer in [1, {MAX_CASCADES}]")
    return int(count)


def _check_size(name, value):
    low, high = _SIZE_RANGE
    if isinstance(value, bool) or not isinstance(value, (int, float, np.number)):
        raise ValueError(f"{name} = {value!r} must be a number in [{low:g}, {high:g}] metres")
    value = float(value)
    if not (math.isfinite(value) and low <= value <= high):
        raise ValueError(f"{name} = {value!r} is outside the allowed range [{low:g}, {high:g}] m")
    return value


def peak_wavelength(params):
    """2π/k_p (m) of `params`' spectrum: k_p = k(ω_p) on the finite-depth dispersion relation.
    inf for a calm."""
    wp = spectra.peak_frequency(params)
    if wp <= 0:
        return math.inf
    return 2.0 * math.pi / float(dispersion.wavenumber(wp, params.depth))


def energy_quantile_wavenumber(params, share):
    """|k| (rad/m) below which the spectrum holds `share` of its energy: ω is monotonic in |k|
    and D(θ; ω) integrates to 1, so the energy below |k| is ∫_0^{ω(k)} S(ω) dω."""
    wp = spectra.peak_frequency(params)
    omega = np.geomspace(wp / 20.0, wp * 200.0, 20000)
    cdf = spectra.cumulative_energy(params, omega)
    w = float(np.interp(share * cdf[-1], cdf, omega))
    return float(dispersion.wavenumber(w, params.depth))


def default_sizes(params, count=DEFAULT_COUNT):
    """Tile sizes (m) from the spectrum: L_1 = ν·2π/b_1 with b_1 the LONG_WAVE_SHARE energy
    quantile in |k|, L_0 = 3.618·L_1 (at least PEAK_WAVELENGTHS peak wavelengths), the rest by
    SIZE_RATIOS. One cascade: a single tile of PEAK_WAVELENGTHS peak wavelengths. A calm sea
    (no peak) takes params.tile_size as L_0."""
    count = _check_count(count)
    lp = peak_wavelength(params)
    if not math.isfinite(lp):
        l0 = params.tile_size
    elif count == 1:
        l0 = PEAK_WAVELENGTHS * lp
    else:
        k_q = energy_quantile_wavenumber(params, LONG_WAVE_SHARE)
        l0 = max(SIZE_RATIOS[0] * BAND_RINGS * 2.0 * math.pi / k_q, PEAK_WAVELENGTHS * lp)
    sizes = [l0]
    for r in SIZE_RATIOS[: count - 1]:
        sizes.append(sizes[-1] / r)
    for i, s in enumerate(sizes):
        if not _SIZE_RANGE[0] <= s <= _SIZE_RANGE[1]:
            raise ValueError(
                f"sizes[{i}] = {s!r} m (chosen from the spectrum) is outside the allowed range "
                f"[{_SIZE_RANGE[0]:g}, {_SIZE_RANGE[1]:g}] m; pass sizes explicitly or use fewer "
                f"cascades"
            )
    return tuple(sizes)


def band_limits(sizes, resolutions):
    """((k_min, k_max), ...) rad/m of each cascade: 0, ν·2π/L_1, ..., ν·2π/L_{C−1}, and the
    last grid's disc (N/2 − ½)·2π/L. ValueError if a grid cannot hold its band."""
    count = len(sizes)
    lower = [0.0] + [BAND_RINGS * 2.0 * math.pi / s for s in sizes[1:]]
    top = (resolutions[-1] / 2 - 0.5) * 2.0 * math.pi / sizes[-1]
    upper = lower[1:] + [top]
    for c in range(count):
        disc = (resolutions[c] / 2 - 0.5) * 2.0 * math.pi / sizes[c]
        if upper[c] > disc * (1 + 1e-12) or upper[c] <= lower[c]:
            rings = upper[c] * sizes[c] / (2.0 * math.pi)
            if c == count - 1:  # its disc must reach past its band's start: N/2 − ½ > ν
                need = 2 * math.floor(BAND_RINGS + 0.5) + 2
            else:  # its disc must hold its band: N/2 − ½ ≥ the band's top ring
                need = 2 * math.ceil(rings + 0.5)
            raise ValueError(
                f"resolutions[{c}] = {resolutions[c]} cannot hold cascade {c}'s band up to "
                f"{upper[c]:.4g} rad/m (ring {rings:.1f} of its {sizes[c]:.4g} m tile): it must "
                f"be an even integer in [{need}, {MAX_RESOLUTION}]"
            )
    return tuple(zip(lower, upper, strict=True))


def cascade_seed(seed, index):
    """Seed stream of cascade `index`: `seed` itself for cascade 0 (a single cascade is the
    classic tile), else a hash of (seed, index) in [0, 2³¹), the seed range (core.ranges)."""
    if index == 0:
        return int(seed)
    digest = hashlib.blake2b(f"ocean_gerstner cascade {seed} {index}".encode(), digest_size=4)
    return int.from_bytes(digest.digest(), "little") >> 1


def _blend_phases(seed, index):
    """θ_cj in [0, 2π) of cascade `index`'s blend sinusoids, from (seed, index)."""
    digest = hashlib.blake2b(
        f"ocean_gerstner blend {seed} {index}".encode(), digest_size=4 * BLEND_WAVES
    ).digest()
    u = np.frombuffer(digest, dtype="<u4").astype(np.float64) / 2.0**32
    return 2.0 * math.pi * u


def estimate_memory(resolutions, points=0, fields=FIELDS, chop=True, exact=False):
    """Peak bytes: every cascade's FFTOcean (fft_ocean.estimate_memory), plus for `points`
    sample points what a sampler keeps (per cascade and copy a 64 B gather table, 32 B of blend
    weights; the sums and outputs) and the largest per-cascade transient (two copies' (M, 4, F)
    corner takes and products, 6·8·F B each; float64). Exact sums add their chunked
    (points × modes) tables."""
    grids = sum(tile_memory(n, FIELDS, chop) for n in resolutions)
    kept = len(resolutions) * (2 * 64 + 32) + 8 * (len(_SUMMED) + 7 + 2)
    transient = 2 * 6 * 8 * len(_BASE + _DERIV)
    extra = 3 * CascadeSampler._CHUNK_BYTES if exact and points else 0
    return int(grids + points * (kept + transient) + extra)


class CascadeOcean:
    """`count` FFT cascades of one OceanParams (its tile_size and resolution are not used,
    except tile_size as L_0 of a calm sea). `sizes`: None (from the spectrum, default_sizes), a
    single L_0 (the rest by SIZE_RATIOS), or `count` decreasing sizes in metres. `resolutions`:
    `count` even grid sizes, default 128 for every cascade but the last, params.resolution
    for the last (which sets the shortest wave). `decorrelate` blends cascades ≥ 1 with a
    shifted copy of themselves (see the module docstring); False gives the plain periodic sum.
    `detail_levels` (0 to 2) normals-only tiles continue the spectrum past the last cascade for
    the renderer's normal maps (core.detail, `self.detail`); the sums here leave them out."""

    def __init__(
        self,
        params,
        count=DEFAULT_COUNT,
        sizes=None,
        resolutions=None,
        decorrelate=True,
        memory_budget=DEFAULT_MEMORY_BUDGET,
        detail_levels=detail.LEVELS,
    ):
        if not isinstance(params, OceanParams):
            raise ValueError(f"params must be an OceanParams, got {type(params).__name__}")
        count = _check_count(count)
        if not isinstance(decorrelate, bool):
            raise ValueError(f"decorrelate = {decorrelate!r} must be True or False")
        self.params, self.count, self.decorrelate = params, count, decorrelate
        self.sizes = self._sizes(params, count, sizes)
        self.resolutions = self._resolutions(params, count, resolutions)
        self.bands = band_limits(self.sizes, self.resolutions)
        self.seeds = tuple(cascade_seed(params.seed, c) for c in range(count))
        chop = params.choppiness > 0
        levels = len(detail.plan(self.sizes[-1], self.bands[-1][1], detail_levels))
        need = estimate_memory(self.resolutions, 0, FIELDS, chop) + detail.estimate_memory(levels)
        if need > memory_budget:
            raise ValueError(
                f"resolutions = {self.resolutions} need about {need / 2**30:.2f} GiB, over the "
                f"memory budget of {memory_budget / 2**30:.2f} GiB; use smaller grids"
            )
        self.oceans = tuple(
            FFTOcean(
                dataclasses.replace(params, tile_size=s, resolution=n, seed=seed),
                memory_budget=memory_budget,
                band=band,
            )
            for s, n, seed, band in zip(
                self.sizes, self.resolutions, self.seeds, self.bands, strict=True
            )
        )
        self.detail = detail.DetailTiles(
            params,
            self.sizes[-1],
            self.bands[-1][1],
            [cascade_seed(params.seed, MAX_CASCADES + i) for i in range(detail_levels)],
            detail_levels,
            memory_budget=memory_budget,
        )
        self.memory_budget = memory_budget
        self._cache = {}
        self._blend = tuple(
            self._blend_parameters(c) if (decorrelate and c > 0) else None for c in range(count)
        )

    @staticmethod
    def _sizes(params, count, sizes):
        if sizes is None:
            return default_sizes(params, count)
        if isinstance(sizes, (int, float, np.number)) and not isinstance(sizes, bool):
            out = [_check_size("sizes", sizes)]
            for r in SIZE_RATIOS[: count - 1]:
                out.append(_check_size("sizes (derived)", out[-1] / r))
            return tuple(out)
        try:
            sizes = list(sizes)
        except TypeError:
            raise ValueError(
                f"sizes = {sizes!r} must be None, a number or {count} numbers in metres"
            ) from None
        if len(sizes) != count:
            raise ValueError(f"sizes = {sizes!r} must hold count = {count} values, decreasing")
        out = tuple(_check_size(f"sizes[{i}]", s) for i, s in enumerate(sizes))
        for i in range(1, count):
            if not out[i] < out[i - 1]:
                raise ValueError(
                    f"sizes[{i}] = {out[i]!r} must be smaller than sizes[{i - 1}] = "
                    f"{out[i - 1]!r}: sizes are strictly decreasing"
                )
        return out

    @staticmethod
    def _resolutions(params, count, resolutions):
        if resolutions is None:
            return (DEFAULT_RESOLUTION,) * (count - 1) + (params.resolution,)
        try:
            resolutions = list(resolutions)
        except TypeError:
            raise ValueError(
                f"resolutions = {resolutions!r} must be None or {count} even integers"
            ) from None
        if len(resolutions) != count:
            raise ValueError(
                f"resolutions = {resolutions!r} must hold count = {count} even integers in "
                f"[{MIN_RESOLUTION}, {MAX_RESOLUTION}]"
            )
        for i, n in enumerate(resolutions):
            ok = isinstance(n, (int, np.integer)) and not isinstance(n, bool)
            if not (ok and MIN_RESOLUTION <= n <= MAX_RESOLUTION and n % 2 == 0):
                raise ValueError(
                    f"resolutions[{i}] = {n!r} must be an even integer in "
                    f"[{MIN_RESOLUTION}, {MAX_RESOLUTION}]"
                )
        return tuple(int(n) for n in resolutions)

    def _blend_parameters(self, c):
        size = self.sizes[c]
        angles = np.asarray(_BLEND_ANGLES)
        q = np.stack([np.cos(angles), np.sin(angles)], axis=-1) * np.asarray(_BLEND_Q)[:, None]
        return {
            "amplitude": BLEND_AMPLITUDE,
            "wavevectors": 2.0 * math.pi * q / size,  # rad/m
            "phases": _blend_phases(self.params.seed, c),
            "shift": np.asarray(_BLEND_SHIFT) * size,  # m
        }

    def blend_parameters(self, index):
        """What a shader needs to blend cascade `index` like sample() does, or None (cascade 0,
        or decorrelate=False): Φ(x) = amplitude·Σ_j sin(wavevectors[j]·x + phases[j]); shown
        field cos Φ·T(x) + sin Φ·T(x + shift)."""
        b = self._blend[index]
        return (
            None if b is None else {k: np.array(v) if k != "amplitude" else v for k, v in b.items()}
        )

    @property
    def band_energies(self):
        """Expected height variance (m²) of each cascade over random draws: Σ S(k)·Δk² over the
        wave vectors it keeps, both k and −k (a band of the continuum holds ∫ S(ω) dω over its
        ω range; the lattice sum is its Riemann sum)."""
        out = []
        for o in self.oceans:
            kx, ky, _, _, omega = (np.asarray(a) for a in o.modes)
            live = omega > 0
            kx, ky = kx[live], ky[live]
            # Row ky = 0 holds both k and −k; every other row stands for its mirror too.
            w = np.where(ky > 0, 1.0, 0.5)
            pair = spectra.wavevector_spectrum(self.params, kx, ky)
            pair = pair + spectra.wavevector_spectrum(self.params, -kx, -ky)
            out.append(float(np.sum(w * pair)) * (2.0 * math.pi / o.tile_size) ** 2)
        return tuple(out)

    def tiles(self, t, dtype=np.float32):
        """Each cascade's fields on its own N×N grid (node [i, j] at (i, j)·L/N), the images the
        renderer uploads: "displacement" (N, N, 3) = (λDx, λDy, h); "slope" (N, N, 2) =
        (∂h/∂x, ∂h/∂y); "jacobian_terms" (N, N, 3) = (λ∂Dx/∂x, λ∂Dy/∂y, λ∂Dx/∂y) (on a tile
        ∂Dy/∂x = ∂Dx/∂y). Sum them over cascades (blended as blend_parameters says) and
        assemble() gives the surface's normal and Jacobian."""
        t = checks.time(t)
        chop = self.params.choppiness
        out = []
        for o in self.oceans:
            f = o.spectral_fields(t, _BASE + _DERIV)
            n = o.resolution
            disp = np.empty((n, n, 3), dtype=dtype)
            disp[..., 0], disp[..., 1], disp[..., 2] = chop * f["dx"], chop * f["dy"], f["h"]
            slope = np.stack([f["h_x"], f["h_y"]], axis=-1).astype(dtype)
            jt = np.stack([chop * f["dx_x"], chop * f["dy_y"], chop * f["dx_y"]], axis=-1)
            out.append({"displacement": disp, "slope": slope, "jacobian_terms": jt.astype(dtype)})
        return out

    def sampler(self, points_xy, footprint=None, interpolation="bilinear"):
        """A CascadeSampler for fixed (M, 2) rest points: gather tables and blend weights are
        built once; call .evaluate(t, fields) per frame."""
        return CascadeSampler(self, points_xy, footprint, interpolation)

    def sample(self, points_xy, t, fields=FIELDS, dtype=np.float64, **kwargs):
        """The summed fields at (M, 2) rest points (each tile sampled periodically): see
        CascadeSampler.evaluate; keyword arguments go to sampler()."""
        return self.sampler(points_xy, **kwargs).evaluate(t, fields, dtype)

    def whitecap_threshold(self, softness=foam.SOFTNESS):
        """The foam threshold (on J) at which the sea's instantaneous foam covers Monahan's
        whitecap fraction W(U10) (foam.whitecap_fraction): the share of the surface with
        coverage ≥ ½, i.e. J ≤ threshold − softness/2, is W. Measured on the summed surface
        (every cascade shown, as near the camera) at WHITECAP_SAMPLES points spread over the
        largest tile at two times; cached. A fixed threshold cannot follow W: the tiles scale
        with the peak wavelength, so the resolved slope variance, and with it the Jacobian's
        spread, hardly changes with the wind (≈ 0.009 at 10 and at 25 m/s), while W grows like
        U10^3.4. A sea with nothing to compress (calm, or no chop: J ≡ 1) gets the lowest
        threshold, no foam."""
        softness = ranges.check("foam_softness", softness, "softness")
        key = ("whitecap", softness)
        if key not in self._cache:
            rng = np.random.default_rng([self.params.seed, 9])
            pts = rng.uniform(0.0, self.sizes[0], (WHITECAP_SAMPLES, 2))
            sampler = self.sampler(pts)
            j = np.concatenate([sampler.evaluate(t, ("jacobian",))["jacobian"] for t in (0, 61.8)])
            w = foam.whitecap_fraction(self.params.wind_speed)
            half = float(np.quantile(j, w))
            if np.mean(j <= half) > 2.0 * w + 1e-3:  # ties: no spread to put a threshold in
                self._cache[key] = ranges.RANGES["foam_threshold"].low
            else:
                self._cache[key] = half + softness / 2.0
        return self._cache[key]

    def foam_history(self, sampler, threshold=0.4, softness=0.3, decay_time=2.0):
        """Persistent foam at a sampler's points, from the summed Jacobian."""

        def jacobian_at(s):
            return sampler.evaluate(s, ("jacobian",))["jacobian"]

        return foam.FoamHistory(jacobian_at, threshold, softness, decay_time)


def visible_cascades(bands, spacing):
    """Indices of the cascades a vertex spacing or pixel footprint `spacing` (m) can show: those
    with a wave longer than 2·spacing, i.e. k_min < π/spacing (the largest always). The others'
    waves are all shorter than what the mesh or pixel resolves: skip them there (their slope
    variance belongs in the roughness, see slopes.py)."""
    ok = isinstance(spacing, (int, float, np.number)) and not isinstance(spacing, bool)
    s = float(spacing) if ok else math.nan
    if not (math.isfinite(s) and s > 0):
        raise ValueError(f"spacing = {spacing!r} is outside the allowed range (0, inf) metres")
    return tuple(c for c, (k_min, _) in enumerate(bands) if c == 0 or k_min < math.pi / s)


def assemble(s, fields, chop, dtype=np.float64):
    """Normal and Jacobian of the surface r(x) = (x + Dx, y + Dy, h) from SUMMED fields `s`:
    "h", "dx", "dy" (λ applied), "h_x", "h_y", and "dx_x", "dx_y", "dy_x", "dy_y" (∂D/∂x of
    the summed D, λ applied). J = (1 + ∂Dx/∂x)(1 + ∂Dy/∂y) − ∂Dx/∂y·∂Dy/∂x; n = r_x × r_y."""
    out = {}
    if "displacement" in fields:
        m = s["h"].shape[0]
        disp = np.zeros((m, 3), dtype=dtype)
        if chop:
            disp[:, 0], disp[:, 1] = s["dx"], s["dy"]
        disp[:, 2] = s["h"]
        out["displacement"] = disp
    if "normal" in fields or "jacobian" in fields:
        if chop:
            jxx, jyy = 1.0 + s["dx_x"], 1.0 + s["dy_y"]
            jxy, jyx = s["dx_y"], s["dy_x"]
            jac = jxx * jyy - jxy * jyx
        else:
            jac = np.ones_like(s["h_x"])
        if "jacobian" in fields:
            out["jacobian"] = jac.astype(dtype)
        if "normal" in fields:
            hx, hy = s["h_x"], s["h_y"]
            if chop:
                # r_x = (1 + Dx_x, Dy_x, h_x), r_y = (Dx_y, 1 + Dy_y, h_y)
                nx = jyx * hy - hx * jyy
                ny = hx * jxy - jxx * hy
            else:
                nx, ny = -hx, -hy
            out["normal"] = unit_vectors(nx, ny, jac, dtype)
    return out


class CascadeSampler:
    """Sampling of a CascadeOcean at fixed rest points. interpolation "bilinear" gathers each
    tile's grid periodically (what a texture lookup does); "exact" sums each cascade's modes at
    the points (the trigonometric polynomial the grid stands for; M × modes work, a reference).
    `footprint` (scalar or (M,), metres): a cascade is left out at points where
    visible_cascades would skip it."""

    _CHUNK_BYTES = 32 * 2**20  # exact sums: bound the (points × modes) tables

    def __init__(self, ocean, points_xy, footprint=None, interpolation="bilinear"):
        if interpolation not in ("bilinear", "exact"):
            raise ValueError(f"interpolation = {interpolation!r} is not one of bilinear, exact")
        pts = checks.points(points_xy)
        m = pts.shape[0]
        need = estimate_memory(
            ocean.resolutions, m, FIELDS, ocean.params.choppiness > 0, interpolation == "exact"
        )
        if need > ocean.memory_budget:
            raise ValueError(
                f"points_xy with {m} points need about {need / 2**30:.2f} GiB, over the memory "
                f"budget of {ocean.memory_budget / 2**30:.2f} GiB; sample fewer points at a time"
            )
        self.ocean, self.count, self.interpolation = ocean, m, interpolation
        if footprint is None:
            active = [None] * ocean.count
        else:
            fp = np.broadcast_to(np.asarray(footprint, dtype=np.float64), (m,))
            bad = np.flatnonzero(~(np.isfinite(fp) & (fp > 0)))
            if bad.size:
                raise ValueError(
                    f"footprint = {float(fp[bad[0]])!r} (point {bad[0]}) is outside the allowed "
                    f"range (0, inf) metres"
                )
            active = [None] + [np.flatnonzero(k_min < math.pi / fp) for k_min, _ in ocean.bands[1:]]
        self._parts = []
        for c, o in enumerate(ocean.oceans):
            idx = active[c]
            p = pts if idx is None else pts[idx]
            if p.shape[0] == 0:
                self._parts.append(None)
                continue
            blend = ocean._blend[c]
            where = [p] if blend is None else [p, p + blend["shift"]]
            part = {"index": idx, "gather": [self._gather(o, q) for q in where]}
            if blend is not None:
                arg = phase.wrapped(p @ blend["wavevectors"].T + blend["phases"])
                a = blend["amplitude"]
                phi = a * np.sin(arg).sum(axis=1)
                grad = a * np.cos(arg) @ blend["wavevectors"]  # (M, 2): ∂Φ/∂x, ∂Φ/∂y
                part["weights"] = (np.cos(phi), np.sin(phi), np.ascontiguousarray(grad.T))
            self._parts.append(part)

    def _gather(self, ocean, points):
        if self.interpolation == "bilinear":
            return BilinearGather(points, ocean.tile_size, ocean.resolution)
        kx, ky, _, _, omega = (np.asarray(a) for a in ocean.modes)
        live = omega > 0  # the modes the cascade keeps (ω = 0 marks dropped ones)
        k = np.stack([kx[live], ky[live]], axis=-1)
        # Row ky = 0 holds both k and −k; every other row stands for its mirror too.
        weight = np.where(k[:, 1] > 0, 2.0, 1.0)
        return {"points": points, "k": k, "weight": weight, "live": live}

    def _values(self, ocean, gathers, t, names):
        """[(F, M) values of the named tile fields (λ applied to the D terms) at each gather's
        points]: one transform (or one set of mode coefficients) serves both copies."""
        chop = self.ocean.params.choppiness
        scale = np.array([chop if n.startswith("d") else 1.0 for n in names])
        if isinstance(gathers[0], BilinearGather):
            f = ocean.spectral_fields(t, names)
            n = ocean.resolution
            stack = np.empty((n * n, len(names)))
            for i, name in enumerate(names):
                np.multiply(f[name].reshape(-1), scale[i], out=stack[:, i])
            return [np.ascontiguousarray(g(stack).T) for g in gathers]
        g0 = gathers[0]
        kx, ky = g0["k"][:, 0], g0["k"][:, 1]
        kk = np.hypot(kx, ky)
        ux, uy = 1j * kx / kk, 1j * ky / kk
        mult = {
            "h": np.ones_like(kk, dtype=np.complex128),
            "dx": ux,
            "dy": uy,
            "h_x": 1j * kx,
            "h_y": 1j * ky,
            "dx_x": 1j * kx * ux,
            "dy_y": 1j * ky * uy,
            "dx_y": 1j * ky * ux,
        }
        ht = ocean.spectrum(t)[g0["live"]] * g0["weight"]
        coef = np.stack([mult[n] * ht for n in names], axis=-1) * scale  # (K, F)
        chunk = max(1, int(self._CHUNK_BYTES // (16 * max(1, kk.size))))
        out = []
        for g in gathers:
            pts = g["points"]
            v = np.empty((pts.shape[0], len(names)))
            for i in range(0, pts.shape[0], chunk):
                arg = phase.wrapped(pts[i : i + chunk] @ g0["k"].T)
                v[i : i + chunk] = np.cos(arg) @ coef.real - np.sin(arg) @ coef.imag
            out.append(np.ascontiguousarray(v.T))
        return out

    def evaluate(self, t, fields=FIELDS, dtype=np.float64):
        """Summed fields at time t (s): "displacement" (M, 3) m, "normal" (M, 3) unit normals
        of the summed surface, "jacobian" (M,) of the summed horizontal map."""
        fields = checks.fields(fields, FIELDS)
        t = checks.time(t)
        chop = self.ocean.params.choppiness
        base = ("h",) + (("dx", "dy") if chop else ())
        deriv = ("h_x", "h_y") if "normal" in fields else ()
        if chop and ("normal" in fields or "jacobian" in fields):
            deriv += ("dx_x", "dy_y", "dx_y")
        sums = {n: np.zeros(self.count) for n in _SUMMED}
        for o, part in zip(self.ocean.oceans, self._parts, strict=True):
            if part is None:
                continue
            blended = "weights" in part
            # A blend's derivatives need the blended fields themselves (the ∂w/∂x terms).
            names = (base if ("displacement" in fields or (blended and deriv)) else ()) + deriv
            if not names:
                continue
            vals = self._values(o, part["gather"], t, names)
            fields_c = _tile_terms(names, vals, part.get("weights"))
            idx = part["index"]
            for name, value in fields_c.items():
                if idx is None:
                    sums[name] += value
                else:
                    sums[name][idx] += value
        return assemble(sums, fields, chop, dtype)


# Summed fields: D and h, the slope, and the four entries of ∂D/∂x (λ applied).
_SUMMED = ("h", "dx", "dy", "h_x", "h_y", "dx_x", "dx_y", "dy_x", "dy_y")


def _tile_terms(names, vals, weights):
    """One cascade's contribution to the summed fields at its points, from the tile values
    `vals` ([(F, M)] at x, and at x + shift when blended; λ applied) of the fields `names`."""
    col = {n: i for i, n in enumerate(names)}
    if weights is None:
        (v,) = vals
        out = {n: v[i] for n, i in col.items()}
        if "dx_y" in col:
            out["dy_x"] = out["dx_y"]  # on a tile D = ∇(…): ∂Dy/∂x = ∂Dx/∂y
        return out
    cw, sw, grad = weights
    a, b = vals
    out = {n: cw * a[i] + sw * b[i] for n, i in col.items()}
    if "dx_y" in col:
        out["dy_x"] = out["dx_y"]
    # ∂/∂x_j of cos Φ·A + sin Φ·B adds ∂_jΦ·(cos Φ·B − sin Φ·A): the blend's own slope.
    for field, (gx, gy) in (
        ("h", ("h_x", "h_y")),
        ("dx", ("dx_x", "dx_y")),
        ("dy", ("dy_x", "dy_y")),
    ):
        if gx in out:
            turn = cw * b[col[field]] - sw * a[col[field]]
            out[gx] = out[gx] + grad[0] * turn
            out[gy] = out[gy] + grad[1] * turn
    return out


class BilinearGather:
    """Periodic bilinear gather of (N², F) tile stacks at (M, 2) rest points; node [i, j] rests
    at (i, j)·L/N (GridSampler's convention). The stack's rows are [x, y] (row i·N + j), or with
    `rows_are_y` Blender's pixel order (row j·N + i). One (M, 4, F) take and a batched 4-term
    product: about 3× faster than four separate corner gathers. `index` (M, 4) and `weights`
    (M, 4) are the corners and their weights."""

    def __init__(self, points, tile_size, resolution, rows_are_y=False):
        n = resolution
        u = np.remainder(points / tile_size * n, n)
        i0 = np.floor(u).astype(np.int64)
        frac = u - i0
        i0 %= n  # u can round up to n
        i1 = (i0 + 1) % n
        fx, fy = frac[:, 0], frac[:, 1]
        sx, sy = (1, n) if rows_are_y else (n, 1)
        self.index = np.stack(
            [
                i0[:, 0] * sx + i0[:, 1] * sy,
                i1[:, 0] * sx + i0[:, 1] * sy,
                i0[:, 0] * sx + i1[:, 1] * sy,
                i1[:, 0] * sx + i1[:, 1] * sy,
            ],
            axis=-1,
        )
        self.weights = np.stack(
            [(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy], axis=-1
        )

    def __call__(self, stack):
        corners = np.take(stack, self.index, axis=0)  # (M, 4, F)
        return np.matmul(self.weights[:, None, :], corners)[:, 0, :]
