"""The sea at world points: height, displacement, normal and velocity where an object floats.

A wave model moves each rest point x0 to x0 + D(x0, t). With choppiness the horizontal part D_h
is not zero, so the surface above a world point p is the one that left the rest point x0 solving

    x0 + D_h(x0, t) = p.

`query` solves it by Newton's method with the horizontal Jacobian I + ∂D_h/∂x0, started from one
fixed-point step x0 = p − D_h(p) and damped by step halving where a step would not reduce the
residual; it then reports the height D_z(x0), the full displacement, the unit normal and the
velocity ∂D/∂t of that surface point (at fixed x0: the water particle's velocity). Newton, not the
plain fixed point x0 ← p − D_h(x0): that one contracts only by ‖∂D_h/∂x0‖ per step, which for a
Gerstner set with Σ Q k A = 0.95 is up to 0.95, i.e. hundreds of steps for a micrometre.

Any model plugs in by providing the `Surface` protocol (two methods, exact values at arbitrary
rest points); `WaveSetSurface` and `FFTSurface` adapt the two models the core has, and
`SurfaceSum` adds surfaces (e.g. FFT cascades of several tile sizes); `band_limited` drops a
surface's short waves for what averages over a footprint (floating hulls). Where the surface folds
(J = det(I + ∂D_h/∂x0) < 0, choppiness beyond the no-loop limit) several rest points reach p; the
query returns the one Newton reaches from its start and reports J so a caller can tell.
"""

import dataclasses
import math
import weakref
from typing import Protocol, runtime_checkable

import numpy as np

from . import blas, checks, phase
from .fft_ocean import FFTOcean, unit_vectors
from .gerstner import WaveSet
from .report_waves import ReportWaves

DEFAULT_TOLERANCE = 1e-6  # metres of |x0 + D_h(x0) − p|: heights then err by < slope × 1 µm
MAX_ITERATIONS = 30
_CHUNK = 4096  # points per block of the Gerstner sums: bounds (points × waves) temporaries
_FFT_BLOCK_BYTES = 32 * 2**20  # bound of the direct Fourier sum's per-block temporaries
_GROUPED_POINTS = 4096  # points heights_at solves at once (hulls: a few per time)
DEFAULT_MEMORY_BUDGET = 2**30  # bytes an FFTSurface may hold
_BANDS_KEPT = 4  # band-limited copies kept per surface (one per footprint size in use)
# A band-limited surface sums in single precision: ~1e-7 of a sea of metres, under 1 µm, for
# hulls that sample it to 0.1 mm; half the memory traffic of a hull's solve, its main cost.
_BAND_COMPLEX = np.complex64


@runtime_checkable
class Surface(Protocol):
    """What a wave model provides to be queried: exact values at arbitrary rest points (M, 2).

    `period` is the side of the square tile the model repeats on (metres), or None."""

    period: float | None

    def displacement_and_jacobian(self, points_xy, t):
        """(D, G): displacement D (M, 3) in metres at the rest points and time t, and its
        derivative G (M, 3, 2) with respect to the rest position, G[:, i, j] = ∂D_i/∂x0_j."""

    def velocity(self, points_xy, t):
        """∂D/∂t (M, 3) in m/s at fixed rest points: the surface particle's velocity."""


# Optional, for solving many times at once (`heights_at`): `at_times(times (K,))` returning an
# object whose `horizontal(points (K, P, 2))` gives D_h (K, P, 2) and whose
# `displacement_and_jacobian(points (K, P, 2))` gives D (K, P, 3) and the horizontal Jacobian
# (K, P, 2, 2), ∂D_i/∂x0_j for i, j in x, y, group k at times[k]. Surfaces without it are
# evaluated one time at a time.


class WaveSetSurface:
    """A Gerstner WaveSet as a Surface, analytically: with θ = k·x0 − ωt + φ,
    D = (−Σ QA k̂ sin θ, Σ A cos θ), ∂D/∂x0 = (−Σ QA k̂ kᵀ cos θ, −Σ A kᵀ sin θ),
    ∂D/∂t = (Σ QA k̂ ω cos θ, Σ A ω sin θ)."""

    period = None

    def __init__(self, waves):
        a, k, q, w = waves.amplitude, waves.wavevector, waves.steepness, waves.omega
        kn = np.hypot(k[:, 0], k[:, 1])
        khat = k / np.where(kn > 0, kn, 1.0)[:, None]
        qa = q * a
        self.waves = waves
        # Rows weigh cos θ (first block) and sin θ (second block) per wave; columns are outputs.
        self._jac_cos = np.stack(
            [a, -qa * khat[:, 0] * k[:, 0], -qa * khat[:, 0] * k[:, 1], -qa * khat[:, 1] * k[:, 1]],
            axis=1,
        )
        self._jac_sin = np.stack(
            [-qa * khat[:, 0], -qa * khat[:, 1], -a * k[:, 0], -a * k[:, 1]], axis=1
        )
        self._vel_cos = np.stack([qa * khat[:, 0] * w, qa * khat[:, 1] * w], axis=1)
        self._vel_sin = (a * w)[:, None]

    def band_limited(self, k_max):
        """This surface without the waves of |k| > k_max (rad/m): see `band_limited`."""
        w = self.waves
        keep = np.hypot(w.wavevector[:, 0], w.wavevector[:, 1]) <= k_max
        if keep.all():
            return self
        cut = WaveSet(
            w.amplitude[keep], w.wavevector[keep], w.omega[keep], w.phase[keep], w.steepness[keep]
        )
        return WaveSetSurface(cut)

    def _angles(self, pts, t):
        offset = phase.wrapped(self.waves.phase - self.waves.omega * t)
        return phase.wrapped(pts @ self.waves.wavevector.T + offset)

    def displacement_and_jacobian(self, points_xy, t):
        pts, t = checks.points(points_xy), checks.time(t)
        disp = np.empty((len(pts), 3))
        jac = np.empty((len(pts), 3, 2))
        with blas.one_thread():  # (see FFTSurface._sum)
            for s in range(0, len(pts), _CHUNK):
                theta = self._angles(pts[s : s + _CHUNK], t)
                c, sn = np.cos(theta) @ self._jac_cos, np.sin(theta) @ self._jac_sin
                disp[s : s + _CHUNK] = np.stack([sn[:, 0], sn[:, 1], c[:, 0]], axis=1)
                block = jac[s : s + _CHUNK]
                block[:, 0, 0], block[:, 0, 1], block[:, 1, 1] = c[:, 1], c[:, 2], c[:, 3]
                block[:, 1, 0] = c[:, 2]
                block[:, 2, 0], block[:, 2, 1] = sn[:, 2], sn[:, 3]
        return disp, jac

    def at_times(self, times):
        return _WaveSetTimes(self, np.asarray(times, dtype=np.float64))

    def velocity(self, points_xy, t):
        pts, t = checks.points(points_xy), checks.time(t)
        vel = np.empty((len(pts), 3))
        with blas.one_thread():
            for s in range(0, len(pts), _CHUNK):
                theta = self._angles(pts[s : s + _CHUNK], t)
                vel[s : s + _CHUNK, :2] = np.cos(theta) @ self._vel_cos
                vel[s : s + _CHUNK, 2:] = np.sin(theta) @ self._vel_sin
        return vel


class FFTSurface:
    """An FFTOcean as a Surface: its Fourier sum evaluated directly at the points, exact to
    rounding. (The bilinear `FFTOcean.sample` between nodes errs, on a 10 m/s JONSWAP sea at
    choppiness 1.5 on a 256² tile of 200 m, by up to 5 cm (1 cm RMS) in height and 7° (1.9° RMS)
    in the normal; Catmull-Rom interpolation still by 2.5 cm.)

    f(x) = Re Σ w·m(k)·h̃(k, t)·e^{ik·x} over the tile's half spectrum (w = 2 for ky > 0, 1 on the
    ky = 0 column, which holds both signs of kx), with the model's own multipliers m and
    h̃(k, t) = A·cos ωt + B·sin ωt, ∂h̃/∂t = ω(B·cos ωt − A·sin ωt) for the velocity (analytic).
    e^{ik·x} = e^{ikx·x}·e^{iky·y} on the mode lattice, so a point costs one N × N/2 complex
    matrix-vector product per field (N = resolution): ~0.3 ms for the 8 fields at N = 256, plus
    ~3 ms per time for the coefficients. A query of a hull's 5 points (4 evaluations) costs
    about one FFT frame of the tile; for thousands of points the grid is cheaper, at the error
    above. With `k_max` (rad/m) only the modes of |k| ≤ k_max are summed (`band_limited`), in
    single precision (errs by < 1 µm)."""

    def __init__(self, ocean, memory_budget=DEFAULT_MEMORY_BUDGET, k_max=math.inf):
        n, half = ocean.resolution, ocean.resolution // 2
        dk = 2.0 * np.pi / ocean.tile_size
        if not k_max > 0:
            raise ValueError(f"k_max = {k_max!r} is outside the allowed range (0, inf] rad/m")
        self._complex = np.complex128 if math.isinf(k_max) else _BAND_COMPLEX
        # Band-limited: only the lattice's rows and columns that reach |k| ≤ k_max are summed
        # (the separable sum needs a rectangle; the modes beyond k_max inside it are zeroed).
        mx = np.fft.fftfreq(n, 1.0 / n)  # row m holds kx = mx[m]·dk
        rows = np.flatnonzero(np.abs(mx) * dk <= k_max)
        if math.isfinite(k_max):  # (the ky = N/2 column is the Nyquist one: all zero)
            half = min(half, int(k_max / dk) + 1)
        need = 16 * len(rows) * half * (8 + 8 + 3 + 4)  # multipliers, cached coefficients, tables
        if need > memory_budget:
            raise ValueError(
                f"resolution = {n} needs about {need / 2**30:.1f} GiB for exact queries, over the "
                f"budget of {memory_budget / 2**30:.1f} GiB: query an FFTOcean of lower resolution "
                "with the same seed (it holds the same waves, less the shortest)"
            )
        kx, ky, h0, h0_mirror_conj, omega = (a[rows, :half] for a in ocean.modes)
        weight = np.full((1, half), 2.0)
        weight[0, 0] = 1.0
        k = np.hypot(kx, ky)
        weight = weight * (k <= k_max)
        self._a = weight * (h0 + h0_mirror_conj)
        self._b = weight * (-1j * (h0 - h0_mirror_conj))
        self._omega = omega
        # ω depends on |k| alone, which the lattice repeats (~5× on a 256² tile): cos ωt and
        # sin ωt once per distinct ω.
        self._omega_distinct, inverse = np.unique(omega, return_inverse=True)
        self._omega_index = inverse.reshape(omega.shape)
        safe = np.where(k > 0, k, 1.0)
        lam = ocean.params.choppiness
        ux, uy = 1j * kx / safe * (k > 0), 1j * ky / safe * (k > 0)
        ikx, iky = 1j * kx, 1j * ky
        # Outputs in the order D (x, y, z), then ∂Dx/∂x, ∂Dx/∂y, ∂Dy/∂y, ∂Dz/∂x, ∂Dz/∂y. Stored
        # [ky, field, kx] so that multiplier × spectrum is the matrix the sum multiplies.
        jac = np.stack(
            [lam * ux, lam * uy, np.ones_like(ux), lam * ikx * ux, lam * iky * ux]
            + [lam * iky * uy, ikx, iky]
        )
        self._jac_multipliers = np.ascontiguousarray(jac.transpose(2, 0, 1))
        self._vel_multipliers = np.ascontiguousarray(self._jac_multipliers[:, :3])
        self._mx_dk, self._my_dk = mx[rows] * dk, np.arange(half, dtype=np.float64) * dk
        self.period = ocean.tile_size
        self.ocean = ocean
        self._k_top = float(k[weight > 0].max(initial=0.0))  # the shortest wave summed
        self._cached = {}  # (kind, t) -> coefficients: a solve evaluates one t several times
        self._grouped = None  # at_times' terms (`_group_terms`)
        self._bands = {}  # k_max -> band-limited copy

    def band_limited(self, k_max):
        """This surface without the waves of |k| > k_max (rad/m): see `band_limited`."""
        if k_max >= self._k_top:
            return self
        band = self._bands.get(k_max)
        if band is None:
            if len(self._bands) >= _BANDS_KEPT:
                self._bands.pop(next(iter(self._bands)))
            band = self._bands[k_max] = FFTSurface(self.ocean, k_max=k_max)
        return band

    def _coefficients(self, t, kind):
        """[ky, field·kx] matrix of multiplier × h̃(k, t) ("jac") or × ∂h̃/∂t ("vel")."""
        key = (kind, t)
        if key not in self._cached:
            theta = phase.wrapped(self._omega_distinct * t)
            c, s = np.cos(theta).take(self._omega_index), np.sin(theta).take(self._omega_index)
            if kind == "vel":
                spectrum, m = self._omega * (self._b * c - self._a * s), self._vel_multipliers
            else:
                spectrum, m = self._a * c + self._b * s, self._jac_multipliers
            coefficients = m * spectrum.T[:, None, :]
            if len(self._cached) >= 2:
                self._cached.pop(next(iter(self._cached)))
            self._cached[key] = coefficients.reshape(len(m), -1).astype(self._complex, copy=False)
        return self._cached[key]

    def _sum(self, pts, coefficients):
        """Re Σ_m,n C_f[n, m]·e^{i(mx_m·x + my_n·y)·dk} for each field f: (M, F)."""
        n = len(self._mx_dk)
        f = coefficients.shape[1] // n
        out = np.empty((len(pts), f))
        block = max(1, _FFT_BLOCK_BYTES // (16 * f * n))
        # One BLAS thread: a hull's 5 points are a small product, whose threads, on a loaded
        # machine, wait for each other: 8 ms against 0.16 ms for a band-limited hull sum.
        with blas.one_thread():
            for s in range(0, len(pts), block):
                p = pts[s : s + block]
                ey, ex = self._mode_phases(p)
                rows = (ey @ coefficients).reshape(len(p), f, n)
                out[s : s + block] = np.einsum("pfm,pm->pf", rows, ex).real
        return out

    def _mode_phases(self, pts):
        """(e^{i·my·y} (..., ky), e^{i·mx·x} (..., kx)) at points (..., 2) in the tile: the
        sum's separable factors, in its precision."""
        ey = np.exp(1j * phase.wrapped(pts[..., 1:] * self._my_dk))
        ex = np.exp(1j * phase.wrapped(pts[..., :1] * self._mx_dk))
        return ey.astype(self._complex, copy=False), ex.astype(self._complex, copy=False)

    def _group_terms(self):
        """at_times' terms, built on first use: the multipliers of D (x, y, z), ∂Dx/∂x, ∂Dx/∂y,
        ∂Dy/∂y [ky, field, kx]; A and B [ky, kx] (h̃ = A·cos ωt + B·sin ωt); ω's index [ky, kx]."""
        if self._grouped is None:
            self._grouped = (
                self._jac_multipliers[:, :6].astype(self._complex),
                *(np.ascontiguousarray(v.T, dtype=self._complex) for v in (self._a, self._b)),
                np.ascontiguousarray(self._omega_index.T),
            )
        return self._grouped

    def _local(self, points_xy):
        # The tile repeats: reduce to one period so the mode phases stay small.
        return np.remainder(checks.points(points_xy), self.period)

    def displacement_and_jacobian(self, points_xy, t):
        pts, t = self._local(points_xy), checks.time(t)
        v = self._sum(pts, self._coefficients(t, "jac"))
        jac = np.empty((len(pts), 3, 2))
        jac[:, 0, 0], jac[:, 0, 1], jac[:, 1, 1] = v[:, 3], v[:, 4], v[:, 5]
        jac[:, 1, 0] = v[:, 4]
        jac[:, 2, 0], jac[:, 2, 1] = v[:, 6], v[:, 7]
        return v[:, :3], jac

    def velocity(self, points_xy, t):
        pts, t = self._local(points_xy), checks.time(t)
        return self._sum(pts, self._coefficients(t, "vel"))

    def at_times(self, times):
        times = np.asarray(times, dtype=np.float64)
        terms = 6 * self._omega_index.size  # coefficients per time
        if len(times) * terms * np.dtype(self._complex).itemsize > _FFT_BLOCK_BYTES:
            return _OneTimeAtATime(self, times)  # a whole tile's modes: a time's own coefficients
        return _FFTTimes(self, times)


class SurfaceSum:
    """Several surfaces displacing the same rest points, added: displacements, their
    derivatives and velocities sum. Periodic if every part is and the periods agree."""

    def __init__(self, surfaces):
        self.surfaces = [as_surface(s) for s in surfaces]
        if not self.surfaces:
            raise ValueError("surfaces = [] must hold at least one surface")
        periods = {s.period for s in self.surfaces}
        self.period = periods.pop() if len(periods) == 1 else None

    def band_limited(self, k_max):
        return SurfaceSum([band_limited(s, k_max) for s in self.surfaces])

    def displacement_and_jacobian(self, points_xy, t):
        parts = [s.displacement_and_jacobian(points_xy, t) for s in self.surfaces]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)

    def velocity(self, points_xy, t):
        return sum(s.velocity(points_xy, t) for s in self.surfaces)

    def at_times(self, times):
        return _SumTimes([at_times(s, times) for s in self.surfaces])


# Models the core has, with their adapters. A model that provides the Surface methods itself
# needs no entry.
# The report's set carries its four waves in WaveSet's columns (ReportWaves' docstring).
ADAPTERS = {WaveSet: WaveSetSurface, ReportWaves: WaveSetSurface, FFTOcean: FFTSurface}
_adapted = weakref.WeakKeyDictionary()  # model -> its adapter, built once per model
# Classes whose instances passed the Protocol check: isinstance on a runtime Protocol inspects
# every member each time (~20 µs), several times per floating object and frame.
_surface_types = set()


def as_surface(model):
    """`model` as a Surface: its adapter if its class has one (built once per model object
    and reused while the model lives), else itself if it provides the protocol."""
    if type(model) in _surface_types:
        return model
    for cls, adapter in ADAPTERS.items():
        if isinstance(model, cls):
            surface = _adapted.get(model)
            if surface is None:
                _adapted[model] = surface = adapter(model)
            return surface
    if isinstance(model, Surface):
        _surface_types.add(type(model))
        return model
    raise ValueError(
        f"model = {type(model).__name__} is not a Surface (displacement_and_jacobian, velocity, "
        f"period) and has no adapter; adapters exist for {', '.join(c.__name__ for c in ADAPTERS)}"
    )


def band_limited(model, k_max):
    """`model`'s surface without its waves shorter than 2π/k_max (|k| > k_max, rad/m), for
    what averages the sea over a footprint (a floating hull): waves much shorter than it
    cancel there, and the shortest are most of an FFT tile's modes. Surfaces that cannot
    drop waves (a `band_limited(k_max)` method) are returned whole."""
    surface = as_surface(model)
    if not k_max > 0:
        raise ValueError(f"k_max = {k_max!r} is outside the allowed range (0, inf] rad/m")
    cut = getattr(surface, "band_limited", None)
    return surface if cut is None else cut(float(k_max))


class _WaveSetTimes:
    """A WaveSetSurface at K times: θ = k·x0 − ω·t_k + φ per group."""

    def __init__(self, surface, times):
        w = surface.waves
        self._s = surface
        self._offset = phase.wrapped(w.phase[None] - np.multiply.outer(times, w.omega))[:, None]

    def _angles(self, pts):
        return phase.wrapped(pts @ self._s.waves.wavevector.T + self._offset)  # (K, P, W)

    def horizontal(self, points):
        with blas.one_thread():
            return np.sin(self._angles(points)) @ self._s._jac_sin[:, :2]

    def displacement_and_jacobian(self, points):
        with blas.one_thread():
            theta = self._angles(points)
            c, sn = np.cos(theta) @ self._s._jac_cos, np.sin(theta) @ self._s._jac_sin[:, :2]
        d = np.stack([sn[..., 0], sn[..., 1], c[..., 0]], axis=-1)
        jac = np.stack([c[..., 1], c[..., 2], c[..., 2], c[..., 3]], axis=-1)
        return d, jac.reshape(*jac.shape[:-1], 2, 2)


class _FFTTimes:
    """An FFTSurface at K times: the coefficients of D and its horizontal Jacobian (the first
    six of its fields) once per time, then a batched product per group of points."""

    def __init__(self, surface, times):
        self._s = s = surface
        m, a, b, index = s._group_terms()
        theta = phase.wrapped(np.multiply.outer(times, s._omega_distinct))
        real = np.float32 if s._complex == np.complex64 else np.float64
        c, sn = (f(theta).astype(real).take(index, axis=1) for f in (np.cos, np.sin))
        spectrum = a * c  # (K, ky, kx)
        spectrum += b * sn
        self._coefficients = (m * spectrum[:, :, None, :]).reshape(len(times), len(m), -1)

    def _sum(self, points, fields):
        s = self._s
        n = len(s._mx_dk)
        pts = np.remainder(points, s.period)
        ey, ex = s._mode_phases(pts)
        with blas.one_thread():
            rows = ey @ self._coefficients[..., : fields * n]
        k, p = pts.shape[:2]
        return np.einsum("kpfm,kpm->kpf", rows.reshape(k, p, fields, n), ex).real

    def horizontal(self, points):
        return self._sum(points, 2)

    def displacement_and_jacobian(self, points):
        v = self._sum(points, 6)
        jac = np.stack([v[..., 3], v[..., 4], v[..., 4], v[..., 5]], axis=-1)
        return v[..., :3], jac.reshape(*jac.shape[:-1], 2, 2)


class _SumTimes:
    def __init__(self, parts):
        self._parts = parts

    def horizontal(self, points):
        return sum(p.horizontal(points) for p in self._parts)

    def displacement_and_jacobian(self, points):
        parts = [p.displacement_and_jacobian(points) for p in self._parts]
        return sum(p[0] for p in parts), sum(p[1] for p in parts)


class _OneTimeAtATime:
    """Any Surface at K times, by its own methods once per time."""

    def __init__(self, surface, times):
        self._s, self._times = surface, times

    def displacement_and_jacobian(self, points):
        parts = [
            self._s.displacement_and_jacobian(p, t)
            for p, t in zip(points, self._times, strict=True)
        ]
        d = np.stack([p[0] for p in parts])
        return d, np.stack([p[1][:, :2, :] for p in parts])

    def horizontal(self, points):
        return self.displacement_and_jacobian(points)[0][..., :2]


def at_times(surface, times):
    """`surface` (a Surface) at the times (K,): its own `at_times` if it has one, else one time
    at a time (see the Surface protocol)."""
    own = getattr(surface, "at_times", None)
    return _OneTimeAtATime(surface, times) if own is None else own(times)


@dataclasses.dataclass(frozen=True, eq=False)
class SurfaceQuery:
    """The sea above M world points p at one time. `rest` (M, 2) solves rest + D_h(rest) = p
    (in world coordinates, also for periodic models); `height` (M,) is D_z there, `displacement`
    (M, 3) the full D, `normal` (M, 3) the unit normal of the displaced surface (its z component
    has the sign of `jacobian`, det(I + ∂D_h/∂x0), negative where the surface folds), `velocity`
    (M, 3) ∂D/∂t at fixed rest point or None if not asked for. `residual` (M,) is
    |rest + D_h − p| in metres, `converged` (M,) says it met the tolerance and `iterations` (M,)
    how many model evaluations each point took."""

    height: np.ndarray
    rest: np.ndarray
    displacement: np.ndarray
    normal: np.ndarray
    velocity: np.ndarray | None
    jacobian: np.ndarray
    residual: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray


def _check_solver(tolerance, max_iterations):
    if not (np.isfinite(tolerance) and 0.0 < tolerance <= 1.0):
        raise ValueError(f"tolerance = {tolerance!r} is outside the allowed range (0, 1] metres")
    if not (isinstance(max_iterations, (int, np.integer)) and 2 <= max_iterations <= 1000):
        raise ValueError(f"max_iterations = {max_iterations!r} must be an integer in [2, 1000]")


def query(
    model,
    points_xy,
    t,
    velocity=True,
    tolerance=DEFAULT_TOLERANCE,
    max_iterations=MAX_ITERATIONS,
):
    """The sea at world points `points_xy` (M, 2) and time t (s): see SurfaceQuery. `model` is
    a Surface or a model with an adapter (WaveSet, FFTOcean). Newton's method runs per point
    until |x0 + D_h(x0) − p| ≤ `tolerance` (m) or `max_iterations` model evaluations."""
    surface = as_surface(model)
    p, t = checks.points(points_xy), checks.time(t)
    _check_solver(tolerance, max_iterations)
    x, disp, jac, res, iterations, offset = _solve(surface, p, t, tolerance, max_iterations)
    det = (1.0 + jac[:, 0, 0]) * (1.0 + jac[:, 1, 1]) - jac[:, 0, 1] * jac[:, 1, 0]
    tx = np.stack([1.0 + jac[:, 0, 0], jac[:, 1, 0], jac[:, 2, 0]], axis=1)
    ty = np.stack([jac[:, 0, 1], 1.0 + jac[:, 1, 1], jac[:, 2, 1]], axis=1)
    n = np.cross(tx, ty)
    return SurfaceQuery(
        height=disp[:, 2].copy(),
        rest=x + offset,
        displacement=disp,
        normal=unit_vectors(n[:, 0], n[:, 1], n[:, 2]),
        velocity=surface.velocity(x, t) if velocity else None,
        jacobian=det,
        residual=res,
        converged=res <= tolerance,
        iterations=iterations,
    )


def _solve(surface, p, t, tolerance, max_iterations):
    """Newton's method for x0 + D_h(x0) = p: (x0 in the tile, D and G there, residual,
    evaluations per point, the tile offset of p: x0 + offset is the world rest point)."""
    offset = np.zeros_like(p)
    if surface.period:
        offset = np.floor(p / surface.period) * surface.period
        p = p - offset
    x = p - surface.displacement_and_jacobian(p, t)[0][:, :2]  # one fixed-point step
    disp, jac = surface.displacement_and_jacobian(x, t)
    r = x + disp[:, :2] - p
    res = np.hypot(r[:, 0], r[:, 1])
    evaluations = 2
    iterations = np.full(len(p), evaluations)
    damping = np.ones(len(p))
    active = np.flatnonzero(res > tolerance)
    while active.size and evaluations < max_iterations:
        evaluations += 1
        step = _newton_step(jac[active], r[active]) * damping[active, None]
        x_try = x[active] + step
        d_try, j_try = surface.displacement_and_jacobian(x_try, t)
        r_try = x_try + d_try[:, :2] - p[active]
        res_try = np.hypot(r_try[:, 0], r_try[:, 1])
        iterations[active] += 1
        better = res_try < res[active]
        keep = active[better]
        x[keep], disp[keep], jac[keep] = x_try[better], d_try[better], j_try[better]
        r[keep], res[keep] = r_try[better], res_try[better]
        damping[keep] = 1.0
        damping[active[~better]] *= 0.5
        active = active[(res[active] > tolerance) & (damping[active] > 1e-6)]
    return x, disp, jac, res, iterations, offset


def _newton_step(jac, r):
    """−(I + ∂D_h/∂x0)⁻¹ r per point (jac (..., ≥2, 2), r (..., 2)); where that matrix is
    (nearly) singular, the fixed-point step −r instead (it moves towards the solution wherever
    ‖∂D_h/∂x0‖ < 1)."""
    a, b = 1.0 + jac[..., 0, 0], jac[..., 0, 1]
    c, d = jac[..., 1, 0], 1.0 + jac[..., 1, 1]
    det = a * d - b * c
    ok = np.abs(det) > 1e-9
    safe = np.where(ok, det, 1.0)
    step = np.stack(
        [-(d * r[..., 0] - b * r[..., 1]) / safe, -(a * r[..., 1] - c * r[..., 0]) / safe], -1
    )
    return np.where(ok[..., None], step, -r)


def heights(model, points_xy, t, tolerance=DEFAULT_TOLERANCE):
    """Height of the displaced surface (m) above each world point (M, 2) at time t: `query`'s,
    without the normals and the rest it reports."""
    p, t = checks.points(points_xy), checks.time(t)
    _check_solver(tolerance, MAX_ITERATIONS)
    return _solve(as_surface(model), p, t, tolerance, MAX_ITERATIONS)[1][:, 2]


def heights_at(model, points, times, tolerance=DEFAULT_TOLERANCE):
    """Heights (K, P) of the displaced surface above world points (K, P, 2), group k at
    times[k] (K,): `heights` of K times in one solve (the surface's `at_times`). Newton's method
    runs per point as in `query`, every point evaluated at every step and each one frozen once
    it meets the tolerance, so a point's height depends on its own group and time alone."""
    p = np.asarray(points, dtype=np.float64)
    t = np.asarray(times, dtype=np.float64)
    if p.ndim != 3 or p.shape[2] != 2 or not np.all(np.isfinite(p)):
        raise ValueError(f"points has shape {p.shape}: it must be finite with shape (K, P, 2)")
    if t.shape != p.shape[:1] or not np.all(np.isfinite(t)):
        raise ValueError(f"times has shape {t.shape}: it must be finite with shape ({len(p)},)")
    if p.shape[0] * p.shape[1] > _GROUPED_POINTS:
        raise ValueError(
            f"points holds {p.shape[0] * p.shape[1]} points, over the {_GROUPED_POINTS} heights_at "
            "solves at once: split the times, or use heights for many points at one time"
        )
    _check_solver(tolerance, MAX_ITERATIONS)
    surface = at_times(as_surface(model), t)
    x = p - surface.horizontal(p)  # one fixed-point step
    disp, jac = surface.displacement_and_jacobian(x)
    r = x + disp[..., :2] - p
    res = np.hypot(r[..., 0], r[..., 1])
    damping = np.ones(res.shape)
    done = res <= tolerance
    for _ in range(MAX_ITERATIONS - 2):
        if done.all():
            break
        step = _newton_step(jac, r) * damping[..., None]
        x_try = np.where(done[..., None], x, x + step)
        d_try, j_try = surface.displacement_and_jacobian(x_try)
        r_try = x_try + d_try[..., :2] - p
        res_try = np.hypot(r_try[..., 0], r_try[..., 1])
        better = ~done & (res_try < res)
        x = np.where(better[..., None], x_try, x)
        disp = np.where(better[..., None], d_try, disp)
        jac = np.where(better[..., None, None], j_try, jac)
        r = np.where(better[..., None], r_try, r)
        res = np.where(better, res_try, res)
        damping = np.where(better, 1.0, np.where(done, damping, 0.5 * damping))
        done = done | (res <= tolerance) | (damping <= 1e-6)
    return disp[..., 2]
