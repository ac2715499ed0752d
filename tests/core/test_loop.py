"""Seamless loops: the surface and the foam at t + T equal those at t; quantising the
frequencies keeps the sea's height; bad periods are refused."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, loop, models

G = 9.80665
F32 = np.finfo(np.float32).eps


def _grid(size, n):
    x = np.linspace(0.0, size, n)
    return np.stack(np.meshgrid(x, x, indexing="ij"), axis=-1).reshape(-1, 2)


def _assert_periodic(a, b, scale, label):
    """a and b equal within float32 rounding of values of size `scale` (a few ulps)."""
    err = max(
        float(np.max(np.abs(np.asarray(x, np.float64) - y))) for x, y in zip(a, b, strict=True)
    )
    print(f"{label}: max |f(t+T) − f(t)| = {err:.3g} (float32 ulp of the scale {F32 * scale:.3g})")
    assert err <= 8 * F32 * scale


@pytest.mark.parametrize("t", [0.0, 7.3, 1.0e5 + 0.37])
def test_fft_surface_repeats_after_the_period(t):
    period = 20.0
    p = OceanParams(wind_speed=12.0, tile_size=150.0, resolution=64, seed=5, loop_period=period)
    ocean = FFTOcean(p)
    fields = ("displacement", "normal", "jacobian")
    a = ocean.evaluate(t, fields, dtype=np.float32)
    b = ocean.evaluate(t + period, fields, dtype=np.float32)
    scale = float(np.max(np.abs(a["displacement"])))
    _assert_periodic([a[f] for f in fields], [b[f] for f in fields], max(scale, 1.0), "FFT")
    # The free sea does not repeat: the check has teeth.
    free = FFTOcean(OceanParams(wind_speed=12.0, tile_size=150.0, resolution=64, seed=5))
    d = free.evaluate(t, ("displacement",))["displacement"]
    e = free.evaluate(t + period, ("displacement",))["displacement"]
    assert np.max(np.abs(d - e)) > 0.1 * scale


def test_gerstner_set_repeats_and_keeps_the_dispersion_relation():
    period = 30.0
    p = OceanParams(wind_speed=10.0, seed=2, loop_period=period)
    w = WaveSet.from_spectrum(p, count=64)
    cycles = w.omega * period / (2 * math.pi)
    np.testing.assert_allclose(cycles, np.round(cycles), atol=1e-9)
    assert np.all(np.round(cycles) >= 1)
    np.testing.assert_allclose(w.omega**2, G * np.hypot(*w.wavevector.T), rtol=1e-12)  # deep
    pts = _grid(200.0, 40)
    fields = ("displacement", "normal", "jacobian")
    for t in (0.0, 4.1, 2.0e5):
        a = w.evaluate(pts, t, fields, dtype=np.float32)
        b = w.evaluate(pts, t + period, fields, dtype=np.float32)
        _assert_periodic([a[f] for f in fields], [b[f] for f in fields], 1.0, "Gerstner")


def test_report_set_repeats_after_the_period():
    period = 3.0
    p = OceanParams(loop_period=period)
    cls = models.get("SEED_REPORT")
    detail = cls.choose_detail(p, 0.1, 4)
    model = cls(detail, 0.6)
    cycles = model.waves.omega * period / (2 * math.pi)
    np.testing.assert_allclose(cycles, np.round(cycles), atol=1e-9)
    prepared = model.prepare(_grid(10.0, 30))
    for t in (0.0, 1.7, 5.0e4):
        a, b = model.evaluate(prepared, t), model.evaluate(prepared, t + period)
        _assert_periodic(
            [a["displacement"], a["normal"]], [b["displacement"], b["normal"]], 1.0, "report"
        )
    assert model.key(detail, 0.6) != cls.key(cls.choose_detail(OceanParams(), 0.1, 4), 0.6)


def _fft_hs(ocean, times):
    """4·sqrt of the tile's height variance, averaged over the given times."""
    var = [np.var(ocean.evaluate(t, ("displacement",))["displacement"][..., 2]) for t in times]
    return 4.0 * math.sqrt(np.mean(var))


@pytest.mark.parametrize("period", [8.0, 60.0])
def test_quantisation_keeps_the_fft_significant_wave_height(period):
    # Tp ≈ 7 s; a 2 km tile holds modes down to ω = 0.18 rad/s, below ω0/2 for T = 8 s: under
    # a floor they would vanish, rounded to 0 they would freeze; here they travel at ω0.
    base = OceanParams(wind_speed=10.0, tile_size=2000.0, resolution=64, seed=3)
    looped = OceanParams.from_dict({**base.to_dict(), "loop_period": period})
    free_ocean, loop_ocean = FFTOcean(base), FFTOcean(looped)
    # Over one period the looped sea's time average is exact; the free sea's over a long span.
    hs_loop = _fft_hs(loop_ocean, np.arange(64) * period / 64)
    hs_free = _fft_hs(free_ocean, np.linspace(0.0, 4000.0, 257))
    _, _, h0, h0m, omega = free_ocean.modes
    energy = np.abs(h0) ** 2 + np.abs(h0m) ** 2
    slow = np.sum(energy[(omega > 0) & (omega < 0.5 * loop.fundamental(period))]) / energy.sum()
    change = hs_loop / hs_free - 1.0
    print(
        f"FFT T = {period} s: Hs {hs_free:.4f} -> {hs_loop:.4f} m ({100 * change:+.2f} %); "
        f"energy below ω0/2 (would stop travelling): {100 * slow:.2f} %"
    )
    assert abs(change) < 0.02


@pytest.mark.parametrize("period", [8.0, 60.0])
def test_quantisation_keeps_the_gerstner_significant_wave_height(period):
    # A set's time-averaged height variance is Σ A²/2 when its frequencies differ (the free
    # set). Quantised, waves sharing an ω interfere without averaging out in time: one sea
    # varies by a few % (more for short loops), the expectation over seeds stays Σ A²/2.
    pts = _grid(2000.0, 40)
    ratios = []
    for seed in range(8):
        base = OceanParams(wind_speed=10.0, seed=seed)
        free = WaveSet.from_spectrum(base, count=128)
        waves = WaveSet.from_spectrum(
            OceanParams(wind_speed=10.0, seed=seed, loop_period=period), count=128
        )
        np.testing.assert_array_equal(waves.amplitude, free.amplitude)
        ev = waves.at(pts)
        z = [
            ev.evaluate(t, ("displacement",))["displacement"][:, 2]
            for t in np.arange(32) * period / 32
        ]
        ratios.append(np.mean(np.square(z)) / (np.sum(free.amplitude**2) / 2))
    change = math.sqrt(np.mean(ratios)) - 1.0
    spread = np.sqrt(ratios) - 1.0
    print(
        f"Gerstner T = {period} s: Hs change {100 * change:+.2f} % over 8 seeds "
        f"(one sea: {100 * spread.min():+.1f} % .. {100 * spread.max():+.1f} %)"
    )
    assert abs(change) < 0.02


@pytest.mark.parametrize("model_name", ["FFT", "GERSTNER"])
def test_looped_foam_has_no_jump_at_the_seam(model_name):
    fps, frames = 24, 96
    period = frames / fps
    p = OceanParams(wind_speed=20.0, tile_size=80.0, resolution=32, seed=1, loop_period=period)
    cls = models.get(model_name)
    model = cls(cls.choose_detail(p, 80.0 / 31, 64), 1.0)
    prepared = model.prepare(_grid(80.0, 32) * (31 / 32))  # on the 2.5 m tile grid
    history = model.foam_history(prepared, threshold=1.0, decay_time=1.5)
    seq = np.array([model.evaluate(prepared, f / fps, history)["foam"] for f in range(frames + 2)])
    assert seq.max() > 0.2  # there is foam to jump
    steps = np.abs(np.diff(seq[:frames], axis=0)).max(axis=1)
    seam = float(np.abs(seq[frames] - seq[frames - 1]).max())
    again = float(np.abs(seq[frames] - seq[0]).max())
    print(
        f"{model_name}: foam |f(T) − f(0)| = {again:.2g}, seam step {seam:.3g}, "
        f"largest step inside the loop {steps.max():.3g}"
    )
    assert again <= 1e-5
    assert seam <= steps.max() + 1e-5
    # A second history played from a later loop gives the same foam (the lattice wraps).
    late = model.foam_history(prepared, threshold=1.0, decay_time=1.5)
    np.testing.assert_allclose(
        model.evaluate(prepared, 7 * period + 0.5, late)["foam"], seq[12], atol=1e-5
    )


@pytest.mark.parametrize("value", [-1.0, 2e6, math.nan, math.inf])
def test_bad_periods_are_refused_naming_the_field(value):
    with pytest.raises(ValueError, match="loop_period = "):
        OceanParams(loop_period=value)


def test_a_period_under_two_frames_is_refused():
    with pytest.raises(ValueError, match=r"loop_period = 0.05 s is shorter than 2 frames at 24"):
        loop.check_period(0.05, fps=24)
    assert loop.check_period(2 / 24, fps=24) == pytest.approx(2 / 24)
    assert loop.check_period(0.0, fps=24) == 0.0
