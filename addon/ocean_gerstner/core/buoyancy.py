"""Floating objects: a pose (heave, pitch, roll) from the sea under a hull, as a pure function of
time.

The hull is sampled at a few points of its footprint (local frame: x forward, y to port, metres).
At time t those points are placed in the world by the object's position and heading, the sea's
height above each is queried (`query`: the choppy surface's exact inverse, not the rest grid), and
a least-squares plane z = a + b·(x − x_c) + c·(y − y_c) through them gives the heave (a) and the
tilt (the plane's normal). Nothing is integrated from frame to frame, so a frame's pose never
depends on which frames were evaluated before.

The sea a hull samples is band-limited (`query.band_limited`): waves shorter than half the
footprint's longer side (`Hull.length` / CUT_PER_LENGTH) are left out. They cancel over the hull
(a footprint's mean of a wave of length L/2 along it is zero), yet on an FFT tile they are most of
the modes: an 8 m hull on a 256² tile of 200 m sums an eighth of them. Measured on a 10 m/s JONSWAP
sea (tests/core/test_buoyancy.py), the band-limited pose is no further from the least-squares
plane of the exact surface over the whole footprint than the exact surface's 5-point pose is
(the 5 points, not the cut, make that difference: 4–5 cm RMS in heave), and differs from that
5-point pose by ~1 cm RMS in heave, 0.1–0.2° in pitch and 0.5–0.6° in roll of a 2.4 m beam.

The optional response is a critically damped second-order low-pass of the plane, h(s) =
(s/τ²)·e^{−s/τ} (transfer 1/(1 + iωτ)²: no overshoot, amplitude 1/(1 + ω²τ²), lag ≈ 2τ for slow
waves), evaluated as a convolution over the window s ∈ [0, 8τ] behind t, sampled at cell midpoints
with each cell's exact weight ∫h (normalised to 1, so a still plane stays still). It is still a
function of t alone; with 24 samples it errs by < 1 % of the wave amplitude at any ωτ.

An animation plays frames one after another, and each frame's midpoints are new times. With a
`time_step` Δ the planes are fitted instead at the fixed times n·Δ and the plane between two of
them taken as linear (the product trapezoid rule: each node weighs ∫h against its hat function,
by Gauss–Legendre on every piece). Consecutive frames then share all their nodes but the newest:
playback fits one plane per Δ, not per frame. The linear plane filters a wave by
sinc²(ωΔ/2) ≈ 1 − (ωΔ)²/12: 0.9 % at ω = 4 rad/s for Δ = 1/12 s (two frames at 24 fps).
"""

import dataclasses
import functools
import math

import numpy as np

from . import checks, query

MAX_SIZE = 1e4  # metres: footprints and drafts beyond this are typos, not boats
MAX_RESPONSE_TIME = 60.0  # seconds
CUT_PER_LENGTH = 2.0  # the shortest wave a hull samples: its footprint's longer side / this
HEIGHT_TOLERANCE = 1e-4  # m of the rest-point solve: heights err by < slope × 0.1 mm
RESPONSE_WINDOW = 8.0  # response times covered by the convolution (h's tail beyond: 0.3 %)


def _check_number(name, value, low, high, low_open=False, unit="m"):
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    value = float(value) if ok else value
    if ok:
        ok = math.isfinite(value) and (low < value if low_open else low <= value) and value <= high
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(
            f"{name} = {value!r} is outside the allowed range {bracket}{low:g}, {high:g}] {unit}"
        )
    return value


@dataclasses.dataclass(frozen=True, eq=False)
class Hull:
    """Where a floating object meets the water: `points` (P, 2), P ≥ 3 sample points of its
    footprint in its local frame (x forward, y to port, metres, around the object's origin), not
    all on one line; `draft` (m): how far the object's origin sits below the fitted water plane
    (negative: above it)."""

    points: np.ndarray
    draft: float = 0.0
    # (3, P): heights at the points → the least-squares plane (a, gx, gy) in the local frame
    fit: np.ndarray = dataclasses.field(init=False, repr=False)

    def __post_init__(self):
        pts = np.asarray(self.points, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 3 or not np.all(np.isfinite(pts)):
            raise ValueError(
                f"points has shape {pts.shape}: it must be finite with shape (P, 2), P ≥ 3"
            )
        if np.abs(pts).max() > MAX_SIZE:
            raise ValueError(
                f"points reach {np.abs(pts).max():g} m: the allowed range is ±{MAX_SIZE:g} m"
            )
        spread = np.linalg.svd(pts - pts.mean(axis=0), compute_uv=False)
        if not spread[1] > 1e-9 * max(spread[0], 1e-300):
            raise ValueError(
                "points lie on one line (or one point): a footprint must span an area to tilt"
            )
        pts.flags.writeable = False
        object.__setattr__(self, "points", pts)
        fit = np.linalg.pinv(np.column_stack([np.ones(len(pts)), pts]))
        fit.flags.writeable = False
        object.__setattr__(self, "fit", fit)
        object.__setattr__(self, "draft", _check_number("draft", self.draft, -MAX_SIZE, MAX_SIZE))

    @property
    def length(self):
        """The longer side (m) of the points' bounding box in the local frame."""
        return float(np.ptp(self.points, axis=0).max())

    @classmethod
    def box(cls, length, width, draft=0.0, centre=(0.0, 0.0)):
        """The 4 corners and the centre of a `length` × `width` (m) footprint, length along x
        (forward), centred on `centre` (local x, y; e.g. the middle of the object's bounding
        box, which need not be its origin)."""
        half_l = _check_number("length", length, 0.0, MAX_SIZE, low_open=True) / 2
        half_w = _check_number("width", width, 0.0, MAX_SIZE, low_open=True) / 2
        c = np.asarray(centre, dtype=np.float64)
        if c.shape != (2,) or not np.all(np.isfinite(c)):
            raise ValueError(f"centre = {centre!r} must be two finite numbers (x, y) in metres")
        corners = [(half_l, half_w), (-half_l, half_w), (-half_l, -half_w), (half_l, -half_w)]
        return cls(np.array(corners + [(0.0, 0.0)]) + c, draft)


@dataclasses.dataclass(frozen=True, eq=False)
class Pose:
    """A floating object's pose at one time. `location` (3,): world position of its origin;
    `matrix` (3, 3): rotation whose columns are its forward, port and up axes in the world;
    `euler` (3,): the same rotation as Blender's XYZ Euler angles (R = Rz·Ry·Rx: roll about x,
    pitch about y, yaw about z; radians). `heave` is the fitted water level at the object's
    (x, y), `normal` (3,) the fitted plane's unit normal. `pitch` is the bow-up angle of the
    forward axis (= −euler[1]), `roll` the port-up angle (= euler[0])."""

    location: np.ndarray
    matrix: np.ndarray
    euler: np.ndarray
    heave: float
    normal: np.ndarray

    @property
    def pitch(self):
        return -float(self.euler[1])

    @property
    def roll(self):
        return float(self.euler[0])


_GAUSS = np.polynomial.legendre.leggauss(5)  # per lattice piece: h × hat exact to ~1e-9


def lattice_weights(t, response_time, step):
    """(nodes (K,) int, weights (K,)): the response convolution at time t with the plane taken
    linear between the lattice times n·step, Σ w_n·plane(n·step); weights sum to 1."""
    low, high = t - RESPONSE_WINDOW * response_time, t
    first, last = math.floor(low / step), math.ceil(high / step)
    nodes = np.arange(first, last + 1)
    edges = np.clip(nodes * step, low, high)  # piece i lies between nodes i and i + 1
    a, b = edges[:-1, None], edges[1:, None]
    x, w = _GAUSS
    u = 0.5 * (a + b) + 0.5 * (b - a) * x  # plane times inside each piece
    lag = (t - u) / response_time
    mass = 0.5 * (b - a) * w * lag * np.exp(-lag)  # ∫h over each Gauss point's share
    right = u / step - nodes[:-1, None]  # the right node's hat: 0 at the left node, 1 at it
    weights = np.zeros(len(nodes))
    weights[:-1] += (mass * (1.0 - right)).sum(axis=1)
    weights[1:] += (mass * right).sum(axis=1)
    return nodes, weights / weights.sum()


@functools.lru_cache(maxsize=16)  # the same for every frame of an object (read-only arrays)
def response_weights(response_time, samples):
    """(lags (S,), weights (S,)) of the response convolution: the plane at time t is
    Σ w_j·plane(t − lag_j). No response (τ = 0): the single lag 0 with weight 1."""
    if response_time == 0.0:
        lags, weights = np.zeros(1), np.ones(1)
    else:
        edges = np.linspace(0.0, RESPONSE_WINDOW, samples + 1)
        cdf = 1.0 - (1.0 + edges) * np.exp(-edges)  # ∫₀ˢ u·e^{−u} du, s in units of τ
        lags, weights = 0.5 * (edges[:-1] + edges[1:]) * response_time, np.diff(cdf)
        weights = weights / weights.sum()
    lags.flags.writeable = weights.flags.writeable = False
    return lags, weights


def float_pose(
    model,
    hull,
    t,
    position,
    heading=0.0,
    lock_heading=True,
    response_time=0.0,
    response_samples=24,
    time_step=None,
    plane_cache=None,
):
    """The pose of `hull` floating on `model` (a query.Surface or a model with an adapter:
    WaveSet, FFTOcean) at time t (s), with its origin over world `position` (x, y) (m) and its
    forward axis along `heading` (rad from +x, counter-clockwise). The object tilts with the
    least-squares plane through the sea heights at its hull points and sits `hull.draft` below
    it. `lock_heading` keeps the forward axis's compass direction exactly `heading` (euler[2]
    == heading); otherwise the yawed object is tilted by the shortest rotation onto the plane
    (a free body's small-tilt motion; its yaw then drifts slightly with the tilt).
    `response_time` τ (s, 0 = none) low-passes the plane as the module says, over
    `response_samples` past times (each costs one query of the hull points). For a moving
    object, pass `position` and `heading` as functions of time (its animation): the past planes
    are then fitted where and as the object was.

    `time_step` (s), with a response: the planes are fitted at the times n·time_step and the
    convolution runs over them as the module says (`response_samples` then unused);
    `plane_cache` (a dict the caller keeps for one object, path, hull and sea, emptied when any
    changes) memoises the plane at n·time_step by n. Frames of an animation share their planes
    that way (playback fits one per time_step), and a plane is still a function of n alone.

    The heights come from the sea without its waves shorter than hull.length / CUT_PER_LENGTH
    (the module says why)."""
    if not isinstance(hull, Hull):
        raise ValueError(f"hull = {hull!r} must be a Hull (e.g. Hull.box(length, width))")
    surface = query.band_limited(model, 2.0 * math.pi * CUT_PER_LENGTH / hull.length)
    t = checks.time(t)
    tau = _check_number("response_time", response_time, 0.0, MAX_RESPONSE_TIME, unit="s")
    if not (isinstance(response_samples, (int, np.integer)) and 2 <= response_samples <= 256):
        raise ValueError(f"response_samples = {response_samples!r} must be an integer in [2, 256]")
    if time_step is not None:
        time_step = _check_number("time_step", time_step, 0.0, MAX_RESPONSE_TIME, True, "s")
    if time_step is None or tau == 0.0:
        lags, weights = response_weights(tau, response_samples)
        whens = t - lags
        keys = whens.tolist()
    else:
        nodes, weights = lattice_weights(t, tau, time_step)
        keys, whens = nodes.tolist(), nodes * time_step
    planes = []
    for key, when in zip(keys, whens.tolist(), strict=True):
        plane = None if plane_cache is None else plane_cache.get(key)
        if plane is None:
            xy, yaw = _where(position, heading, when)
            c, s = math.cos(yaw), math.sin(yaw)
            turn = np.array([[c, s], [-s, c]])
            offsets = hull.points @ turn  # local → world directions
            # Least-squares plane z = a + g·offset around the origin, from the P heights: fitted
            # in the hull's frame (the fit is the hull's, rotations leave least squares alone),
            # its local gradient turned to the world's.
            a, *local = hull.fit @ query.heights(surface, xy + offsets, when, HEIGHT_TOLERANCE)
            plane = np.array([a, *(turn.T @ local)])
            if plane_cache is not None:
                plane_cache[key] = plane
        planes.append(plane)
    a, gx, gy = weights @ np.array(planes)
    xy, heading = _where(position, heading, t)
    c, s = math.cos(heading), math.sin(heading)

    normal = np.array([-gx, -gy, 1.0]) / math.sqrt(1.0 + gx * gx + gy * gy)
    if lock_heading:
        forward = np.array([c, s, gx * c + gy * s])
        forward /= np.linalg.norm(forward)
        (nx, ny, nz), (fx, fy, fz) = normal, forward  # normal × forward (np.cross: ~20 µs)
        port = [ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx]
        matrix = np.column_stack([forward, port, normal])
    else:
        matrix = _shortest_tilt(normal) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    euler = _euler_xyz(matrix, heading)
    if lock_heading:
        euler[2] = heading  # exactly the given angle, with the caller's winding
    return Pose(
        location=np.array([xy[0], xy[1], a - hull.draft]),
        matrix=matrix,
        euler=euler,
        heave=float(a),
        normal=normal,
    )


def _where(position, heading, t):
    """The object's (x, y) and heading at time t: the values given, or their functions of t."""
    xy = np.asarray(position(t) if callable(position) else position, dtype=np.float64)
    if xy.shape != (2,) or not np.all(np.isfinite(xy)):
        raise ValueError(f"position = {xy!r} must be two finite numbers (x, y) in metres")
    yaw = heading(t) if callable(heading) else heading
    return xy, _check_number("heading", yaw, -1e6, 1e6, unit="rad")


def _shortest_tilt(normal):
    """The rotation taking +z to `normal` (n_z > 0) about the horizontal axis z × n."""
    v = np.array([-normal[1], normal[0], 0.0])
    vx = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + normal[2])


def _euler_xyz(matrix, heading):
    """Blender XYZ Euler angles (R = Rz(γ)·Ry(β)·Rx(α)) of a rotation that is never vertical
    (|β| < 90°: the object floats upright), yaw unwrapped to lie within π of `heading`."""
    beta = -math.asin(max(-1.0, min(1.0, matrix[2, 0])))
    alpha = math.atan2(matrix[2, 1], matrix[2, 2])
    gamma = math.atan2(matrix[1, 0], matrix[0, 0])
    gamma = heading + math.remainder(gamma - heading, 2.0 * math.pi)
    return np.array([alpha, beta, gamma])
