"""The report's own four-wave Gerstner scene, eq. (3.0.1), with its printed formulas.

Its constants (SEED_REPORT.md): g = 9.81, κ = 0.2, π = 3.14159265358979; per wave a spatial
multiplier ω_i = sqrt(c_i·π·g), a phase term φ_i = p_i·ω_i, an amplitude A_i, a direction D_i
(not normalised) and Q_i = κ/(ω_i·A_i·4). With α_i = ω_i·(D_i·(x, y)) + φ_i·t (eq. 2.2.2):

    x' = x + Σ Q_i A_i D_i.x cos α_i,  y' = y + Σ Q_i A_i D_i.y cos α_i,  z' = Σ A_i sin α_i

and, with WA = ω_i·A_i, S = sin α_i, C = cos α_i, its normal, binormal and tangent:

    N = (−Σ D.x·WA·C, −Σ D.y·WA·C, 1 − Σ Q·WA·S)                           (2.2.3)
    B = (1 − Σ Q·D.x²·WA·S, −Σ Q·D.x·D.y·WA·S, Σ D.x·WA·C)                  (2.2.4)
    T = (−Σ Q·D.x·D.y·WA·S, 1 − Σ Q·D.y²·WA·S, Σ D.y·WA·C)                  (2.2.5)

B and T are exactly ∂(x', y', z')/∂x and ∂/∂y; N is not B × T (it is GPU Gems' form for unit
directions and small steepness), so the unit "normal" given to Blender is B × T normalised and
the printed N is kept as "normal_printed". Every α_i is taken at the rest position (x, y), as
the equations print it; the report's shader listing instead feeds each wave the position
already displaced by the waves before it in its loop.
"""

import copy
import math

import numpy as np

from . import checks, phase, ranges
from .fft_ocean import unit_vectors

REPORT_GRAVITY = 9.81
REPORT_KAPPA = 0.2
REPORT_PI = 3.14159265358979
# Per wave: c_i of ω_i = sqrt(c_i·π·g), p_i of φ_i = p_i·ω_i, A_i, D_i, as eq. (3.0.1) prints them.
REPORT_C = (2.0, 4.0, 10.0, 1.0)
REPORT_PHASE = (0.4, 0.3, 0.3, 0.1)
REPORT_AMPLITUDE = (0.010, 0.008, 0.017, 0.003)
REPORT_DIRECTION = ((0.0, 0.5), (0.8, 0.7), (0.6, 0.6), (0.7, -0.3))
# Side of the report's plane in its own units. The report gives 900 vertices (30 × 30) but no
# size; 4 units is ours: its shortest wave (0.42) spans 3 of the 30-vertex grid's spacings and
# its longest (1.60) fits 2.5 times.
REPORT_PLANE_SIZE = 4.0

# Unit fields, as WaveSet gives them ("tangent" = ∂r/∂x, "binormal" = ∂r/∂y: WaveSet's names; the
# report calls ∂r/∂x the binormal B), and the report's vectors as printed, unnormalised.
FIELDS = ("displacement", "normal", "tangent", "binormal", "jacobian")
PRINTED_FIELDS = ("normal_printed", "binormal_printed", "tangent_printed")
_CHUNK = 65536  # points per block: bounds the (points × 4) temporaries to a few MB


def froude_scale(plane_size):
    """The Froude scale s for a plane of this side: one on which the plane holds as many of the
    report's wavelengths as the report's plane (REPORT_PLANE_SIZE) does, plane_size /
    REPORT_PLANE_SIZE; 1 (the waves exactly as printed) for planes no larger than that."""
    plane_size = ranges.check_positive("plane_size", plane_size)
    return max(1.0, plane_size / REPORT_PLANE_SIZE)


class ReportWaves:
    """The report's four waves at scale s (default 1, exactly as printed): lengths × s and
    times × sqrt(s) (Froude similarity: the same shape, s times larger, sqrt(s) times slower).

    `amplitude`, `wavevector`, `omega`, `phase`, `steepness` are the same four waves in WaveSet's
    form (θ = k·x − ωt + φ, x − Q A k̂ sin θ, z = A cos θ): k = −ω_i·D_i/s, ω = φ_i/sqrt(s),
    φ = π/2, Q = Q_i·|D_i| (then cos θ = sin α_i and −k̂ sin θ = D_i/|D_i|·cos α_i), for code
    written for WaveSet's columns (the OSL displacement shader)."""

    def __init__(self, scale=1.0):
        self.scale = ranges.check_positive("scale", scale)
        w = np.sqrt(np.array(REPORT_C) * REPORT_PI * REPORT_GRAVITY)
        a = np.array(REPORT_AMPLITUDE)
        d = np.array(REPORT_DIRECTION)
        q = REPORT_KAPPA / (w * a * len(a))
        # At scale s: ω_i/s per unit length, φ_i/sqrt(s) per second, A_i·s; Q_i and WA = ω_i·A_i
        # are dimensionless and stay. s = 1 leaves every printed constant bit for bit.
        self._k = (w / self.scale)[:, None] * d  # ω_i·D_i: α_i = k_i·(x, y) + φ_i·t
        self._phi = np.array(REPORT_PHASE) * w / math.sqrt(self.scale)
        self.amplitude = a * self.scale
        wa = w * a
        dx, dy = d[:, 0], d[:, 1]
        qa = q * self.amplitude
        # Per-wave weights of the sums: Σ cos α·(QA·Dx, QA·Dy, WA·Dx, WA·Dy) and
        # Σ sin α·(A, Q·WA·Dx², Q·WA·Dx·Dy, Q·WA·Dy², Q·WA).
        self._cos_w = np.stack([qa * dx, qa * dy, wa * dx, wa * dy], axis=1)
        self._sin_w = np.stack(
            [self.amplitude, q * wa * dx**2, q * wa * dx * dy, q * wa * dy**2, q * wa], axis=1
        )
        self.wavevector = -self._k
        self.omega = self._phi.copy()
        self.phase = np.full(len(a), np.pi / 2.0)
        self.steepness = q * np.hypot(dx, dy)

    def __len__(self):
        return self.amplitude.shape[0]

    def retimed(self, omega):
        """The same waves with new time frequencies φ_i (M,) rad/s (core.loop)."""
        out = copy.copy(self)
        out._phi = np.asarray(omega, dtype=np.float64).copy()
        out.omega = out._phi.copy()
        return out

    def evaluate(self, points_xy, t, fields=FIELDS, dtype=np.float64):
        """Fields at (M, 2) rest points and time t (s): "displacement" (M, 3), the unit "normal",
        "tangent" (∂r/∂x) and "binormal" (∂r/∂y) (M, 3), the horizontal map's "jacobian" (M,),
        and the printed, unnormalised "normal_printed" (N), "binormal_printed" (B = ∂r/∂x) and
        "tangent_printed" (T = ∂r/∂y) (M, 3)."""
        return ReportPoints(self, points_xy).evaluate(t, fields, dtype)

    def at(self, points_xy):
        """These waves bound to fixed rest points (a mesh): see ReportPoints."""
        return ReportPoints(self, points_xy)


class ReportPoints:
    """ReportWaves at fixed rest points: the spatial part of every α_i, ω_i·(D_i·x), is kept
    (float64, 8 bytes per point and wave), so a frame adds φ_i·t (wrapped in float64) and takes
    four sines and cosines per point. Same fields as ReportWaves.evaluate."""

    def __init__(self, waves, points_xy):
        pts = checks.points(points_xy)
        self.waves = waves
        self.count = pts.shape[0]
        self._spatial = pts @ waves._k.T

    def evaluate(self, t, fields=FIELDS, dtype=np.float64):
        fields = checks.fields(fields, FIELDS + PRINTED_FIELDS)
        w = self.waves
        time_part = phase.wrapped(w._phi * checks.time(t))
        out = {
            f: np.empty((self.count,) if f == "jacobian" else (self.count, 3), dtype=dtype)
            for f in fields
        }
        for start in range(0, self.count, _CHUNK):
            alpha = self._spatial[start : start + _CHUNK] + time_part
            block = _fields(np.cos(alpha) @ w._cos_w, np.sin(alpha) @ w._sin_w, fields)
            for f in fields:
                out[f][start : start + _CHUNK] = block[f]
        return out


def _fields(c, s, fields):
    """The fields from the sums c = Σ cos α·_cos_w (P, 4) and s = Σ sin α·_sin_w (P, 5)."""
    out = {}
    if "displacement" in fields:
        out["displacement"] = np.stack([c[:, 0], c[:, 1], s[:, 0]], axis=-1)
    b = np.stack([1.0 - s[:, 1], -s[:, 2], c[:, 2]], axis=-1)  # eq. 2.2.4, ∂r/∂x
    tg = np.stack([-s[:, 2], 1.0 - s[:, 3], c[:, 3]], axis=-1)  # eq. 2.2.5, ∂r/∂y
    if "normal" in fields:
        n = np.cross(b, tg)
        out["normal"] = unit_vectors(n[:, 0], n[:, 1], n[:, 2])
    if "tangent" in fields:
        out["tangent"] = unit_vectors(b[:, 0], b[:, 1], b[:, 2])
    if "binormal" in fields:
        out["binormal"] = unit_vectors(tg[:, 0], tg[:, 1], tg[:, 2])
    if "jacobian" in fields:
        out["jacobian"] = b[:, 0] * tg[:, 1] - tg[:, 0] * b[:, 1]
    if "normal_printed" in fields:
        out["normal_printed"] = np.stack([-c[:, 2], -c[:, 3], 1.0 - s[:, 4]], axis=-1)
    if "binormal_printed" in fields:
        out["binormal_printed"] = b
    if "tangent_printed" in fields:
        out["tangent_printed"] = tg
    return out
