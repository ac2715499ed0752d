"""Gerstner (trochoidal) wave sets evaluated analytically at arbitrary points.

θ_i = k_i·x − ω_i·t + φ_i; a rest point x moves to x − Σ Q_i A_i k̂_i sin θ_i and rises to
z = Σ A_i cos θ_i, so waves travel along +k_i and crests sharpen. With Σ Q_i |k_i| A_i ≤ 1 the
surface never loops: both eigenvalues of the horizontal map's Jacobian stay ≥ 1 − Σ Q_i |k_i| A_i.
"""

import math

import numpy as np

from . import checks, dispersion, loop, phase, ranges, spectra, spreading
from .fft_ocean import unit_vectors
from .report_waves import ReportWaves

FIELDS = ("displacement", "normal", "tangent", "binormal", "jacobian")
MAX_WAVES = ranges.RANGES["wave_count"].high
_CHUNK = 8192  # points per block: bounds the (points × waves) temporaries to a few MB


class WaveSet:
    """A set of Gerstner waves: amplitude (M,) m, wavevector (M, 2) rad/m, omega (M,) rad/s,
    phase (M,) rad, steepness Q (M,)."""

    def __init__(self, amplitude, wavevector, omega, phase, steepness):
        a = np.atleast_1d(np.asarray(amplitude, dtype=np.float64))
        k = np.atleast_2d(np.asarray(wavevector, dtype=np.float64))
        w = np.atleast_1d(np.asarray(omega, dtype=np.float64))
        ph = np.atleast_1d(np.asarray(phase, dtype=np.float64))
        q = np.broadcast_to(np.asarray(steepness, dtype=np.float64), a.shape).copy()
        m = a.shape[0]
        for name, arr, shape in (
            ("amplitude", a, (m,)),
            ("wavevector", k, (m, 2)),
            ("omega", w, (m,)),
            ("phase", ph, (m,)),
            ("steepness", q, (m,)),
        ):
            if arr.shape != shape:
                raise ValueError(f"{name} has shape {arr.shape}, expected {shape}")
            if not np.all(np.isfinite(arr)):
                raise ValueError(f"{name} must be finite")
        if np.any(a < 0):
            raise ValueError(f"amplitude must be ≥ 0, got min {a.min()!r}")
        if np.any(q < 0):
            raise ValueError(f"steepness must be ≥ 0, got min {q.min()!r}")
        self.amplitude, self.wavevector, self.omega, self.phase, self.steepness = a, k, w, ph, q

    def __len__(self):
        return self.amplitude.shape[0]

    @property
    def steepness_sum(self):
        """Σ Q_i |k_i| A_i: ≤ 1 means no loops; J ≥ (1 − this)² everywhere."""
        return float(np.sum(self.steepness * np.hypot(*self.wavevector.T) * self.amplitude))

    @property
    def max_displacement(self):
        """(horizontal, vertical) bounds: Σ Q_i A_i and Σ A_i."""
        return float(np.sum(self.steepness * self.amplitude)), float(np.sum(self.amplitude))

    @classmethod
    def from_spectrum(cls, params, count=64, steepness=None, min_wavelength=0.0):
        """`count` waves from `params`' directional spectrum. Frequencies are stratified in
        log-spaced bins from the 10⁻⁴ to the 1 − 10⁻⁴ energy quantile (the end bins take the
        tails), each wave's amplitude carrying its bin's energy, so Σ A²/2 = m0; directions are
        drawn from D(θ; ω) by Latin-hypercube stratified inverse CDF. Waves shorter than
        `min_wavelength` (m) are left out (e.g. twice a mesh's vertex spacing: they would alias).
        `steepness` is the global Q in [0, 1] (default min(choppiness, 1)): Q_i = Q/(|k_i|A_i·n)."""
        count = ranges.check_number("count", count, 1, MAX_WAVES, integer=True)
        q = min(params.choppiness, 1.0) if steepness is None else steepness
        q = ranges.check("steepness", q)
        ranges.check_number("min_wavelength", min_wavelength, 0.0, math.inf, allow_inf=False)
        rng = np.random.default_rng([params.seed, count])
        bins = frequency_bins(params, count, min_wavelength)
        if bins is None:  # no wind, or no wave long enough for min_wavelength: a flat sea
            zeros = np.zeros(count)
            return cls(zeros, np.zeros((count, 2)), zeros, zeros, zeros)
        edges, energy = bins
        # One frequency drawn inside each bin (the end bins' tails add energy, not range).
        u = rng.random(count) if count > 1 else np.full(1, 0.5)
        omega = np.exp(np.log(edges[:-1]) + u * np.diff(np.log(edges)))
        # A loop quantises ω before k is taken from it: the dispersion relation stays exact.
        omega = loop.quantise(omega, params.loop_period)

        theta = _stratified_directions(params, omega, spectra.peak_frequency(params), rng)
        direction = params.wind_direction + theta
        k = dispersion.wavenumber(omega, params.depth)
        amplitude = np.sqrt(2.0 * energy)
        wavevector = k[:, None] * np.stack([np.cos(direction), np.sin(direction)], axis=-1)
        ka = k * amplitude
        q_i = np.where(ka > 0, q / (np.where(ka > 0, ka, 1.0) * count), 0.0)
        return cls(amplitude, wavevector, omega, rng.random(count) * phase.TWO_PI, q_i)

    @staticmethod
    def seed_report(scale=1.0):
        """The report's four-wave scene, eq. (3.0.1), with its printed formulas, at an optional
        Froude scale: a report_waves.ReportWaves (same evaluate, at and len as a WaveSet, plus
        the printed N, B, T; its WaveSet-form columns feed code written for WaveSet's)."""
        return ReportWaves(scale)

    def retimed(self, omega):
        """The same waves with new angular frequencies (M,) (core.loop)."""
        return WaveSet(self.amplitude, self.wavevector, omega, self.phase, self.steepness)

    def evaluate(self, points_xy, t, fields=FIELDS, dtype=np.float64):
        """Fields at (M, 2) rest points and time t: "displacement" (M, 3) m, unit "normal",
        "tangent" (∂r/∂x) and "binormal" (∂r/∂y) (M, 3), and the horizontal "jacobian" (M,)."""
        fields = checks.fields(fields, FIELDS)
        pts = checks.points(points_xy)
        offset = phase.wrapped(self.phase - self.omega * checks.time(t))
        out = {
            f: np.empty((pts.shape[0], 3) if f != "jacobian" else pts.shape[0], dtype=dtype)
            for f in fields
        }
        for start in range(0, pts.shape[0], _CHUNK):
            block = self._evaluate_block(pts[start : start + _CHUNK], offset, fields)
            for f in fields:
                out[f][start : start + _CHUNK] = block[f]
        return out

    def _coefficients(self):
        """Per-wave weights of the eight sums a frame is made of: Σ cos θ·v for v in COS_SUMS
        order (A, QA·k̂x·kx, QA·k̂x·ky, QA·k̂y·ky), then Σ sin θ·v for (QA·k̂x, QA·k̂y, A·kx,
        A·ky). Shape (W, 4) each."""
        a, k, q = self.amplitude, self.wavevector, self.steepness
        kn = np.hypot(k[:, 0], k[:, 1])
        khat = k / np.where(kn > 0, kn, 1.0)[:, None]
        qa = q * a
        cos_v = np.stack(
            [a, qa * khat[:, 0] * k[:, 0], qa * khat[:, 0] * k[:, 1], qa * khat[:, 1] * k[:, 1]],
            axis=1,
        )
        sin_v = np.stack([qa * khat[:, 0], qa * khat[:, 1], a * k[:, 0], a * k[:, 1]], axis=1)
        return cos_v, sin_v

    def _evaluate_block(self, pts, offset, fields):
        theta = pts @ self.wavevector.T + offset  # (P, W)
        cos_v, sin_v = self._coefficients()
        return _assemble(np.cos(theta) @ cos_v, np.sin(theta) @ sin_v, fields)

    def at(self, points_xy):
        """This wave set bound to fixed rest points (a mesh): see PointEvaluator."""
        return PointEvaluator(self, points_xy)


def point_table_bytes(points, waves):
    """Memory of a PointEvaluator's table: cos and sin of k·x per point and wave, float32."""
    return 8 * int(points) * int(waves)


class PointEvaluator:
    """A WaveSet at fixed rest points x: cos(k·x) and sin(k·x) are tabulated once (float32,
    from float64 phases), and with ψ = φ − ωt wrapped in float64 per frame the angle sums
    cos θ = cos k·x cos ψ − sin k·x sin ψ, sin θ = sin k·x cos ψ + cos k·x sin ψ turn a frame
    into one matrix product: no trigonometry per point and wave. Same fields as
    WaveSet.evaluate, within float32 rounding (~1e-7 of Σ A)."""

    def __init__(self, waves, points_xy):
        pts = checks.points(points_xy)
        self.waves = waves
        self.count = pts.shape[0]
        w = len(waves)
        self._table = np.empty((self.count, 2 * w), dtype=np.float32)
        for start in range(0, self.count, _CHUNK):
            theta = pts[start : start + _CHUNK] @ waves.wavevector.T
            self._table[start : start + _CHUNK, :w] = np.cos(theta)
            self._table[start : start + _CHUNK, w:] = np.sin(theta)
        self._cos_v, self._sin_v = waves._coefficients()

    def evaluate(self, t, fields=FIELDS, dtype=np.float64):
        fields = checks.fields(fields, FIELDS)
        psi = phase.wrapped(self.waves.phase - self.waves.omega * checks.time(t))
        c, s = np.cos(psi)[:, None], np.sin(psi)[:, None]
        # [cos k·x | sin k·x] @ [[v_c·c, v_s·s], [−v_c·s, v_s·c]] = [Σ cos θ·v_c | Σ sin θ·v_s]
        coef = np.block(
            [[self._cos_v * c, self._sin_v * s], [-self._cos_v * s, self._sin_v * c]]
        ).astype(np.float32)
        sums = (self._table @ coef).astype(np.float64)
        out = _assemble(sums[:, :4], sums[:, 4:], fields)
        return {name: value.astype(dtype, copy=False) for name, value in out.items()}


def _assemble(cos_sums, sin_sums, fields):
    """The fields from the eight sums of WaveSet._coefficients, (P, 4) each."""
    out = {}
    if "displacement" in fields:
        out["displacement"] = np.stack([-sin_sums[:, 0], -sin_sums[:, 1], cos_sums[:, 0]], axis=-1)
    if set(fields) - {"displacement"}:
        xx = 1.0 - cos_sums[:, 1]
        xy = -cos_sums[:, 2]  # ∂X/∂y = ∂Y/∂x
        yy = 1.0 - cos_sums[:, 3]
        zx, zy = -sin_sums[:, 2], -sin_sums[:, 3]
        if "jacobian" in fields:
            out["jacobian"] = xx * yy - xy * xy
        if "normal" in fields:
            nrm = np.cross(np.stack([xx, xy, zx], axis=-1), np.stack([xy, yy, zy], axis=-1))
            out["normal"] = unit_vectors(nrm[:, 0], nrm[:, 1], nrm[:, 2])
        if "tangent" in fields:
            out["tangent"] = unit_vectors(xx, xy, zx)
        if "binormal" in fields:
            out["binormal"] = unit_vectors(xy, yy, zy)
    return out


def frequency_bins(params, count, min_wavelength=0.0):
    """(edges (count+1,), energy (count,)) of from_spectrum's log-spaced frequency bins: edges run
    from the 10⁻⁴ to the 1 − 10⁻⁴ energy quantile of the spectrum below ω(2π/min_wavelength), the
    end bins' energies include the tails, so Σ energy = m0 of that band. None when the band is
    empty (no wind, or min_wavelength longer than all but 1e-12 of the spectrum's energy)."""
    wp = spectra.peak_frequency(params)
    omega_max = np.inf
    if min_wavelength > 0:
        omega_max = float(dispersion.angular_frequency(2 * np.pi / min_wavelength, params.depth))
    if wp <= 0 or omega_max <= wp / 20.0:
        return None
    grid = spectra.quadrature_grid(wp, omega_max)
    cdf = spectra.cumulative_energy(params, grid)
    m0 = cdf[-1]
    # A band holding < 1e-12 of the sea's variance (an RMS height < 1e-6 Hs) is empty: its m0 may
    # be subnormal, and its quantiles then degenerate.
    if not m0 > 0 or (omega_max < np.inf and m0 <= 1e-12 * spectra.spectral_moment_m0(params)):
        return None
    lo, hi = np.interp([1e-4 * m0, (1 - 1e-4) * m0], cdf, grid)
    edges = np.geomspace(lo, hi, count + 1)
    energy = np.diff(np.interp(np.concatenate([[grid[0]], edges[1:-1], [grid[-1]]]), grid, cdf))
    return edges, energy


def _stratified_directions(params, omega, omega_p, rng):
    """One angle from the wind per wave, by inverse CDF of D(θ; ω_i) at Latin-hypercube
    stratified quantiles, so a small set still spans the spreading instead of one ray."""
    n = omega.shape[0]
    theta = (np.arange(2048) + 0.5) / 2048 * phase.TWO_PI - np.pi
    d = spreading.directional_spreading(
        theta[None, :], omega[:, None], omega_p, params.spreading, params.swell, params.wind_speed
    )
    cdf = np.cumsum(d, axis=1)
    cdf /= cdf[:, -1:]
    u = (rng.permutation(n) + rng.random(n)) / n
    return np.array([np.interp(u[i], cdf[i], theta) for i in range(n)])
