"""Run time against error of every way the engine makes a frame (numpy only, no bpy).

FFT: the modes come from a hash of the wave-vector index (core/modes.py), so an N-tile is exactly
the |m| < N/2 subset of a 2048-tile with the same parameters: a float64 2048 tile, read at the
N-tile's nodes, is the same sea with every shorter wave the 2048 grid can hold. Its own float64
FFT is checked against a direct sum of its modes at a few nodes.

Gerstner: `WaveSet.from_spectrum(p, count)` draws a different realisation for every count, so no
pointwise reference exists (two independent seas differ by ~0.35 Hs RMS whatever the count).
Its honest reference is the sea's spectrum: every method (FFT included) is scored by the total
variation distance between the slope variance it carries in (half-octave |k| × 16 direction)
bins and the 2048 reference's, ½Σ|p − q| in [0, 1] (0: the same slope spectrum; 1: disjoint).
Slope-weighted, because normals (shading) see slopes; a scalar such as the RMS tilt is matched
by 4 waves already and says nothing about the shape. Hs is 4·sqrt(m0) of the spectrum.
"""

import numpy as np

from ocean_gerstner.core import FFTOcean, WaveSet, spectra

from .common import TIMES, interleaved_ms, sea

FIELDS = ("displacement", "normal", "jacobian")
REF_RESOLUTION = 2048
FFT_SIZES = (64, 128, 256, 512, 1024)
WAVE_COUNTS = (4, 8, 16, 32, 64, 128, 256, 512)
MESH_VERTICES = 128  # the viewport default grid Gerstner is evaluated on (128 × 128 points)
DEFAULTS = {
    ("FFT float32", 256): "render default",
    ("FFT float32", 128): "viewport default",
    ("Gerstner", 64): "default (64 waves)",
}


def _tilt_deg(normal):
    """RMS angle (degrees) between the normals and +z."""
    nz = np.clip(np.asarray(normal, dtype=np.float64)[..., 2], -1.0, 1.0)
    return float(np.degrees(np.sqrt(np.mean(np.arccos(nz) ** 2))))


def _k_bins():
    dk = 2 * np.pi / sea().tile_size
    k_edges = dk * 2.0 ** np.arange(-2.0, np.log2(REF_RESOLUTION / 2) + 0.75, 0.5)
    return k_edges, np.linspace(-np.pi, np.pi, 17)


def slope_distribution(k, energy):
    """Fractions of slope variance (k²·energy) per (|k|, direction) bin; k is (M, 2)."""
    k_edges, a_edges = _k_bins()
    kn = np.hypot(k[:, 0], k[:, 1])
    keep = kn > 0
    hist, _, _ = np.histogram2d(
        np.clip(kn[keep], k_edges[0], k_edges[-1] * 0.999),
        np.arctan2(k[keep, 1], k[keep, 0]),
        bins=(k_edges, a_edges),
        weights=kn[keep] ** 2 * energy[keep],
    )
    return hist / hist.sum()


def fft_slope_distribution(ocean):
    """Slope-variance distribution of an FFT tile: h̃0(k) travels along +k, the mirror draw
    along −k (ky = 0 holds both ±k already: half weight)."""
    kx, ky, h0, h0m, _ = ocean.modes
    w = np.where(ky > 0, 1.0, 0.5).ravel()
    k = np.stack([kx.ravel(), ky.ravel()], axis=1)
    return slope_distribution(
        np.concatenate([k, -k]),
        np.concatenate([w * np.abs(h0.ravel()) ** 2, w * np.abs(h0m.ravel()) ** 2]),
    )


def _angle_deg(a, b):
    dot = np.einsum("...i,...i->...", a.astype(np.float64), b.astype(np.float64))
    return np.degrees(np.arccos(np.clip(dot, -1.0, 1.0)))


class Reference:
    """The float64 2048² tile at TIMES, with its Hs and RMS tilt."""

    def __init__(self):
        self.ocean = FFTOcean(sea(resolution=REF_RESOLUTION))
        self.fields = {t: self.ocean.evaluate(t, ("displacement", "normal")) for t in TIMES}
        self.hs = 4.0 * float(np.sqrt(spectra.spectral_moment_m0(self.ocean.params)))
        self.slope = fft_slope_distribution(self.ocean)
        self.tilt = float(np.mean([_tilt_deg(f["normal"]) for f in self.fields.values()]))
        self.direct_error = self._check_against_direct_sum()

    def _check_against_direct_sum(self, count=12):
        """Max |FFT height − direct float64 sum of the same modes| / Hs at `count` nodes."""
        kx, ky, h0, h0m, omega = self.ocean.modes
        n, t = REF_RESOLUTION, TIMES[0]
        theta = np.remainder(omega * t, 2 * np.pi)
        spec = h0 * np.exp(-1j * theta) + h0m * np.exp(1j * theta)
        weight = np.where(ky > 0, 2.0, 1.0)  # the half spectrum holds ±k for ky > 0
        nodes = np.random.default_rng(1).integers(0, n, (count, 2))
        dx = self.ocean.tile_size / n
        worst = 0.0
        for i, j in nodes:
            h = np.sum(weight * spec * np.exp(1j * (kx * i * dx + ky * j * dx))).real
            worst = max(worst, abs(h - self.fields[t]["displacement"][i, j, 2]))
        return worst / self.hs


def _spectral_distance(ref, distribution):
    return 0.5 * float(np.abs(distribution - ref.slope).sum())


def _scores(ref, per_time, step=None):
    """Errors of a method's fields per time; step = its grid's stride in the reference grid (FFT
    pointwise), None for statistics only."""
    d_sq, d_max, a_sq, a_max, tilts, heights = [], 0.0, [], 0.0, [], []
    for t, f in per_time.items():
        tilts.append(_tilt_deg(f["normal"]))
        heights.append(np.asarray(f["displacement"][..., 2], dtype=np.float64).ravel())
        if step is None:
            continue
        r = ref.fields[t]
        diff = f["displacement"].astype(np.float64) - r["displacement"][::step, ::step]
        dist = np.sqrt(np.einsum("...i,...i->...", diff, diff))
        ang = _angle_deg(f["normal"], r["normal"][::step, ::step])
        d_sq.append(np.mean(dist**2))
        d_max = max(d_max, float(dist.max()))
        a_sq.append(np.mean(ang**2))
        a_max = max(a_max, float(ang.max()))
    out = {
        "tilt_error_deg": abs(float(np.mean(tilts)) - ref.tilt),
        "hs_error": abs(4.0 * float(np.std(np.concatenate(heights))) - ref.hs) / ref.hs,
    }
    if step is not None:
        out.update(
            rms_disp=float(np.sqrt(np.mean(d_sq))) / ref.hs,
            max_disp=d_max / ref.hs,
            rms_angle_deg=float(np.sqrt(np.mean(a_sq))),
            max_angle_deg=a_max,
        )
    return out


def _mesh_points(n=MESH_VERTICES, size=200.0):
    axis = np.linspace(-0.5 * size, 0.5 * size, n)
    x, y = np.meshgrid(axis, axis, indexing="ij")
    return np.stack([x.ravel(), y.ravel()], axis=1)


def run(log=print, quick=False):
    log(f"time vs error: float64 reference tile {REF_RESOLUTION}²")
    ref = Reference()
    rows = []
    for n in FFT_SIZES:
        ocean = FFTOcean(sea(resolution=n))
        outputs = {"FFT float32": np.float32, "FFT float64": np.float64}
        repeats = 5 if quick else max(5, min(40, int(2e6 / n**2)))
        ms = interleaved_ms(
            {
                label: lambda i, d=d, o=ocean: o.evaluate(0.04 * i, FIELDS, d)
                for label, d in outputs.items()
            },
            repeats,
        )
        exact = ocean.evaluate(TIMES[0], FIELDS, np.float64)
        for label, dtype in outputs.items():
            per_time = {t: ocean.evaluate(t, FIELDS, dtype) for t in TIMES}
            precision = (
                float(np.max(np.abs(per_time[TIMES[0]]["displacement"] - exact["displacement"])))
                / ref.hs
            )
            rows.append(
                {
                    "method": label,
                    "setting": n,
                    "points": n * n,
                    "ms": ms[label],
                    "float32_vs_float64": precision,
                    "normal_f32_vs_f64_deg": float(
                        np.max(_angle_deg(per_time[TIMES[0]]["normal"], exact["normal"]))
                    ),
                    "spectral": _spectral_distance(ref, fft_slope_distribution(ocean)),
                    **_scores(ref, per_time, REF_RESOLUTION // n),
                }
            )
            log(f"  {label} N={n}: {ms[label]:.2f} ms")
    pts = _mesh_points()
    spacing = 200.0 / (MESH_VERTICES - 1)
    series = {"Gerstner": 0.0, "Gerstner, λ ≥ 2Δx (LOD)": 2 * spacing}
    for count in WAVE_COUNTS:
        sets = {
            label: WaveSet.from_spectrum(sea(), count=count, min_wavelength=lam)
            for label, lam in series.items()
        }
        repeats = 5 if quick else max(5, min(30, int(4096 / count)))
        # Timed as the add-on runs a mesh: the cos/sin(k·x) table is built once per mesh
        # (PointEvaluator), each frame is one matrix product; float32 as Blender gets it.
        meshes = {label: w.at(pts) for label, w in sets.items()}
        ms = interleaved_ms(
            {
                label: lambda i, m=m: m.evaluate(0.04 * i, FIELDS, np.float32)
                for label, m in meshes.items()
            },
            repeats,
        )
        for label, waves in sets.items():
            per_time = {t: meshes[label].evaluate(t, FIELDS, np.float32) for t in TIMES}
            exact = waves.evaluate(pts, TIMES[0], FIELDS, np.float64)
            precision = (
                float(np.max(np.abs(per_time[TIMES[0]]["displacement"] - exact["displacement"])))
                / ref.hs
            )
            spectral = _spectral_distance(
                ref, slope_distribution(waves.wavevector, 0.5 * waves.amplitude**2)
            )
            rows.append(
                {
                    "method": label,
                    "setting": count,
                    "points": len(pts),
                    "ms": ms[label],
                    "float32_vs_float64": precision,
                    "spectral": spectral,
                    **_scores(ref, per_time),
                }
            )
            log(f"  {label} {count} waves: {ms[label]:.2f} ms")
    rows.sort(
        key=lambda r: (
            list(series).index(r["method"]) + 2
            if r["method"] in series
            else 0
            if r["method"] == "FFT float32"
            else 1,
            r["setting"],
        )
    )
    for r in rows:
        r["default"] = DEFAULTS.get((r["method"], r["setting"]), "")
    return ref, rows


# A point dominates another only by a margin the timing noise of this shared machine cannot
# fake: ≥ 10 % faster and no worse, or ≥ 5 % more accurate and no slower. (float32 and float64
# outputs of one FFT size are the same float64 computation, cast once: they tie.)
TIME_MARGIN, ERROR_MARGIN = 0.9, 0.95


def pareto(rows, key):
    """Rows with `key` that no other row dominates (by the margins above)."""
    pts = [r for r in rows if key in r]

    def dominates(o, r):
        return (o["ms"] <= TIME_MARGIN * r["ms"] and o[key] <= r[key]) or (
            o["ms"] <= r["ms"] and o[key] <= ERROR_MARGIN * r[key]
        )

    return [r for r in pts if not any(o is not r and dominates(o, r) for o in pts)]
