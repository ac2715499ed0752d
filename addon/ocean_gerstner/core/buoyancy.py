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
`time_step` Δ the planes are fitted instead at the fixed times n·Δ and the plane between them
taken as the Catmull-Rom cubic through them (each node weighs ∫h against its cardinal cubic, by
Gauss–Legendre on every piece). Consecutive frames then share all their nodes but the newest,
and the planes are fitted NODE_BLOCK nodes at a time in one solve (`query.heights_at`): playback
solves once per NODE_BLOCK·Δ. The cubic errs on a wave by about (ωΔ)³/60 of its amplitude
(linear interpolation: (ωΔ)²/8): 0.3 % at ω = 4 rad/s for Δ = 1/6 s (four frames at 24 fps).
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
NODE_BLOCK = 8  # lattice planes fitted per solve (a frame of playback needs a new one per step)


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
    as the Catmull-Rom cubic through the lattice times n·step, Σ w_n·plane(n·step); weights sum
    to 1 (the cubic reproduces a constant). The piece between nodes i and i + 1 draws on nodes
    i − 1 .. i + 2, so the nodes run one past the window at each end."""
    return _lattice_weights(np.array([float(t)]), response_time, step)[0]


def _lattice_weights(times, response_time, step):
    """lattice_weights at each of `times` (F,), computed together: a list of (nodes, weights),
    each time's the same as asked alone (its own nodes, normalised over them alone)."""
    low, high = times - RESPONSE_WINDOW * response_time, times
    first, last = np.floor(low / step).astype(np.int64), np.ceil(high / step).astype(np.int64)
    count = int((last - first).max())
    starts = first[:, None] + np.arange(count)  # (F, pieces): piece i between nodes i, i + 1
    a = np.clip(starts * step, low[:, None], high[:, None])[..., None]
    b = np.clip((starts + 1) * step, low[:, None], high[:, None])[..., None]
    x, w = _GAUSS
    u = 0.5 * (a + b) + 0.5 * (b - a) * x  # plane times inside each piece (F, pieces, 5)
    lag = (times[:, None, None] - u) / response_time
    mass = 0.5 * (b - a) * w * lag * np.exp(-lag)  # ∫h over each Gauss point's share
    f = u / step - starts[..., None]  # the fraction of the piece: 0 at node i, 1 at node i + 1
    f2, f3 = f * f, f * f * f
    taps = np.stack([-f3 + 2 * f2 - f, 3 * f3 - 5 * f2 + 2, -3 * f3 + 4 * f2 + f, f3 - f2])
    per_tap = 0.5 * (mass[None] * taps).sum(axis=-1)  # (4, F, pieces): nodes i − 1 + j
    origin = int(first.min()) - 1
    weights = np.zeros((len(times), int(first.max()) + count + 2 - origin))  # padded pieces too
    rows = np.arange(len(times))[:, None]
    for j in range(4):  # in piece order per tap: the same sums as for the time alone
        np.add.at(weights, (rows, starts - 1 + j - origin), per_tap[j])
    out = []
    for row, lo, hi in zip(weights, (first - 1).tolist(), (last + 2).tolist(), strict=True):
        w = row[lo - origin : hi - origin]
        out.append((np.arange(lo, hi), w / w.sum()))
    return out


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


def float_pose(model, hull, t, position, heading=0.0, **options):
    """The pose of `hull` floating on `model` at time t (s): `float_poses` of the one time."""
    return float_poses(model, hull, [t], position, heading, **options)[0]


def float_poses(
    model,
    hull,
    times,
    position,
    heading=0.0,
    lock_heading=True,
    response_time=0.0,
    response_samples=24,
    time_step=None,
    plane_cache=None,
):
    """The poses (a list of Pose) of `hull` floating on `model` (a query.Surface or a model
    with an adapter: WaveSet, FFTOcean) at each of `times` (s), with its origin over world
    `position` (x, y) (m) and its forward axis along `heading` (rad from +x,
    counter-clockwise). The object tilts with the least-squares plane through the sea heights
    at its hull points and sits `hull.draft` below it. `lock_heading` keeps the forward axis's
    compass direction exactly `heading` (euler[2] == heading); otherwise the yawed object is
    tilted by the shortest rotation onto the plane (a free body's small-tilt motion; its yaw
    then drifts slightly with the tilt). `response_time` τ (s, 0 = none) low-passes the plane
    as the module says, over `response_samples` past times (each costs one query of the hull
    points). For a moving object, pass `position` and `heading` as functions of time (its
    animation): the past planes are then fitted where and as the object was.

    `time_step` (s), with a response: the planes are fitted at the times n·time_step and the
    convolution runs over them as the module says (`response_samples` then unused);
    `plane_cache` (a dict the caller keeps for one object, path, hull and sea, emptied when any
    changes) memoises the plane at n·time_step by n. Frames of an animation share their planes
    that way, and a plane is a function of n alone (fitted with its aligned NODE_BLOCK).

    The heights come from the sea without its waves shorter than hull.length / CUT_PER_LENGTH
    (the module says why). A pose depends on its own time alone, not on the others asked with
    it: the times are solved together only to share the work."""
    if not isinstance(hull, Hull):
        raise ValueError(f"hull = {hull!r} must be a Hull (e.g. Hull.box(length, width))")
    surface = query.band_limited(model, 2.0 * math.pi * CUT_PER_LENGTH / hull.length)
    ts = np.array([checks.time(t) for t in np.atleast_1d(np.asarray(times, dtype=object))])
    tau = _check_number("response_time", response_time, 0.0, MAX_RESPONSE_TIME, unit="s")
    if not (isinstance(response_samples, (int, np.integer)) and 2 <= response_samples <= 256):
        raise ValueError(f"response_samples = {response_samples!r} must be an integer in [2, 256]")
    if time_step is not None:
        time_step = _check_number("time_step", time_step, 0.0, MAX_RESPONSE_TIME, True, "s")
    if time_step is None or tau == 0.0:
        lags, weights = response_weights(tau, response_samples)
        fitted = [weights @ _planes(surface, hull, t - lags, position, heading) for t in ts]
    else:
        cache = {} if plane_cache is None else plane_cache
        fitted = [
            weights @ _lattice_planes(surface, hull, nodes, time_step, position, heading, cache)
            for nodes, weights in _lattice_weights(ts, tau, time_step)
        ]
    return [
        _pose(plane, *_where(position, heading, t), lock_heading, hull.draft)
        for plane, t in zip(fitted, ts.tolist(), strict=True)
    ]


def _pose(plane, xy, heading, lock_heading, draft):
    """The Pose over `xy` with `heading` on the fitted plane (a, gx, gy)."""
    a, gx, gy = (float(v) for v in plane)
    c, s = math.cos(heading), math.sin(heading)
    normal = np.array([-gx, -gy, 1.0]) / math.sqrt(1.0 + gx * gx + gy * gy)
    if lock_heading:
        forward = np.array([c, s, gx * c + gy * s])
        forward /= math.sqrt(forward @ forward)
        (nx, ny, nz), (fx, fy, fz) = normal, forward  # normal × forward (np.cross: ~20 µs)
        port = [ny * fz - nz * fy, nz * fx - nx * fz, nx * fy - ny * fx]
        matrix = np.column_stack([forward, port, normal])
    else:
        matrix = _shortest_tilt(normal) @ np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    euler = _euler_xyz(matrix, heading)
    if lock_heading:
        euler[2] = heading  # exactly the given angle, with the caller's winding
    return Pose(
        location=np.array([xy[0], xy[1], a - draft]),
        matrix=matrix,
        euler=euler,
        heave=a,
        normal=normal,
    )


def _lattice_planes(surface, hull, nodes, step, position, heading, cache):
    """(K, 3) planes at the lattice times nodes·step, from `cache` (a dict by node) or fitted
    with the rest of their aligned NODE_BLOCK (nodes b·NODE_BLOCK .. (b + 1)·NODE_BLOCK − 1, in
    one solve): a node's plane is then the same whichever frame asked for it first."""
    for block in sorted({n // NODE_BLOCK for n in nodes.tolist() if n not in cache}):
        fit = np.arange(block * NODE_BLOCK, (block + 1) * NODE_BLOCK)
        planes = _planes(surface, hull, fit * step, position, heading)
        for n, plane in zip(fit.tolist(), planes, strict=True):
            cache[n] = plane
    return np.array([cache[n] for n in nodes.tolist()])


def _planes(surface, hull, whens, position, heading):
    """(K, 3) least-squares planes (a, gx, gy), z = a + g·offset around the object's origin,
    through the heights at the hull's points where and as the object is at each time of
    `whens` (K,): fitted in the hull's frame (the fit is the hull's, rotations leave least
    squares alone), the gradient turned to the world's. One solve for all K times."""
    where = [_where(position, heading, when) for when in whens.tolist()]
    xy = np.array([w[0] for w in where])
    yaw = np.array([w[1] for w in where])
    c, s = np.cos(yaw)[:, None], np.sin(yaw)[:, None]
    px, py = hull.points[:, 0], hull.points[:, 1]
    points = np.stack([xy[:, :1] + px * c - py * s, xy[:, 1:] + px * s + py * c], axis=-1)
    a, lx, ly = hull.fit @ query.heights_at(surface, points, whens, HEIGHT_TOLERANCE).T
    c, s = c[:, 0], s[:, 0]
    return np.stack([a, c * lx - s * ly, s * lx + c * ly], axis=1)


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
