"""Floating objects: heave and tilt follow the analytic trochoid, the response is the critically
damped filter it claims to be, and a frame's pose depends on its time alone."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, buoyancy, dispersion, query

AMPLITUDE, LENGTH, DIRECTION = 0.5, 20.0, 0.3
K = 2 * math.pi / LENGTH
OMEGA = math.sqrt(dispersion.GRAVITY * K)
KHAT = np.array([math.cos(DIRECTION), math.sin(DIRECTION)])


def _one_wave(qka=0.5, phase=0.7):
    return WaveSet([AMPLITUDE], [K * KHAT], [OMEGA], [phase], [qka / (K * AMPLITUDE)])


def _trochoid(p, t, qka=0.5, phase=0.7):
    """Height and world gradient of the one-wave sea over world point p, from the trochoid
    u = u0 − QA·sin θ0, z = A·cos θ0 (θ0 = k·u0 − ωt + φ) solved for u0 by bisection."""
    qa = qka / K
    u = float(KHAT @ p)
    lo, hi = u - qa - 1e-9, u + qa + 1e-9
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        if mid - qa * math.sin(K * mid - OMEGA * t + phase) < u:
            lo = mid
        else:
            hi = mid
    theta = K * 0.5 * (lo + hi) - OMEGA * t + phase
    slope = -AMPLITUDE * K * math.sin(theta) / (1 - qka * math.cos(theta))
    return AMPLITUDE * math.cos(theta), slope * KHAT


def test_small_float_follows_the_analytic_surface():
    waves = _one_wave()
    hull = buoyancy.Hull.box(0.3, 0.15)
    heading = 1.1
    forward = np.array([math.cos(heading), math.sin(heading)])
    heave_err = pitch_err = tilt_err = 0.0
    for position in ([0.0, 0.0], [7.3, -2.1], [-40.0, 13.0]):
        for t in np.linspace(0.0, 2 * math.pi / OMEGA, 25):
            pose = buoyancy.float_pose(waves, hull, t, position, heading)
            z, grad = _trochoid(np.array(position), t)
            normal = np.append(-grad, 1.0) / math.hypot(1.0, *grad)
            heave_err = max(heave_err, abs(pose.location[2] - z))
            pitch_err = max(pitch_err, abs(pose.pitch - math.atan(grad @ forward)))
            tilt_err = max(tilt_err, math.acos(min(1.0, pose.matrix[:, 2] @ normal)))
            assert pose.euler[2] == heading
    print(
        f"one wave (A = {AMPLITUDE} m, ka·Q = 0.5): heave error {heave_err / AMPLITUDE:.2%} of A, "
        f"pitch error {math.degrees(pitch_err):.3f}°, tilt error {math.degrees(tilt_err):.3f}°"
    )
    assert heave_err <= 0.01 * AMPLITUDE
    assert math.degrees(pitch_err) <= 1.0
    assert math.degrees(tilt_err) <= 1.0


def _plane(surface, points, t, turn):
    """(heave, pitch, roll) of the least-squares plane through the exact heights at world
    `points` (P, 2) around their mean, for a hull whose forward and port axes are turn's rows."""
    design = np.column_stack([np.ones(len(points)), points - points.mean(axis=0)])
    a, gx, gy = np.linalg.lstsq(design, query.heights(surface, points, t), rcond=None)[0]
    forward, port = turn @ [gx, gy]
    return np.array([a, math.atan(forward), math.atan(port)])


@pytest.mark.parametrize("choppiness", [1.0, 1.5])
def test_the_band_limited_sea_floats_a_hull_like_its_footprint_averages_the_exact_one(
    choppiness,
):
    """An 8 × 2.4 m hull on a 10 m/s JONSWAP sea (Hs ≈ 1.6 m), posed from the sea without its
    waves under 4 m, against the least-squares plane of the exact surface over its whole
    footprint (a 25 × 9 grid): RMS over random places, headings and times no larger than that
    of the exact surface's own 5-point plane (+ 3 %: the 5 points, not the cut, make the
    difference), and within 6 cm in heave, 0.7° in pitch and 1.6° in roll; the cut itself moves
    the 5-point pose by < 2 cm, 0.3° and 0.8° RMS."""
    ocean = FFTOcean(OceanParams(
        spectrum="jonswap", wind_speed=10.0, fetch=1e5, choppiness=choppiness, resolution=128,
        tile_size=100.0, seed=4,
    ))  # fmt: skip
    exact = query.as_surface(ocean)
    hull = buoyancy.Hull.box(8.0, 2.4)
    assert 2 * math.pi / np.hypot(*ocean.modes[0:2]).max() < 2.0  # waves to 1.6 m are cut
    u, v = np.meshgrid(np.linspace(-4, 4, 25), np.linspace(-1.2, 1.2, 9), indexing="ij")
    footprint = np.column_stack([u.ravel(), v.ravel()])
    rng = np.random.default_rng(5)
    band, five = [], []  # (heave, pitch, roll) − the footprint's plane
    for _ in range(60):
        xy, yaw, t = rng.uniform(0, 100, 2), rng.uniform(0, 2 * math.pi), rng.uniform(0, 60)
        turn = np.array([[math.cos(yaw), math.sin(yaw)], [-math.sin(yaw), math.cos(yaw)]])
        reference = _plane(exact, xy + footprint @ turn, t, turn)
        pose = buoyancy.float_pose(ocean, hull, t, xy, yaw)
        band.append([pose.heave, pose.pitch, pose.roll] - reference)
        five.append(_plane(exact, xy + hull.points @ turn, t, turn) - reference)
    rms = {
        "band-limited pose − footprint": band,
        "exact 5 points − footprint": five,
        "band-limited pose − exact 5 points": np.subtract(band, five),
    }
    rms = {name: np.sqrt(np.mean(np.square(e), axis=0)) for name, e in rms.items()}
    for name, (heave, pitch, roll) in rms.items():
        print(
            f"choppiness {choppiness}, {name}: RMS heave {heave * 100:.2f} cm, "
            f"pitch {math.degrees(pitch):.3f}°, roll {math.degrees(roll):.3f}°"
        )
    band, five, cut = rms.values()
    assert np.all(band <= 1.03 * five)
    assert band[0] < 0.06 and np.all(np.degrees(band[1:]) < [0.7, 1.6])
    assert cut[0] < 0.02 and np.all(np.degrees(cut[1:]) < [0.3, 0.8])


def test_an_off_centre_footprint_still_floats_the_origin():
    # A 20 km swell is a plane over this 6 m hull: the fitted plane, read at the object's origin
    # 5 m behind the footprint's centre, is the sea's height and slope there.
    k = 2 * math.pi / 20000.0
    swell = WaveSet([1.0], [[k, 0.0]], [math.sqrt(dispersion.GRAVITY * k)], [0.3], [0.0])
    hull = buoyancy.Hull.box(6.0, 2.0, centre=(5.0, 0.0))
    for t in (0.0, 7.0, 19.0):
        pose = buoyancy.float_pose(swell, hull, t, [40.0, 3.0], heading=0.0)
        theta = k * 40.0 - swell.omega[0] * t + 0.3
        assert pose.heave == pytest.approx(math.cos(theta), abs=1e-4)
        assert pose.pitch == pytest.approx(math.atan(-k * math.sin(theta)), abs=1e-6)


@pytest.mark.parametrize("omega_tau", [0.5, 1.0, 2.0])
def test_response_is_a_critically_damped_low_pass(omega_tau):
    # Linear wave (Q = 0): the heave with the response on must be the heave without it passed
    # through H(ω) = 1/(1 + iωτ)², amplitude 1/(1 + ω²τ²), lag 2·atan(ωτ).
    waves = _one_wave(qka=0.0)
    hull = buoyancy.Hull.box(0.3, 0.15)
    tau = omega_tau / OMEGA
    times = np.linspace(100.0, 100.0 + 2 * 2 * math.pi / OMEGA, 40, endpoint=False)
    basis = np.column_stack([np.cos(OMEGA * times), np.sin(OMEGA * times)])

    def phasor(response_time):
        z = [
            buoyancy.float_pose(waves, hull, t, [3.0, 1.0], response_time=response_time).heave
            for t in times
        ]
        c, s = np.linalg.lstsq(basis, np.array(z), rcond=None)[0]
        return complex(c, s)  # z = Re(phasor·e^{−iωt})

    # With z = Re(P·e^{−iωt}) a delay s multiplies P by e^{iωs}: ∫h(s)e^{iωs}ds = 1/(1 − iωτ)².
    ratio = phasor(tau) / phasor(0.0)
    expected = 1.0 / (1.0 - 1j * omega_tau) ** 2
    print(
        f"ωτ = {omega_tau}: gain {abs(ratio):.4f} (expected {abs(expected):.4f}), lag "
        f"{math.degrees(np.angle(ratio)):.2f}° (expected {math.degrees(np.angle(expected)):.2f}°)"
    )
    assert abs(ratio - expected) < 0.01


@pytest.mark.parametrize("omega_tau", [0.5, 1.0, 2.0])
def test_the_lattice_response_is_the_same_low_pass_within_its_interpolation(omega_tau):
    # With a time_step Δ the planes sit on the lattice n·Δ, a Catmull-Rom cubic between nodes:
    # the filter is still 1/(1 + iωτ)², up to the cubic's error on a wave, (ωΔ)³/60 of it
    # (0.2 % at ωΔ = 0.5; linear interpolation would err by 3 %).
    waves = _one_wave(qka=0.0)
    hull = buoyancy.Hull.box(0.3, 0.15)
    tau = omega_tau / OMEGA
    step = 0.5 / OMEGA
    times = np.linspace(100.0, 100.0 + 2 * 2 * math.pi / OMEGA, 40, endpoint=False)
    basis = np.column_stack([np.cos(OMEGA * times), np.sin(OMEGA * times)])

    def phasor(**response):
        z = [buoyancy.float_pose(waves, hull, t, [3.0, 1.0], **response).heave for t in times]
        c, s = np.linalg.lstsq(basis, np.array(z), rcond=None)[0]
        return complex(c, s)

    ratio = phasor(response_time=tau, time_step=step, plane_cache={}) / phasor()
    expected = 1.0 / (1.0 - 1j * omega_tau) ** 2
    assert abs(ratio - expected) < 0.01 + (OMEGA * step) ** 3 / 60 * abs(expected)
    nodes, weights = buoyancy.lattice_weights(7.3, tau, step)
    assert np.array_equal(nodes, np.arange(nodes[0], nodes[-1] + 1))
    # The cubic of the window's last piece reaches one node past it at each end.
    assert nodes[-2] * step >= 7.3 > nodes[-3] * step
    assert nodes[1] * step <= 7.3 - buoyancy.RESPONSE_WINDOW * tau < nodes[2] * step
    assert weights.sum() == pytest.approx(1.0)


def test_a_moving_float_responds_at_the_encounter_frequency():
    # Sailing at V along a linear wave's direction, a float meets crests at ω_e = ω − k·V; its
    # response filters that frequency, 1/(1 − iω_eτ)² (phasor convention as above).
    waves = _one_wave(qka=0.0)
    hull = buoyancy.Hull.box(0.3, 0.15)
    speed = 3.0
    omega_e = OMEGA - K * speed
    tau = 1.0 / omega_e

    def track(t):
        return speed * t * KHAT

    times = np.linspace(50.0, 50.0 + 2 * 2 * math.pi / omega_e, 40, endpoint=False)
    basis = np.column_stack([np.cos(omega_e * times), np.sin(omega_e * times)])

    def phasor(response_time):
        z = [
            buoyancy.float_pose(waves, hull, t, track, DIRECTION, response_time=response_time).heave
            for t in times
        ]
        c, s = np.linalg.lstsq(basis, np.array(z), rcond=None)[0]
        return complex(c, s)

    ratio = phasor(tau) / phasor(0.0)
    expected = 1.0 / (1.0 - 1j * omega_e * tau) ** 2
    print(f"moving float: gain {abs(ratio):.4f} at the encounter frequency (expected 0.5)")
    assert abs(ratio - expected) < 0.01


def test_a_frame_does_not_depend_on_the_frames_before():
    p = OceanParams(wind_speed=8.0, resolution=64, tile_size=100.0, choppiness=1.2, seed=3)
    hull = buoyancy.Hull.box(4.0, 1.5, draft=0.3)
    frame = 37 / 24

    def pose(ocean, t):
        return buoyancy.float_pose(
            ocean, hull, t, [12.0, -5.0], 0.4, response_time=0.8, response_samples=6
        )

    alone = pose(FFTOcean(p), frame)
    played = FFTOcean(p)
    for f in range(0, 48, 9):
        pose(played, f / 24)
    after = pose(played, frame)
    for name in ("location", "matrix", "euler"):
        np.testing.assert_array_equal(getattr(after, name), getattr(alone, name))


def test_pose_is_a_rotation_and_an_unlocked_heading_drifts_only_with_the_tilt():
    waves = WaveSet.from_spectrum(OceanParams(wind_speed=9.0, seed=2), count=16, steepness=0.6)
    hull = buoyancy.Hull.box(5.0, 2.0)
    for lock in (True, False):
        pose = buoyancy.float_pose(waves, hull, 4.0, [1.0, 2.0], 2.0, lock_heading=lock)
        m = pose.matrix
        np.testing.assert_allclose(m.T @ m, np.eye(3), atol=1e-12)
        assert np.linalg.det(m) == pytest.approx(1.0)
        np.testing.assert_allclose(m[:, 2], pose.normal, atol=1e-12)
        tilt = math.acos(pose.normal[2])
        # Blender's XYZ Euler angles rebuild the matrix.
        (ca, cb, cg), (sa, sb, sg) = np.cos(pose.euler), np.sin(pose.euler)
        rz = np.array([[cg, -sg, 0], [sg, cg, 0], [0, 0, 1]])
        ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
        rx = np.array([[1, 0, 0], [0, ca, -sa], [0, sa, ca]])
        np.testing.assert_allclose(rz @ ry @ rx, m, atol=1e-12)
        if lock:
            assert pose.euler[2] == 2.0
        else:  # the shortest tilt moves the heading by at most ~tilt²
            assert 0 < abs(pose.euler[2] - 2.0) < tilt**2


def test_calm_sea_floats_level_at_the_draft():
    pose = buoyancy.float_pose(
        FFTOcean(OceanParams(wind_speed=0.0, resolution=16)),
        buoyancy.Hull.box(3.0, 1.0, draft=0.25),
        12.0,
        [5.0, 5.0],
        heading=-0.5,
        response_time=1.0,
    )
    np.testing.assert_allclose(pose.location, [5.0, 5.0, -0.25], atol=1e-15)
    np.testing.assert_allclose(pose.euler, [0.0, 0.0, -0.5], atol=1e-15)


@pytest.mark.parametrize(
    ("make", "name"),
    [
        (lambda: buoyancy.Hull.box(0.0, 1.0), "length"),
        (lambda: buoyancy.Hull.box(2.0, 0.0), "width"),
        (lambda: buoyancy.Hull.box(2.0, -1.0), "width"),
        (lambda: buoyancy.Hull.box(math.nan, 1.0), "length"),
        (lambda: buoyancy.Hull(np.zeros((5, 2))), "points"),
        (lambda: buoyancy.Hull([[0, 0], [1, 1], [2, 2]]), "points"),
        (lambda: buoyancy.Hull([[0, 0], [1, 0]]), "points"),
        (lambda: buoyancy.Hull.box(1.0, 1.0, draft=math.inf), "draft"),
        (lambda: buoyancy.Hull.box(1.0, 1.0, centre=(0.0, math.nan)), "centre"),
    ],
)
def test_degenerate_hulls_are_refused(make, name):
    with pytest.raises(ValueError, match=f"^{name} "):
        make()


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"position": [1.0]}, "position"),
        ({"position": [1.0, math.nan]}, "position"),
        ({"heading": math.inf}, "heading"),
        ({"response_time": -1.0}, "response_time"),
        ({"response_samples": 1}, "response_samples"),
        ({"hull": "box"}, "hull"),
        ({"t": math.inf}, "t"),
    ],
)
def test_bad_arguments_are_refused(kwargs, name):
    args = {
        "model": _one_wave(),
        "hull": buoyancy.Hull.box(1.0, 1.0),
        "t": 0.0,
        "position": [0.0, 0.0],
        **kwargs,
    }
    with pytest.raises(ValueError, match=f"^{name} "):
        buoyancy.float_pose(**args)


def test_a_plane_cache_changes_speed_only_and_the_time_step_little():
    """Past planes memoised on a half-frame lattice: a frame's pose is the same computed fresh
    or after other frames filled the cache, and within a small fraction of the unrounded pose."""
    waves = WaveSet.from_spectrum(OceanParams(wind_speed=8.0, seed=3), 12, 0.5)
    hull = buoyancy.Hull.box(6.0, 2.5, draft=0.2)

    def pose(t, cache):
        return buoyancy.float_pose(
            waves, hull, t, lambda s: (3.0 * s, 1.0), 0.2, response_time=0.5,
            time_step=1 / 48, plane_cache=cache,
        )  # fmt: skip

    cache = {}
    for frame in range(20, 40):
        pose(frame / 24, cache)
    warm, fresh = pose(40 / 24, cache), pose(40 / 24, {})
    np.testing.assert_array_equal(warm.location, fresh.location)
    np.testing.assert_array_equal(warm.matrix, fresh.matrix)
    exact = buoyancy.float_pose(
        waves, hull, 40 / 24, lambda s: (3.0 * s, 1.0), 0.2, response_time=0.5
    )
    assert abs(warm.heave - exact.heave) < 0.02 * np.abs(waves.amplitude).sum()
