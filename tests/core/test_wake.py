"""Kelvin wakes, measured from the computed surface: hydrostatics of a still patch, Havelock's
steady integral as a second method, the wedge angle in deep and shallow water, the transverse
wavelength, decay, symmetry, the foam trail, purity of frames and the argument checks; steady
frames' boat-frame tables against the exact sum, and the frames that must not use them."""

import functools
import math

import numpy as np
import pytest

from ocean_gerstner.core import dispersion, wake, wake_steady

G = dispersion.GRAVITY
U, RADIUS, DRAFT = 4.0, 2.5, 0.1  # Froude number on the radius U/sqrt(g·b) ≈ 0.8
WAVELENGTH = 2 * math.pi * U**2 / G  # the transverse wavelength Kelvin's theory predicts
# Wavelengths of the longest steady wake here whose boat-frame table fits MAX_NODES (1.5 M
# nodes; the 16 of the far-field tests would need 7.6 M: those frames sum the emissions).
TABLE_REACH = 7.0
# Bilinear interpolation's bound on a wave of length λ_s at NODES_PER_WAVE nodes: (πh/λ)²/2.
TABLE_BOUND = (math.pi / wake_steady.NODES_PER_WAVE) ** 2 / 2


@functools.cache
def _steady(depth=math.inf, reach=16.0, **kwargs):
    """A source on a straight track along +x at U since long enough for a steady wake out to
    `reach` wavelengths behind it; returns (wake, t, source position at t)."""
    history = 2.6 * reach * WAVELENGTH / U
    t = history + 10.0
    times = np.linspace(0.0, t + 10.0, 400)
    path = np.stack([U * times, np.zeros_like(times)], axis=1)
    w = wake.KelvinWake(
        times, path, radius=RADIUS, draft=DRAFT, depth=depth, history=history, **kwargs
    )
    return w, t, np.array([U * t, 0.0])


def _height(w, t, pts, exact=False):
    return w.evaluate(pts, t, ("displacement",), exact=exact)["displacement"][:, 2]


def _edge_angle(depth, lo, hi, r_range=(6.0, 16.0)):
    """The wedge's half-angle from the wave field: on rays from the source at angles lo..hi
    (degrees), the RMS height over windows of 2 wavelengths, averaged over r_range; the edge is
    where this envelope falls fastest outside its maximum. For the caustic at the cusp line the
    envelope is an Airy function Ai(z), whose inflection (Ai'' = z·Ai = 0) is exactly at z = 0:
    the steepest fall marks the cusp line at every distance. Returns (edge, angle of max)."""
    w, t, src = _steady(depth, r_range[1])
    theta = np.radians(np.arange(lo, hi, 0.1))
    r = np.arange(r_range[0], r_range[1], 1 / 16) * WAVELENGTH
    th, rr = np.meshgrid(theta, r, indexing="ij")
    pts = src + np.stack([-rr * np.cos(th), rr * np.sin(th)], axis=-1).reshape(-1, 2)
    h = _height(w, t, pts).reshape(th.shape)
    windows = h[:, : len(r) // 32 * 32].reshape(len(theta), -1, 32)
    envelope = np.sqrt((windows**2).mean(axis=-1)).mean(axis=1)
    top = int(np.argmax(envelope))
    edge = top + int(np.argmin(np.gradient(envelope, theta)[top:]))
    return math.degrees(theta[edge]), math.degrees(theta[top])


def _havelock_angle(froude_depth):
    """Cusp half-angle by ray theory (Havelock 1908): a steady wave at angle ψ to the track has
    phase speed U·cos ψ; its energy leaves the source at U − c_g(cos ψ, sin ψ); the wedge is the
    widest such ray. Computed here from ω² = g·k·tanh(k·h) by bisection."""
    h = U**2 / (G * froude_depth**2) if froude_depth else math.inf
    best = 0.0
    for psi in np.linspace(1e-3, math.pi / 2 - 1e-3, 4000):
        c2 = (U * math.cos(psi)) ** 2
        if math.isfinite(h) and c2 >= G * h:
            continue  # no wave at this angle is slow enough
        lo, hi = 1e-9, 1e4
        for _ in range(100):  # phase speed² = g·tanh(kh)/k decreases with k
            mid = math.sqrt(lo * hi)
            c_mid = G * (math.tanh(mid * h) if math.isfinite(h) else 1.0) / mid
            lo, hi = (mid, hi) if c_mid > c2 else (lo, mid)
        k = lo
        kh = k * h if math.isfinite(h) else math.inf
        cg = 0.5 * math.sqrt(c2) * (1 + (2 * kh / math.sinh(2 * kh) if kh < 300 else 0.0))
        best = max(best, math.atan2(cg * math.sin(psi), U - cg * math.cos(psi)))
    return math.degrees(best)


def test_still_patch_presses_in_its_static_depression():
    # Hydrostatics: a pressure ρ·g·d·e^{−r²/b²} held still depresses the surface by exactly that.
    times, path = np.array([0.0, 200.0]), np.zeros((2, 2))
    r = np.linspace(0.0, 3.0, 13)
    for depth in (math.inf, 3.0):
        w = wake.KelvinWake(times, path, radius=1.0, draft=0.2, depth=depth, history=30.0)
        h = _height(w, 100.0, np.stack([r, 0 * r], axis=1))
        err = np.abs(h + 0.2 * np.exp(-(r**2))).max()
        print(f"depth {depth}: static depression within {err / 0.2:.1%} of the draft")
        assert err < 0.02 * 0.2


def test_still_patch_slopes_are_those_of_its_static_depression():
    # The slope of η = −d·e^{−r²/b²} is 2·d·r/b²·e^{−r²/b²} outwards, zero at the centre: the
    # tables' radial fields over r, and their r → 0 limit, give the slope of the height (a
    # wrong limit or factor would be off by tens of %; the age quadrature leaves ~3 %, as it
    # leaves the heights 1.4 % of the draft).
    times, path = np.array([0.0, 200.0]), np.zeros((2, 2))
    r = np.linspace(0.0, 3.0, 13)
    angle = np.linspace(0.0, 2 * np.pi, 13)
    pts = np.stack([r * np.cos(angle), r * np.sin(angle)], axis=1)
    w = wake.KelvinWake(times, path, radius=1.0, draft=0.2, history=30.0)
    grad = w.evaluate(pts, 100.0, ("gradient",))["gradient"]
    expected = (2 * 0.2 * r * np.exp(-(r**2)))[:, None] * np.stack(
        [np.cos(angle), np.sin(angle)], 1
    )
    err = np.abs(grad - expected).max() / np.abs(expected).max()
    print(f"static slopes within {err:.1%} of their largest")
    assert err < 0.05


def test_near_field_matches_havelocks_steady_integral():
    # Second method: the steady wake of the same patch moving at U in the source's frame,
    # η̂ = −ω²/(ω² + (ε − i·kx·U)²)·d·π·b²·e^{−k²b²/4} (Rayleigh's damping ε selects the
    # waves behind), summed by FFT at ε and ε/2 and extrapolated to ε → 0 (the error is ∝ ε).
    n, size = 512, 40 * WAVELENGTH
    k1 = 2 * np.pi * np.fft.fftfreq(n, size / n)
    kx, ky = np.meshgrid(k1, k1, indexing="ij")
    k = np.hypot(kx, ky)
    patch = DRAFT * np.pi * RADIUS**2 * np.exp(-(k**2) * RADIUS**2 / 4) / (size / n) ** 2
    khat = np.divide(1j * kx, k, out=np.zeros_like(kx, dtype=complex), where=k > 0)
    fields = []
    for eps in (0.05, 0.025):
        s = eps * G / U - 1j * kx * U
        eta = -G * k / (G * k + s**2) * patch
        fields.append([np.fft.fftshift(np.fft.ifft2(f).real) for f in (eta, 1j * kx * eta)])
        fields[-1].append(np.fft.fftshift(np.fft.ifft2(khat * eta).real))
    steady = [2 * b - a for a, b in zip(*fields, strict=True)]
    x = (np.arange(n) - n // 2) * size / n
    near = np.abs(x) <= WAVELENGTH
    xx, yy = np.meshgrid(x[near], x[near], indexing="ij")
    disk = np.hypot(xx, yy) <= WAVELENGTH
    w, t, src = _steady(reach=4.0)
    out = w.evaluate(src + np.stack([xx[disk], yy[disk]], axis=1), t)
    ours = [out["displacement"][:, 2], out["gradient"][:, 0], out["displacement"][:, 0]]
    for name, a, b in zip(("height", "x slope", "x displacement"), ours, steady, strict=True):
        ref = b[np.ix_(near, near)][disk]
        rms_diff, rms = np.sqrt(np.mean((a - ref) ** 2)), np.sqrt(np.mean(ref**2))
        print(f"{name}: RMS difference {rms_diff / rms:.1%} of RMS within one wavelength")
        assert rms_diff < 0.05 * rms


def test_deep_water_wedge_is_kelvins():
    edge, top = _edge_angle(math.inf, 10.0, 30.0)
    print(f"deep water: edge {edge:.2f}° (Kelvin 19.47°), amplitude maximum at {top:.2f}°")
    assert abs(edge - math.degrees(math.asin(1 / 3))) <= 1.0
    assert _havelock_angle(0.0) == pytest.approx(19.47, abs=0.01)


@pytest.mark.parametrize("froude_depth", [0.8, 2.0, 3.0])
def test_shallow_water_wedge_is_havelocks(froude_depth):
    depth = U**2 / (G * froude_depth**2)
    expected = _havelock_angle(froude_depth)
    edge, _ = _edge_angle(depth, expected - 12.0, expected + 12.0, (5.0, 12.0))
    print(f"Fr_h = {froude_depth}: edge {edge:.2f}°, Havelock {expected:.2f}°")
    assert abs(edge - expected) <= 1.5
    if froude_depth > 1:
        assert expected == pytest.approx(math.degrees(math.asin(1 / froude_depth)), abs=0.05)


def test_supercritical_wedge_narrows_and_loses_its_transverse_waves():
    angles = [_edge_angle(U**2 / (G * f**2), 10.0, 50.0, (5.0, 12.0))[0] for f in (1.5, 2, 3)]
    assert angles[0] > angles[1] > angles[2]
    behind = np.stack([-np.linspace(4, 10, 200) * WAVELENGTH, np.zeros(200)], axis=1)
    rms = {}
    for f in (0.0, 2.0):
        w, t, src = _steady(U**2 / (G * f**2) if f else math.inf, 12.0 if f else 16.0)
        rms[f] = np.sqrt(np.mean(_height(w, t, src + behind) ** 2))
    print(
        f"edges at Fr_h 1.5, 2, 3: {', '.join(f'{a:.2f}°' for a in angles)}; on-track RMS "
        f"4-10 wavelengths behind, Fr_h 2 / deep: {rms[2.0] / rms[0.0]:.1e}"
    )
    assert rms[2.0] < 0.1 * rms[0.0]


def _table_wake(depth=math.inf):
    w, t, src = _steady(depth, TABLE_REACH)
    assert w.steady(t) is not None  # the tests using it measure the table path
    return w, t, src


def test_table_path_wedge_is_kelvins():
    _table_wake()
    edge, top = _edge_angle(math.inf, 10.0, 30.0, (4.0, TABLE_REACH))
    print(f"table path: edge {edge:.2f}° (Kelvin 19.47°), amplitude maximum at {top:.2f}°")
    assert abs(edge - math.degrees(math.asin(1 / 3))) <= 1.0


@pytest.mark.parametrize(("reach", "x_max"), [(16.0, 10.0), (TABLE_REACH, 6.0)])
def test_transverse_wavelength_and_decay_along_the_track(reach, x_max):
    w, t, src = _steady(reach=reach)
    assert (w.steady(t) is None) == (reach > TABLE_REACH)  # exact sum, table path
    x = np.arange(2.0, x_max, 1 / 64) * WAVELENGTH
    h = _height(w, t, np.stack([src[0] - x, np.zeros_like(x)], axis=1))
    up = np.flatnonzero((h[:-1] < 0) & (h[1:] >= 0))
    crossing = x[up] - h[up] * (x[up + 1] - x[up]) / (h[up + 1] - h[up])
    measured = np.mean(np.diff(crossing))
    crests = [h[a:b].max() for a, b in zip(up[:-1], up[1:], strict=True)]
    slope = np.polyfit(np.log(crossing[:-1]), np.log(crests), 1)[0]
    print(
        f"transverse wavelength {measured / WAVELENGTH:.4f} × 2πU²/g; crest heights "
        f"{crests[0]:.4f} → {crests[-1]:.4f} m, decay ∝ distance^{slope:.2f} (theory −0.5)"
    )
    assert measured == pytest.approx(WAVELENGTH, rel=0.05)
    assert np.all(np.diff(crests) < 0)
    assert -0.65 < slope < -0.35


@pytest.mark.parametrize(("reach", "behind", "aside"), [(16.0, 12, 6), (TABLE_REACH, 6, 4)])
def test_pattern_is_symmetric_about_the_track(reach, behind, aside):
    w, t, src = _steady(reach=reach)
    rng = np.random.default_rng(0)
    pts = src + rng.uniform([-behind, 0], [1, aside], (2000, 2)) * WAVELENGTH
    a = w.evaluate(pts, t)
    b = w.evaluate(pts * [1, -1], t)
    scale = {name: np.abs(a[name]).max() for name in a}
    mirror = np.array([1, -1, 1])
    for name, flip in (("displacement", mirror), ("gradient", mirror[:2]), ("foam", 1)):
        asymmetry = np.abs(a[name] - b[name] * flip).max() / scale[name]
        print(f"{name}: asymmetry {asymmetry:.1e} of its largest value")
        assert asymmetry <= 1e-5  # float32 pair arithmetic, summed in a different order


def test_foam_trail_decays_with_its_decay_time():
    w, t, src = _steady(reach=4.0, foam_decay=5.0, foam_spread=0.0)
    behind = np.array([10.0, 20.0, 40.0])
    on = w.evaluate(np.stack([src[0] - behind, 0 * behind], 1), t, ("foam",))["foam"]
    side = w.evaluate(np.stack([src[0] - behind, 0 * behind + RADIUS], 1), t, ("foam",))["foam"]
    ahead = w.evaluate([[src[0] + 5 * RADIUS, 0.0]], t, ("foam",))["foam"]
    expected = np.exp(-behind / U / 5.0)
    print(f"foam on the track {on} vs e^(−age/τ) {expected}; one radius aside {side / on}")
    np.testing.assert_allclose(on, expected, rtol=0.03)
    np.testing.assert_allclose(side / on, math.exp(-1), rtol=0.03)
    assert ahead[0] < 1e-6


def test_gradient_is_the_slope_of_the_height():
    # Of the emissions' sum (the tables' radial fields); a steady frame's boat-frame table
    # interpolates height and gradient each from these (test_steady_table_*).
    w, t, src = _steady(reach=4.0)
    pts = src + np.random.default_rng(1).uniform([-3, -2], [0.5, 2], (300, 2)) * WAVELENGTH
    d = 0.02
    fd = np.stack(
        [
            (_height(w, t, pts + e, True) - _height(w, t, pts - e, True)) / (2 * d)
            for e in ([d, 0], [0, d])
        ],
        axis=1,
    )
    grad = w.evaluate(pts, t, ("gradient",), exact=True)["gradient"]
    assert np.abs(grad - fd).max() < 0.02 * np.abs(fd).max()


def test_a_frame_is_a_smooth_function_of_its_time_alone():
    w, t, src = _steady(reach=4.0)
    pts = src + np.random.default_rng(2).uniform([-4, -2], [1, 2], (500, 2)) * WAVELENGTH
    alone = w.evaluate(pts, t)
    for s in np.arange(t - 3.0, t + 3.0, 0.37):
        w.evaluate(pts, s)
    again = w.evaluate(pts, t)
    for name in alone:
        np.testing.assert_array_equal(alone[name], again[name])
    # No jumps (emissions slide with t, the path's ends fade): over 0.1 ms the surface moves
    # by less than 1e-3 of its height range, and evenly.
    steps = [_height(w, s, pts) for s in t + np.array([0.0, 1e-4, 2e-4])]
    scale = np.abs(steps[0]).max()
    assert np.abs(steps[1] - steps[0]).max() < 1e-3 * scale
    assert np.abs(steps[2] - 2 * steps[1] + steps[0]).max() < 1e-5 * scale


def test_far_from_the_path_the_sea_is_untouched():
    w, t, src = _steady(reach=4.0)
    far = src + np.array([[5e3, 0.0], [0.0, -3e3], [-1e4, 1e4]])
    out = w.evaluate(far, t)
    np.testing.assert_array_equal(out["displacement"], 0.0)
    np.testing.assert_array_equal(out["normal"], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(out["foam"], 0.0)
    before = w.evaluate([src], -50.0)  # before the path starts
    np.testing.assert_array_equal(before["displacement"], 0.0)
    assert w.bounds(-50.0) is None
    x0, y0, x1, y1 = w.bounds(t)
    assert x0 < src[0] < x1 and y0 < 0 < y1
    edge = np.array([[x0 - 0.01, 0.0], [x1 + 0.01, 0.0], [src[0], y0 - 0.01], [src[0], y1 + 0.01]])
    out = w.evaluate(edge, t)
    for name in ("displacement", "gradient", "foam"):
        np.testing.assert_array_equal(out[name], 0.0)


def test_tables_that_would_not_fit_are_refused():
    times = np.array([0.0, 10.0])
    path = np.array([[0.0, 0.0], [200.0, 0.0]])  # 20 m/s
    with pytest.raises(ValueError, match=r"^history = 600 s .* MiB"):
        wake.KelvinWake(times, path, radius=0.2, history=600.0)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"times": [0.0, 0.0]}, "times"),
        ({"times": [0.0]}, "times"),
        ({"positions": [[0.0, 0.0]]}, "positions"),
        ({"positions": [[0.0, 0.0], [math.nan, 0.0]]}, "positions"),
        ({"radius": 0.0}, "radius"),
        ({"depth": 0.0}, "depth"),
        ({"history": -1.0}, "history"),
        ({"foam_decay": -1.0}, "foam_decay"),
        ({"foam_spread": math.inf}, "foam_spread"),
        ({"choppiness": -0.5}, "choppiness"),
        ({"draft": math.nan}, "draft"),
    ],
)
def test_bad_wakes_are_refused(kwargs, name):
    args = {"times": [0.0, 1.0], "positions": [[0.0, 0.0], [1.0, 0.0]], **kwargs}
    with pytest.raises(ValueError, match=f"^{name} "):
        wake.KelvinWake(**args)


@pytest.mark.parametrize(
    ("args", "name"), [(([[0.0, 0.0]], math.nan), "t"), (([[0.0]], 1.0), "points_xy")]
)
def test_bad_evaluations_are_refused(args, name):
    w = wake.KelvinWake([0.0, 1.0], [[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match=f"^{name} "):
        w.evaluate(*args)
    with pytest.raises(ValueError, match="^fields "):
        w.evaluate([[0.0, 0.0]], 0.5, ("height",))


def _straight(speed, heading_deg, radius, history, draft=DRAFT, wobble=0.0):
    """A source crossing at `speed` along a heading for long enough (its path sampled per
    frame, a sideways sinusoid of amplitude `wobble` m added); returns (wake, t)."""
    times = np.arange(0.0, history + 20.0, 1 / 24)
    a = math.radians(heading_deg)
    along, across = speed * times, wobble * np.sin(2 * math.pi * times / 7.0)
    path = np.stack(
        [3.0 + along * math.cos(a) - across * math.sin(a), -7.0 + along * math.sin(a)
         + across * math.cos(a)], axis=1
    )  # fmt: skip
    w = wake.KelvinWake(times, path, radius=radius, draft=draft, history=history)
    return w, history + 10.0


def _in_bounds(w, t, count, seed):
    x0, y0, x1, y1 = w.bounds(t)
    return np.random.default_rng(seed).uniform([x0, y0], [x1, y1], (count, 2))


@pytest.mark.parametrize(
    ("speed", "heading", "radius", "history"),
    [(6.0, 30.0, 1.3, 10.0), (U, -120.0, RADIUS, 26.0)],  # the boat demo's; the tests' scale
)
def test_steady_table_equals_the_exact_sum_within_its_bound(speed, heading, radius, history):
    w, t = _straight(speed, heading, radius, history)
    assert w.steady(t) is not None
    pts = _in_bounds(w, t, 40_000, 3)
    table, exact = w.evaluate(pts, t), w.evaluate(pts, t, exact=True)
    fields = {
        "height": (table["displacement"][:, 2], exact["displacement"][:, 2]),
        "x displacement": (table["displacement"][:, 0], exact["displacement"][:, 0]),
        "y displacement": (table["displacement"][:, 1], exact["displacement"][:, 1]),
        "x slope": (table["gradient"][:, 0], exact["gradient"][:, 0]),
        "y slope": (table["gradient"][:, 1], exact["gradient"][:, 1]),
        "foam": (table["foam"], exact["foam"]),
    }
    for name, (a, b) in fields.items():
        peak = np.abs(b).max()
        rms, worst = np.sqrt(np.mean((a - b) ** 2)) / peak, np.abs(a - b).max() / peak
        print(f"{name}: table − exact RMS {rms:.1e}, max {worst:.1e} of the peak")
        assert 0 < worst < TABLE_BOUND and rms < TABLE_BOUND / 10


@pytest.mark.parametrize(
    ("speed", "heading", "radius", "history", "draft"),
    [(6.0, 0.0, 1.3, 10.0, 0.3), (U, -90.0, RADIUS, 26.0, DRAFT)],
)
def test_a_steady_frame_leaves_out_only_what_is_under_the_floors(
    speed, heading, radius, history, draft
):
    # The points of `bounds` outside `visible_bounds`: the exact sum there is under every
    # floor; along an axis they are a good part of the bounds (the flanks, the bow's far side;
    # a track at 45° turns the box of the pattern's support to about `bounds` itself).
    w, t = _straight(speed, heading, radius, history, draft)
    pts = _in_bounds(w, t, 40_000, 5)
    x0, y0, x1, y1 = w.visible_bounds(t)
    inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
    assert (~inside).mean() > 0.2
    exact = w.evaluate(pts[~inside], t, exact=True)
    d = exact["displacement"]
    worst = {
        "height": (np.abs(d[:, 2]).max(), wake.FLOOR_LENGTH),
        "horizontal displacement": (np.hypot(d[:, 0], d[:, 1]).max(), wake.FLOOR_LENGTH),
        "slope": (np.hypot(*exact["gradient"].T).max(), wake.FLOOR_SLOPE),
        "foam": (exact["foam"].max(), wake.FLOOR_FOAM),
    }
    for name, (value, floor) in worst.items():
        print(f"{name}: at most {value:.2e} outside ({(~inside).mean():.0%}; floor {floor:g})")
        assert value < floor
    assert np.abs(w.evaluate(pts, t)["displacement"][:, 2]).max() > 100 * wake.FLOOR_LENGTH


def test_nearly_steady_paths_use_the_table_within_its_tolerance_only():
    # Steady means every emission within λ_s/(2π·100) of the straight track.
    tol = wake_steady.shortest_wave(1.3) / (2 * math.pi * 100)
    for wobble, steady in ((0.3 * tol, True), (3.0 * tol, False)):
        w, t = _straight(6.0, 30.0, 1.3, 10.0, wobble=wobble)
        assert (w.steady(t) is not None) == steady


def _assert_exact(w, t, seed):
    assert w.steady(t) is None
    pts = _in_bounds(w, t, 5000, seed)
    a, b = w.evaluate(pts, t), w.evaluate(pts, t, exact=True)
    for name in a:
        np.testing.assert_array_equal(a[name], b[name])
    assert w.visible_bounds(t) == w.bounds(t)


def test_turns_speed_changes_and_start_ups_sum_the_emissions():
    times = np.arange(0.0, 40.0, 1 / 24)
    turn = 40.0 * np.stack([np.cos(times / 8.0), np.sin(times / 8.0)], axis=1)  # 5 m/s
    _assert_exact(wake.KelvinWake(times, turn, radius=1.3, history=10.0), 30.0, 4)
    faster = np.stack([2.0 * times + 0.05 * times**2, 0 * times], axis=1)
    _assert_exact(wake.KelvinWake(times, faster, radius=1.3, history=10.0), 30.0, 5)
    straight = np.stack([5.0 * times, 0 * times], axis=1)
    w = wake.KelvinWake(times, straight, radius=1.3, history=10.0)
    _assert_exact(w, 9.0, 6)  # under way for less than its history
    _assert_exact(w, 39.5, 7)  # the path's end fades it out
    assert w.steady(25.0) is not None


@pytest.mark.parametrize("steady", [True, False])
def test_a_grid_of_points_gets_the_same_wake_through_its_axes(steady):
    # Without a spacing, evaluate_grid turns the grid's axes into the boat frame (steady) or
    # sums at its points: the same fields as evaluate at those points, as float32 planes.
    if steady:
        w, t = _straight(U, 35.0, RADIUS, 10.0)
    else:
        times = np.arange(0.0, 40.0, 1 / 24)
        turn = 40.0 * np.stack([np.cos(times / 8.0), np.sin(times / 8.0)], axis=1)
        w, t = wake.KelvinWake(times, turn, radius=1.3, history=10.0), 30.0
    assert (w.steady(t) is not None) == steady
    x0, y0, x1, y1 = w.visible_bounds(t)
    xs, ys = np.linspace(x0, x1, 61), np.linspace(y0, y1, 47)
    grid = w.evaluate_grid(xs, ys, t)
    points = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    want = w.evaluate(points, t, wake.GRID_FIELDS)
    for name, planes in grid.items():
        assert planes.dtype == np.float32
        value = want[name].T.reshape(planes.shape)
        peak = np.abs(value).max()
        assert peak > 0
        # float32 boat-frame coordinates: ~1e-4 of a table node, far under its own bound
        np.testing.assert_allclose(planes, value, rtol=0, atol=1e-5 * peak)


@pytest.mark.parametrize(
    ("speed", "heading", "radius", "history", "step"),
    [(5.0, 0.0, 1.2, 8.0, 200 / 255), (6.0, 30.0, 1.3, 10.0, 0.5), (4.0, 200.0, 1.0, 6.0, 1.7)],
)
def test_a_uniform_grid_takes_its_wake_from_its_world_table(speed, heading, radius, history, step):
    # With its spacing a steady frame slices the grid's world-axes table (Catmull-Rom from the
    # boat-frame one, then bilinear at Δ/m): the exact sum within the same bound as the
    # boat-frame table's, on blocks of a grid anywhere in the pattern (here the visible box of
    # a mesh whose vertices sit off the source's lattice); a second block of the same grid
    # reuses the table.
    w, t = _straight(speed, heading, radius, history)
    assert w.steady(t) is not None
    x0, y0, x1, y1 = w.visible_bounds(t)
    origin = np.array([0.137, -0.291])  # the mesh's first vertex: any offset
    xs, ys = (o + np.arange(math.ceil((a - o) / step), math.floor((b - o) / step)) * step
              for o, a, b in zip(origin, (x0, y0), (x1, y1), strict=True))  # fmt: skip
    grid = w.evaluate_grid(xs, ys, t, spacing=(step, step))
    pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
    exact = w.evaluate(pts, t, wake.GRID_FIELDS, exact=True)
    for name, planes in grid.items():
        assert planes.dtype == np.float32 and planes.shape[-2:] == (len(xs), len(ys))
        value = exact[name].T.reshape(planes.shape)
        peak = np.abs(value).max()
        rms, worst = (
            np.sqrt(np.mean((planes - value) ** 2)) / peak,
            np.abs(planes - value).max() / peak,
        )
        print(f"{name}: world table − exact RMS {rms:.1e}, max {worst:.1e} of the peak")
        assert 0 < worst < TABLE_BOUND and rms < TABLE_BOUND / 10
    (table,) = w._grid_tables.values()
    assert table  # built (within MAX_NODES), not the fallback
    part = w.evaluate_grid(xs[5:40], ys[3:30], t, spacing=(step, step))
    assert list(w._grid_tables.values()) == [table]
    for name, planes in part.items():
        np.testing.assert_allclose(planes, grid[name][..., 5:40, 3:30], rtol=0, atol=1e-6)


def test_a_grid_spacing_that_is_not_its_axes_is_refused():
    w, t = _straight(5.0, 0.0, 1.2, 8.0)
    xs, ys = np.linspace(0, 10, 11), np.linspace(0, 5, 6)
    with pytest.raises(ValueError, match=r"^xs is not a uniform axis of step 2 m"):
        w.evaluate_grid(xs, ys, t, spacing=(2.0, 1.0))
    with pytest.raises(ValueError, match=r"^spacing = \(1.0, 0.0\) must be two finite steps"):
        w.evaluate_grid(xs, ys, t, spacing=(1.0, 0.0))


def test_a_straight_run_is_steady_without_looking_at_its_emissions():
    # A history inside one run of uniform motion is steady from the run's velocity alone: the
    # same speed step and heading as the emissions' chord gives, and a `bounds` holding every
    # emission's reach (the emissions' own box) within the steady tolerance. A kink in the path
    # ends the run: frames whose history crosses it look at their emissions.
    w, t = _straight(6.0, 30.0, 1.3, 10.0)
    assert w._run_at(t)
    live, weights, pos, _ = w._emissions(t)
    speed, heading = w.steady(t)
    chord_speed, chord_heading = w._steady(live, weights, pos)
    assert abs(speed - chord_speed) <= w._speed_step
    np.testing.assert_allclose(heading, chord_heading, atol=1e-9)
    np.testing.assert_allclose(w._source(t), pos[0], rtol=0, atol=1e-9)
    reach = w._extent[live][:, None]
    own = np.concatenate([(pos - reach).min(axis=0), (pos + reach).max(axis=0)])
    box = np.array(w.bounds(t))
    assert np.all(box[:2] <= own[:2]) and np.all(box[2:] >= own[2:])
    np.testing.assert_allclose(box, own, rtol=0, atol=2 * w._steady_tol)
    times = np.arange(0.0, 40.0, 1 / 24)
    kinked = np.stack([5.0 * times, np.where(times > 20.0, 0.5 * (times - 20.0), 0.0)], axis=1)
    w = wake.KelvinWake(times, kinked, radius=1.3, history=10.0)
    assert not w._run_at(25.0) and w.steady(25.0) is None  # its history turns at 20 s
    assert w._run_at(35.0) and w.steady(35.0) is not None
