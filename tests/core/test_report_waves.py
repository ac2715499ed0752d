"""The report's four-wave scene (eq. 3.0.1) against a literal transcription of its printed
formulas, its Froude scaling, and its unit normal against the displaced surface."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import WaveSet
from ocean_gerstner.core.report_waves import FIELDS, PRINTED_FIELDS, ReportWaves

# Eq. (3.0.1) as SEED_REPORT.md prints it, typed in again here.
G, KAPPA, PI = 9.81, 0.2, 3.14159265358979
WAVES = (  # (c of ω = sqrt(c·π·g), φ/ω, A, D)
    (2.0, 0.4, 0.010, (0.0, 0.5)),
    (4.0, 0.3, 0.008, (0.8, 0.7)),
    (10.0, 0.3, 0.017, (0.6, 0.6)),
    (1.0, 0.1, 0.003, (0.7, -0.3)),
)


def _transcription(x, y, t):
    """Eq. 2.2.2-2.2.5 at one rest point, one wave at a time: P, N, B, T."""
    px, py, pz = x, y, 0.0
    n = [0.0, 0.0, 1.0]
    b = [1.0, 0.0, 0.0]
    tg = [0.0, 1.0, 0.0]
    for c, p, a, (dx, dy) in WAVES:
        w = math.sqrt(c * PI * G)
        phi = p * w
        q = KAPPA / (w * a * 4)
        alpha = w * (dx * x + dy * y) + phi * t
        wa, s, co = w * a, math.sin(alpha), math.cos(alpha)
        px += q * a * dx * co
        py += q * a * dy * co
        pz += a * s
        n[0] -= dx * wa * co
        n[1] -= dy * wa * co
        n[2] -= q * wa * s
        b[0] -= q * dx * dx * wa * s
        b[1] -= q * dx * dy * wa * s
        b[2] += dx * wa * co
        tg[0] -= q * dx * dy * wa * s
        tg[1] -= q * dy * dy * wa * s
        tg[2] += dy * wa * co
    return np.array([px - x, py - y, pz]), np.array(n), np.array(b), np.array(tg)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_constants_are_the_printed_ones():
    w = ReportWaves()
    assert len(w) == 4 and isinstance(WaveSet.seed_report(), ReportWaves)
    # SEED_REPORT.md's Q_i = κ/(ω_i·A_i·4), rounded there to three decimals (its rounded ω_i
    # are 0.01 % low, which moves Q4 by 1e-3), and wavelengths 2π/(ω_i·|D_i|) of 0.4-1.6.
    q = w.steepness / np.hypot(*np.array([d for *_, d in WAVES]).T)
    np.testing.assert_allclose(q, [0.637, 0.563, 0.168, 3.003], rtol=0, atol=1e-3)
    length = 2 * np.pi / np.hypot(*w.wavevector.T)
    assert 0.4 < length.min() and length.max() < 1.7


def test_matches_the_literal_transcription():
    rng = np.random.default_rng(11)
    waves = ReportWaves()
    worst = 0.0
    for t in (0.0, 0.37, 12.5, 981.0, *rng.uniform(0, 100, 3)):
        pts = rng.uniform(-3, 3, (200, 2))
        got = waves.evaluate(pts, t, fields=FIELDS + PRINTED_FIELDS)
        want = [_transcription(x, y, t) for x, y in pts]
        disp, n, b, tg = (np.array(v) for v in zip(*want, strict=True))
        expected = {
            "displacement": disp,
            "normal_printed": n,
            "binormal_printed": b,
            "tangent_printed": tg,
            "normal": _unit(np.cross(b, tg)),
            "tangent": _unit(b),
            "binormal": _unit(tg),
            "jacobian": b[:, 0] * tg[:, 1] - tg[:, 0] * b[:, 1],
        }
        for name, value in expected.items():
            err = np.abs(got[name] - value).max()
            worst = max(worst, err)
            assert err < 1e-9, (name, t, err)
    print(f"max |ReportWaves - transcription| = {worst:.1e}")


def test_fixed_points_give_the_same_fields():
    waves = ReportWaves(scale=3.0)
    pts = np.random.default_rng(2).uniform(-5, 5, (1000, 2))
    bound = waves.at(pts)
    for t in (0.0, 7.3, 1e6):
        a = waves.evaluate(pts, t, fields=FIELDS + PRINTED_FIELDS)
        b = bound.evaluate(t, fields=FIELDS + PRINTED_FIELDS, dtype=np.float32)
        for name in a:
            assert b[name].dtype == np.float32
            np.testing.assert_allclose(b[name], a[name], rtol=0, atol=1e-6)


@pytest.mark.parametrize("scale", [0.2, 25.0])
def test_froude_scaling(scale):
    """At scale s the sea at (s·x, sqrt(s)·t) is s times the sea at (x, t): same shape."""
    one, big = ReportWaves(), ReportWaves(scale)
    pts = np.random.default_rng(3).uniform(-2, 2, (500, 2))
    for t in (0.0, 2.2, 40.0):
        a = one.evaluate(pts, t, fields=FIELDS + PRINTED_FIELDS)
        b = big.evaluate(pts * scale, t * math.sqrt(scale), fields=FIELDS + PRINTED_FIELDS)
        np.testing.assert_allclose(b["displacement"], scale * a["displacement"], atol=1e-12 * scale)
        for name in set(a) - {"displacement"}:
            np.testing.assert_allclose(b[name], a[name], atol=1e-12)


def test_normal_is_perpendicular_to_the_displaced_surface():
    waves = ReportWaves()
    pts = np.random.default_rng(4).uniform(-2, 2, (400, 2))
    t, h = 3.7, 1e-6

    def surface(p):
        return (
            np.column_stack([p, np.zeros(len(p))])
            + waves.evaluate(p, t, "displacement")["displacement"]
        )

    rx = _unit(surface(pts + [h, 0]) - surface(pts - [h, 0]))
    ry = _unit(surface(pts + [0, h]) - surface(pts - [0, h]))
    f = waves.evaluate(pts, t, fields=("normal", "normal_printed"))
    assert np.abs(np.sum(f["normal"] * rx, axis=1)).max() < 1e-7
    assert np.abs(np.sum(f["normal"] * ry, axis=1)).max() < 1e-7
    np.testing.assert_allclose(np.linalg.norm(f["normal"], axis=1), 1.0, atol=1e-12)
    printed = _unit(f["normal_printed"])
    off = np.degrees(np.arccos(np.clip(np.sum(printed * f["normal"], axis=1), -1, 1)))
    print(f"printed N is up to {off.max():.2f} degrees off the surface normal")


def test_wave_set_columns_describe_the_same_surface():
    """For code written for WaveSet's columns (the OSL shader): WaveSet(columns) is this sea."""
    for scale in (1.0, 20.0):
        r = ReportWaves(scale)
        w = WaveSet(r.amplitude, r.wavevector, r.omega, r.phase, r.steepness)
        pts = np.random.default_rng(5).uniform(-30, 30, (300, 2))
        for t in (0.0, 5.5, 1e5 + 0.37):
            a, b = r.evaluate(pts, t), w.evaluate(pts, t)
            for name in FIELDS:
                np.testing.assert_allclose(a[name], b[name], rtol=0, atol=1e-9 * scale)


def test_never_loops():
    waves = ReportWaves()
    x = np.linspace(-2, 2, 301)
    pts = np.stack(np.meshgrid(x, x, indexing="ij"), axis=-1).reshape(-1, 2)
    for t in (0.0, 1.1, 9.0):
        assert waves.evaluate(pts, t, "jacobian")["jacobian"].min() > 0.5


@pytest.mark.parametrize("scale", [0.0, -1.0, math.inf, math.nan, "2", True])
def test_bad_scale_is_refused(scale):
    with pytest.raises(ValueError, match=r"^scale = "):
        ReportWaves(scale)


def test_bad_fields_are_refused():
    with pytest.raises(ValueError, match="fields"):
        ReportWaves().evaluate(np.zeros((1, 2)), 0.0, fields=("curl",))


def _wavelengths(scale):
    """2π/|k_i| of the transcription's waves at Froude scale s: s·2π/(ω_i·|D_i|)."""
    return np.array(
        [scale * 2 * PI / (math.sqrt(c * PI * G) * math.hypot(*d)) for c, _, _, d in WAVES]
    )


@pytest.mark.parametrize("plane", [0.5, 4.0, 10.0, 200.0, 256.0, 1800.0])
def test_the_froude_scale_fits_the_plane(plane):
    """Planes up to the report's (4 units) keep the printed waves bit for bit; a larger plane
    holds as many of each wave as the report's 4-unit plane does."""
    from ocean_gerstner.core import models, report_waves

    s = report_waves.froude_scale(plane)
    detail = models.ReportModel.choose_detail(None, plane / 29, 0, plane_size=plane)
    assert detail.scale == s
    if plane <= 4.0:
        assert s == 1.0
        assert models.ReportModel.describe(detail) == "Froude scale s = 1: as printed"
    else:
        np.testing.assert_allclose(plane / _wavelengths(s), 4.0 / _wavelengths(1.0), rtol=1e-12)
    waves = models.ReportModel(detail, 0.6).waves
    np.testing.assert_allclose(
        2 * np.pi / np.hypot(*waves.wavevector.T), _wavelengths(s), rtol=1e-12
    )
    # The engine is the printed sea s times larger and sqrt(s) times slower.
    pts = np.random.default_rng(5).uniform(-2, 2, (50, 2))
    for t in (0.0, 3.3):
        got = waves.evaluate(pts * s, t * math.sqrt(s), fields=("displacement",))["displacement"]
        want = np.array([_transcription(x, y, t)[0] for x, y in pts])
        np.testing.assert_allclose(got, s * want, rtol=0, atol=1e-12 * s)


def test_the_scale_and_aliasing_are_said():
    from ocean_gerstner.core import models

    detail = models.ReportModel.choose_detail(None, 200.0 / 64, 0, plane_size=200.0)
    assert models.ReportModel.describe(detail) == ("Froude scale s = 50: lengths × 50, time × 7.07")
    assert models.ReportModel.key(detail, 0.6) != models.ReportModel.key(
        models.ReportModel.choose_detail(None, 0.1, 0), 0.6
    )
    # 0.27-unit spacing: waves 2 and 3 (0.532 and 0.423 long) are shorter than two spacings.
    assert sorted(_wavelengths(1.0))[1] < 0.54 < sorted(_wavelengths(1.0))[2]
    coarse = models.ReportModel.choose_detail(None, 0.27, 0, plane_size=4.0)
    assert models.ReportModel.describe(coarse) == (
        "Froude scale s = 1: as printed; 2 of 4 waves alias (shorter than 2 vertex spacings)"
    )
    # The seed_report preset's 30 × 30 plane 4 units across: the shortest spans 3 spacings.
    assert _wavelengths(1.0).min() / (4.0 / 29) > 3.0


@pytest.mark.parametrize("plane", [0.0, -4.0, math.inf, math.nan, "200"])
def test_a_bad_plane_size_is_refused_by_name(plane):
    from ocean_gerstner.core import models, report_waves

    with pytest.raises(ValueError, match=r"plane_size = .* (must be a number in|is outside)"):
        report_waves.froude_scale(plane)
    with pytest.raises(ValueError, match="plane_size"):
        models.ReportModel.choose_detail(None, 0.1, 0, plane_size=plane)


def test_spectrum_models_ignore_the_plane_size():
    from ocean_gerstner.core import OceanParams, models

    p = OceanParams(resolution=64)
    for name in ("FFT", "GERSTNER"):
        model = models.get(name)
        assert model.choose_detail(p, 2.0, 32, plane_size=4000.0) == model.choose_detail(p, 2.0, 32)
