"""Kelvin wakes: the linear waves of a pressure patch moving along a path, and its foam trail.

Model (Cauchy–Poisson, as in Lamb's Hydrodynamics §255–256 and Wehausen & Laitone 1960, §21):
a surface pressure p(x, t) raises linear waves with, per Fourier mode,
∂²η̂/∂t² + ω²η̂ = −(ω²/ρg)·p̂, ω² = g·k·tanh(k·h). The object is a Gaussian patch
p = ρ·g·d·e^{−|x − s(τ)|²/b²} (`draft` d: the static depression it would press in, `radius` b)
centred on its path s(τ); the response is the superposition over emission times τ ≤ t of the
impulse response of the patch emitted at s(τ), a ring that spreads dispersively:

    η(x, t) = ∫ G(|x − s(τ)|, t − τ) dτ,
    G(r, a) = −(d·b²/2)·∫₀^∞ k·ω·e^{−k²b²/4}·sin(ω·a)·J0(k·r) dk.

Integrating G over a gives −d·e^{−r²/b²}: a patch held still presses in its static depression.
Summed along a steady straight track, the stationary-phase points of this integral form Kelvin's
pattern (Kelvin 1887; Lamb §256): transverse and divergent waves inside arcsin(1/3) = 19.47° in
deep water, transverse wavelength 2π·U²/g. In water of depth h the same integral with the finite-
depth ω gives Havelock's (1908) wedge: it widens towards 90° as the depth Froude number
Fr_h = U/sqrt(g·h) nears 1 and is arcsin(1/Fr_h) beyond, with no transverse waves. The bow wave is
the patch's near field: at speed its depression is pushed aft and deepened, the water rises ahead
of it and at its shoulders, where the first divergent crests start. Linear theory: no breaking, no
hull shape beyond one round patch (a long hull would be a row of them).

Numerics. The integral over emission times is a sum over fixed ages a_j (emission times t − a_j
slide with t, so a frame is a smooth function of the path and t alone): the trapezoid rule at a
step that aliases no wave the patch makes, 2π/Δa > ω + k·U up to k = 7/b (about one emission per
radius of travel), graded finer towards a = 0 where a new ring changes fastest. G is tabulated
once per wake at those ages on an r grid (the k-integral by the midpoint rule up to k = 7/b,
where the patch's spectrum has fallen to 1e-5 of its peak; J0, J1 from `bessel`), and a frame
interpolates it linearly in r. The object fades in and out over one period of waves of its own
size at the path's ends. Each ring is faded out beyond 1.25 times the group velocity of waves
twice as long as the top speed's transverse wave (the forerunners of starts and stops, not part
of any steady wake), and emissions older than `history` fade over its last fifth, so the cost
scales with the path within that window and the region its rings reach, not with the sea. A
frame's cost is one (emission, point) pair per point in an emission's reach, summed in float32
in blocks of consecutive emissions.

Steady frames. When every emission of a frame lies on a straight track at one speed (within
_STEADY_TOL of the shortest wave that matters, `wake_steady.shortest_wave`) and none is faded by
the path's ends, the wake and its foam are a fixed pattern in the source's frame: tabulated once
per speed by the same sums (`wake_steady.BoatFrameTable`), a frame gathers them bilinearly at
the points, at a cost of the points alone; on a uniform grid (a mesh's) `evaluate_grid` slices
them from a world-axes resampling instead (`wake_steady.GridTable`). That pattern's envelope
decays away from the track (outside Kelvin's wedge, beyond the bow wave) before the rings'
reach: `visible_bounds` leaves out the box where the table holds only values under the FLOOR_*
constants. Any other frame (turns, speed changes, the start-up within the history) sums the
emissions; `evaluate(..., exact=True)` always does. Whether a frame is steady needs no look at
its emissions when its whole history lies in one straight run of the path (samples within an
eighth of the tolerance of a uniform line, found once per path): its chord, a few scalars.

Foam: each emission leaves a Gaussian streak, width b + `foam_spread`·age, fading as
e^{−age/foam_decay}, normalised by the distance the source travelled so a steady track is a
smooth trail of peak 1 at the bow: foam = min(1, Σ ℓ_j/(√π w_j)·e^{−a_j/τ_f}·e^{−r_j²/w_j²}).
"""

import bisect
import math
from collections import OrderedDict

import numpy as np

from . import bessel, checks, dispersion, phase, wake_steady

FIELDS = ("displacement", "gradient", "normal", "foam")
GRID_FIELDS = ("displacement", "gradient", "foam")
DEFAULT_MEMORY_BUDGET = 512 * 2**20  # bytes of tables and per-frame profiles
_KB_MAX = 7.0  # k·b where the patch spectrum's weight k·ω·e^{−k²b²/4} is 1e-5 of its peak
_ALIAS_MARGIN = 0.8  # emission step as a fraction of the aliasing bound 2π/(ω + k·U)
_REACH = 1.25  # ring fade-out radius / (group velocity × age)
_REACH_MIN = 4.0  # radii: the patch's own extent, reached at age 0
_HISTORY_FADE = 0.2  # last fraction of the history window over which old emissions fade
_FOAM_AGES = 7.0  # foam decay times after which a streak is dropped (e^{−7} < 1e-3)
_FOAM_WIDTHS = 3.5  # streak widths beyond which its foam is dropped (e^{−12} < 1e-5)
_PAIRS = 2**15  # (points × emissions) per block: bounds the temporaries to a few MB each
_RUN = 4  # consecutive emissions evaluated as one block (like-sized reaches: little waste)
_FOAM_RUN = 32  # the same for foam streaks: narrow, a run's box holds few points
_BUILD_ROWS = 256  # r nodes per block of the table's build: bounds its Bessel temporaries
_GRADED_AGES = 12  # extra ages of the graded start: step/16 growing by 1.3 up to the step
# Steady: emissions within λ_s/(2π·100) of the straight track. An emission off it by δ shifts
# its ring by δ, a phase error of 2π·δ/λ ≤ 1 % of any wave's amplitude down to λ_s.
_STEADY_TOL = 0.01 / (2.0 * math.pi)
_STEADY_TABLES = 2  # boat-frame tables kept (one per speed; least recently used dropped)
# What a steady frame leaves out (`visible_bounds`): heights and horizontal displacements under
# 0.1 mm, slopes under 1e-4 (a normal turned by 0.006°), foam under 1e-3 (a quarter of an 8-bit
# colour step): nothing a render shows.
FLOOR_LENGTH, FLOOR_SLOPE, FLOOR_FOAM = 1e-4, 1e-4, 1e-3


def _check(name, value, low, high, unit, low_open=False):
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    value = float(value) if ok else value
    if ok:
        ok = (low < value if low_open else low <= value) and value <= high
        ok = ok and (math.isfinite(value) or (name == "depth" and value == math.inf))
    if not ok:
        bracket = "(" if low_open else "["
        raise ValueError(
            f"{name} = {value!r} is outside the allowed range {bracket}{low:g}, {high:g}]"
            + (f" {unit}" if unit else "")
        )
    return value


def _smooth_fade(x):
    """1 for x ≤ 0, 0 for x ≥ 1, smoothstep between."""
    x = np.clip(x, 0.0, 1.0)
    return 1.0 - x * x * (3.0 - 2.0 * x)


class KelvinWake:
    """The wake of one object: `times` (T,) strictly increasing seconds and `positions` (T, 2)
    metres of its path (e.g. one sample per frame of its animation; linear between samples; it
    exists from the first time to the last, fading in and out at the ends). `radius` b (m,
    about half the beam) and `draft` d (m, the depression depth) shape its pressure patch;
    `depth` is the water depth (m, inf = deep); `history` (s) how long emissions live;
    `foam_decay` (s, 0 = no foam) and `foam_spread` (m/s) shape the trail; `choppiness` scales
    the horizontal displacement (1 = linear theory's particle motion, 0 = vertical only).
    Building it tabulates the rings (once per path and settings: keep it between frames);
    `table_bytes` is the memory it holds and a frame's working set, plus the boat-frame tables
    of steady frames (at most _STEADY_TABLES, each ≤ 48 MiB) once built."""

    def __init__(
        self,
        times,
        positions,
        radius=1.0,
        draft=0.1,
        depth=math.inf,
        history=30.0,
        foam_decay=8.0,
        foam_spread=0.05,
        choppiness=1.0,
        memory_budget=DEFAULT_MEMORY_BUDGET,
    ):
        tt = np.asarray(times, dtype=np.float64)
        pos = np.asarray(positions, dtype=np.float64)
        if tt.ndim != 1 or len(tt) < 2 or not np.all(np.isfinite(tt)):
            raise ValueError(f"times has shape {tt.shape}: it must be finite, (T,) with T ≥ 2")
        if not np.all(np.diff(tt) > 0):
            raise ValueError("times must be strictly increasing")
        if pos.shape != (len(tt), 2) or not np.all(np.isfinite(pos)):
            raise ValueError(f"positions has shape {pos.shape}: it must be finite, ({len(tt)}, 2)")
        self.times, self.positions = tt, pos
        self._columns = tuple(np.ascontiguousarray(c) for c in pos.T)  # interp's fp, as it wants
        self.radius = b = _check("radius", radius, 0.0, 1e3, "m", low_open=True)
        self.draft = _check("draft", draft, -1e2, 1e2, "m")
        self.depth = _check("depth", depth, 0.1, math.inf, "m")
        self.history = _check("history", history, 0.0, 3600.0, "s", low_open=True)
        self.foam_decay = _check("foam_decay", foam_decay, 0.0, 600.0, "s")
        self.foam_spread = _check("foam_spread", foam_spread, 0.0, 100.0, "m/s")
        self.choppiness = _check("choppiness", choppiness, 0.0, 10.0, "")

        self._speed = np.hypot(*np.diff(pos, axis=0).T) / np.diff(tt)  # per path segment
        u_max = float(self._speed.max())
        k_hi = _KB_MAX / b
        omega_hi = float(dispersion.angular_frequency(k_hi, self.depth))
        self.step = _ALIAS_MARGIN * 2.0 * math.pi / (omega_hi + k_hi * u_max)
        self._ramp = fade_time(b, self.depth)
        # Fastest waves kept: 2× the transverse wavelength of the top speed (or 4π·b if slower).
        k_lo = min(dispersion.GRAVITY / (2.0 * u_max**2) if u_max > 0 else math.inf, 0.5 / b)
        reach_speed = _REACH * float(dispersion.group_velocity(k_lo, self.depth))
        reach = reach_speed * self.history + _REACH_MIN * b
        self._dr = math.pi / (6.0 * k_hi)  # 12 nodes per shortest wavelength: linear in r
        n_r = math.ceil(reach / self._dr) + 2
        dk = math.pi / (1.5 * reach)  # the k-sum's alias of a ring: at 3× its reach
        n_k = math.ceil(k_hi / dk)
        fields = 3 if self.choppiness > 0 else 2
        e = math.ceil(self.history / self.step) + _GRADED_AGES
        # Per (r node, age): the float64 table and its node steps while building, the packed
        # float32 copies kept (all fields, height only); plus the build's Bessel blocks.
        need = n_r * e * (8 * fields * 2 + 8 * fields + 8) + 8 * 3 * _BUILD_ROWS * n_k
        if need > memory_budget:
            raise ValueError(
                f"history = {self.history:g} s at a top speed of {u_max:.3g} m/s with radius = "
                f"{b:g} m needs about {need / 2**20:.0f} MiB of wake tables, over the budget of "
                f"{memory_budget / 2**20:.0f} MiB: shorten history or enlarge radius"
            )
        self.ages, self._weights = _age_nodes(self.step, self.history)
        e = len(self.ages)
        self._all_ages = np.arange(e)
        self._weights.flags.writeable = self._all_ages.flags.writeable = False
        self.table_bytes = n_r * e * (8 * fields + 8) + _PAIRS * (20 + 8 * fields)

        self._reach = reach_speed * self.ages + _REACH_MIN * b
        k = (np.arange(n_k) + 0.5) * dk
        omega = dispersion.angular_frequency(k, self.depth)
        weight = -(b * b / 2.0) * k * omega * np.exp(-0.25 * (k * b) ** 2) * dk
        ring = weight[:, None] * np.sin(phase.wrapped(np.outer(omega, self.ages)))  # (n_k, E)
        # coth(kh) = g·k/ω² turns elevation into horizontal surface displacement.
        coth = dispersion.GRAVITY * k / omega**2
        r = np.arange(n_r) * self._dr
        # G, then ∂G/∂r and the radial horizontal displacement divided by r (J1(kr)/r → k/2 at
        # r = 0): a pair's vectors are then its offset times the table, no division per pair.
        table = np.empty((fields, n_r, e))
        for s in range(0, n_r, _BUILD_ROWS):
            rows = slice(s, s + _BUILD_ROWS)
            kr = np.outer(r[rows], k)
            j1_r = bessel.j1(kr) / np.maximum(r[rows, None], 1e-300)
            j1_r[r[rows] == 0] = 0.5 * k
            table[0, rows] = bessel.j0(kr) @ ring
            table[1, rows] = -(j1_r * k) @ ring
            if fields == 3:
                table[2, rows] = -(j1_r * coth) @ ring
        table *= _smooth_fade((r[:, None] / self._reach[None, :] - 0.8) / 0.2)
        # Per field, then per (r node, age): the values and their steps to the next node, which
        # one gather per pair fetches for its linear interpolation; float32 (tables of 1e-7
        # relative error). r-major, so that a run of consecutive ages reads neighbouring
        # entries, and a node past the table clips to its last entry, zero (the rings are faded
        # out by then). The height-only copy serves frames that ask for nothing else.
        packed = np.empty((2 * fields, n_r - 1, e), dtype=np.float32)
        packed[:fields] = table[:, :-1]
        packed[fields:] = table[:, 1:] - table[:, :-1]
        self._packed = packed.reshape(2 * fields, -1)
        self._packed_height = np.ascontiguousarray(self._packed[[0, fields]])
        self._reach += self._dr  # interpolated between nodes, a ring is zero one node further
        # Per age: how far from its emission the wake is non-zero (rings or foam streak).
        self._extent = np.maximum(self._reach, _FOAM_WIDTHS * (b + self.foam_spread * self.ages))
        # A block's temporaries, kept: fresh ones each frame cost as much again in page faults
        # as the arithmetic (so evaluate one KelvinWake from one thread at a time).
        self._work = [np.empty(_PAIRS, np.float32) for _ in range(4)]
        self._work += [np.empty(_PAIRS, np.int32), np.empty((2 * fields, _PAIRS), np.float32)]
        self._steady_tol = _STEADY_TOL * wake_steady.shortest_wave(b)
        # Speeds rounded to steps that move the oldest emission by at most half the tolerance.
        self._speed_step = self._steady_tol / self.history
        # Straight runs of the path (samples within an eighth of the steady tolerance of a
        # uniform line): a history inside one is steady without its emissions (`_steady_at`).
        self._run_of = _straight_runs(tt, pos, self._steady_tol / 8.0).tolist()
        self._positions_list = pos.tolist()
        # (t, its source's (x, y) / its chord / whether its history is one straight run)
        self._sourced = self._chorded = self._ran = (None, None)
        self._run_boxes = {}  # (speed, heading turns) -> bounds less the source, steady runs
        self._times_list = tt.tolist()  # for bisect: a frame's segment without numpy calls
        self._table_spacing = wake_steady.shortest_wave(b) / wake_steady.NODES_PER_WAVE
        self._tables = OrderedDict()
        self._grid_tables = OrderedDict()  # (speed, heading turns, steps) -> GridTable or False
        self._fits = {}  # speed -> whether its boat-frame table is within MAX_NODES
        self._emitted = (None, None)  # (t, its emissions)
        self._steadied = (None, None)  # (t, its steady())

    def _emissions(self, t):
        """Ages with a source on the path at t − age: their indices into `ages`, time weights
        (trapezoid × history fade × the path's smooth start and end), source positions (E, 2)
        and speeds (E,). Those of the last t asked, kept (a frame asks `bounds`, then
        `evaluate`); read-only."""
        if self._emitted[0] != t:
            self._emitted = t, self._emit(t)
        return self._emitted[1]

    def _emit(self, t):
        tau = t - self.ages
        # Inside the path, past its start-up and before its end fade (a steady run's frames):
        # every emission lives and no ramp weighs it (the general case's factors are all 1).
        start = ((tau[-1] - self.times[0]) / self._ramp, (self.times[-1] - tau[0]) / self._ramp)
        if min(start) >= 1.0:
            live, weights = self._all_ages, self._weights
        else:
            live = np.flatnonzero((tau > self.times[0]) & (tau < self.times[-1]))
            tau = tau[live]
            weights = self._weights[live].copy()
            weights *= 1.0 - _smooth_fade((tau - self.times[0]) / self._ramp)
            weights *= 1.0 - _smooth_fade((self.times[-1] - tau) / self._ramp)
        pos = np.stack([np.interp(tau, self.times, xy) for xy in self._columns], 1)
        segment = np.searchsorted(self.times, tau, side="right") - 1
        out = live, weights, pos, self._speed[np.clip(segment, 0, len(self._speed) - 1)]
        for a in out:
            a.flags.writeable = False
        return out

    def emission_count(self, t):
        """How many emissions a frame at time t sums (its cost is this × the points in reach)."""
        return len(self._emissions(checks.time(t))[0])

    def bounds(self, t):
        """(x_min, y_min, x_max, y_max) in metres outside which the wake is exactly zero at
        time t (the rings' reach and the foam streaks), or None if it is zero everywhere: pass
        only the mesh points inside to `evaluate`."""
        t = checks.time(t)
        if self._run_at(t):  # the emissions lie along a uniform line: its box, moved
            sx, sy = self._source(t)
            x0, y0, x1, y1 = self._run_box(*self._chord(t))
            return sx + x0, sy + y0, sx + x1, sy + y1
        live, _, pos, _ = self._emissions(t)
        if not live.size:
            return None
        reach = (self._extent if live is self._all_ages else self._extent[live])[:, None]
        lo, hi = (pos - reach).min(axis=0), (pos + reach).max(axis=0)
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def _run_at(self, t):
        """True if the source's whole history at t lies in one straight run and no ramp weighs
        the frame (past the start-up, before the end fade); the last t's answer kept."""
        if self._ran[0] != t:
            tau0 = t - self.ages[-1]  # the oldest emission
            ramps = (tau0 - self.times[0]) / self._ramp, (self.times[-1] - t) / self._ramp
            inside = min(ramps) >= 1.0
            if inside:
                last = len(self._times_list) - 2
                first, now = (
                    min(bisect.bisect_right(self._times_list, x) - 1, last) for x in (tau0, t)
                )
                inside = self._run_of[first] == self._run_of[now]
            self._ran = t, inside
        return self._ran[1]

    def _source(self, t):
        """The source's (x, y) at t, as floats: the path's linear interpolation (the last t's
        kept: a frame asks it several times)."""
        if self._sourced[0] != t:
            self._sourced = t, _on_path(self._times_list, self._positions_list, t)
        return self._sourced[1]

    def _run_box(self, speed, heading):
        """(x0, y0, x1, y1): `bounds` less the source's position on a steady frame in a straight
        run, the emissions placed on their uniform line (off it by under the steady tolerance,
        the heading rounded to 1e-6 rad: both padded)."""
        turns = round(math.atan2(heading[1], heading[0]) * 1e6)
        box = self._run_boxes.get((speed, turns))
        if box is None:
            if len(self._run_boxes) > 64:
                self._run_boxes.clear()
            angle = turns * 1e-6
            along = -np.outer(self.ages, speed * np.array([math.cos(angle), math.sin(angle)]))
            reach = self._extent[:, None] + self._steady_tol + 1e-6 * (speed * self.history)
            lo, hi = (along - reach).min(axis=0), (along + reach).max(axis=0)
            box = self._run_boxes[(speed, turns)] = (*lo.tolist(), *hi.tolist())
        return box

    def visible_bounds(self, t):
        """Like `bounds`, but on a steady frame the smaller box outside which every field is
        below its floor (FLOOR_LENGTH for heights and horizontal displacements, FLOOR_SLOPE
        for slopes, FLOOR_FOAM for foam; vectors by their magnitude): the box of its table's
        nodes at or over a floor, turned with the source's heading, within `bounds`. Builds
        the steady table on first use."""
        t = checks.time(t)
        box = self.bounds(t)
        steady = None if box is None else self._steady_at(t)
        if steady is None:
            return box
        speed, (ex, ey) = steady
        support = self._table(speed)[1]
        if support is None:
            return None
        sx, sy = self._source(t)
        x_lo, x_hi, y_max = support
        ex, ey = float(ex), float(ey)
        corners = [(a, c) for a in (x_lo, x_hi) for c in (-y_max, y_max)]
        x = [sx + a * ex - c * ey for a, c in corners]
        y = [sy + a * ey + c * ex for a, c in corners]
        lo = max(box[0], min(x)), max(box[1], min(y))  # both boxes hold all over a floor
        hi = min(box[2], max(x)), min(box[3], max(y))
        if lo[0] > hi[0] or lo[1] > hi[1]:
            return None
        return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])

    def steady(self, t):
        """(speed m/s, heading unit (2,)) if the frame at t is steady (every emission on a
        straight track at one speed within the tolerance, none faded by the path's ends, and
        its table within wake_steady.MAX_NODES: its wake is then gathered from the boat-frame
        table), else None."""
        return self._steady_at(checks.time(t))

    def _steady_at(self, t):
        """`_steady` of the emissions at t, kept for the last t asked (a frame asks
        `visible_bounds`, then evaluates)."""
        if self._steadied[0] != t:
            if self._run_at(t):  # every emission within the tolerance of its chord's motion
                speed, heading = self._chord(t)
                steady = (speed, heading) if self._table_fits(speed) else None
            else:
                steady = self._steady(*self._emissions(t)[:3])
            self._steadied = t, steady
        return self._steadied[1]

    def _chord(self, t):
        """(speed, heading) of the source's history at t as `_steady` takes them from its
        chord: the speed rounded to its step."""
        if self._chorded[0] != t:
            x1, y1 = self._source(t)
            x0, y0 = _on_path(self._times_list, self._positions_list, t - self.ages[-1])
            self._chorded = t, self._from_chord(x1 - x0, y1 - y0)
        return self._chorded[1]

    def _from_chord(self, dx, dy):
        """(speed rounded to its step, heading (2,)) of a history whose chord is (dx, dy)."""
        length = math.hypot(dx, dy)
        speed = round(length / self.history / self._speed_step) * self._speed_step
        return speed, np.array([dx / length, dy / length] if length > 0 else [1.0, 0.0])

    def _table_fits(self, speed):
        fits = self._fits.get(speed)
        if fits is None:
            if len(self._fits) > 64:
                self._fits.clear()
            nx, ny = wake_steady.node_counts(*self._table_box(speed), self._table_spacing)
            fits = self._fits[speed] = nx * ny <= wake_steady.MAX_NODES
        return fits

    def _steady(self, live, weights, pos):
        if weights is not self._weights and (
            len(live) != len(self.ages) or not np.array_equal(weights, self._weights)
        ):
            return None  # start-up or end within the history: the ramps weigh emissions
        # ages[0] = 0 (the source now), ages[-1] = history
        speed, heading = self._from_chord(*(pos[0] - pos[-1]).tolist())
        track = pos[0] - np.outer(self.ages, speed * heading)
        if np.abs(pos - track).max() > self._steady_tol:
            return None
        return (speed, heading) if self._table_fits(speed) else None

    def _table_box(self, speed):
        """(x_lo, x_hi, y_max) of the steady wake's support in the boat frame: the emissions'
        extents around their places on the track, (−speed·age, 0)."""
        x = -speed * self.ages
        return float((x - self._extent).min()), float((x + self._extent).max()), self._extent.max()

    def evaluate(self, points_xy, t, fields=FIELDS, exact=False):
        """The wake at world points (M, 2) and time t (s): "displacement" (M, 3) m (horizontal
        × choppiness), "gradient" (M, 2) of the height, "normal" (M, 3) unit normal of the
        wake's height field alone, "foam" (M,) in [0, 1]. Steady frames gather them from a
        boat-frame table (see `steady`) unless `exact`, in its float32 (what a mesh takes);
        the exact sums are float64."""
        fields = checks.fields(fields, FIELDS)
        pts, t = checks.points(points_xy), checks.time(t)
        m = len(pts)
        slopes = "gradient" in fields or "normal" in fields
        horizontal = "displacement" in fields and self.choppiness > 0
        packed = self._packed if slopes or horizontal else self._packed_height
        # Rows: height, then x and y of each radial field (slope, horizontal displacement).
        rows = 2 * (len(packed) // 2) - 1
        waves = slopes or "displacement" in fields
        foam = "foam" in fields and self.foam_decay > 0
        steady = None if exact or not (waves or foam) else self._steady_at(t)
        if steady is not None:
            table = self._from_table(pts, self._source(t), *steady)  # foam: its last row
            acc, foam_sum = table[:rows], table[-1]
        else:
            live, weights, pos, speed = self._emissions(t)
            acc = self._wave_sum(pts, live, weights, pos, packed) if waves else None
            foam_sum = self._foam(pts, live, weights, pos, speed) if foam else None
        if acc is None:
            acc = np.zeros((rows, m))
        height, grad = acc[0], acc[1:3].T
        horiz = acc[3:5].T if horizontal else np.zeros((m, 2))
        out = {}
        if "displacement" in fields:
            out["displacement"] = np.column_stack([self.choppiness * horiz, height])
        if "gradient" in fields:
            out["gradient"] = grad
        if "normal" in fields:
            n = np.column_stack([-grad, np.ones(m)])
            out["normal"] = n / np.linalg.norm(n, axis=1)[:, None]
        if "foam" in fields:
            out["foam"] = np.minimum(foam_sum, 1.0) if foam else np.zeros(m)
        return out

    def evaluate_grid(self, xs, ys, t, fields=GRID_FIELDS, spacing=None):
        """`evaluate` at the world grid points (xs[i], ys[j]) (axes (nx,), (ny,)), as float32
        planes: "displacement" (3, nx, ny), "gradient" (2, nx, ny), "foam" (nx, ny). Any frame
        that is not steady sums the emissions at the grid's points. A steady frame with
        `spacing` (Δx, Δy), the steps of a uniform grid of which xs, ys are a block (a mesh's:
        xs[i] = xs[0] + i·Δx), takes the block from that grid's world-axes table
        (`wake_steady.GridTable`: built once per speed, heading and spacing, then four slices
        weighted, a quarter of the gather or less); otherwise (or where the block leaves that
        table) it turns the grid's two axes into the boat frame and gathers its table there (no
        turn per point, in and out: about 40 % less than `evaluate` on the same points)."""
        fields = checks.fields(fields, GRID_FIELDS)
        t = checks.time(t)
        xs, ys = (np.asarray(a, dtype=np.float64).ravel() for a in (xs, ys))
        shape = (len(xs), len(ys))
        steps = None if spacing is None else _steps(spacing, xs, ys)
        steady = self._steady_at(t)
        if steady is None:
            pts = np.stack(np.meshgrid(xs, ys, indexing="ij"), axis=-1).reshape(-1, 2)
            f = self.evaluate(pts, t, fields)
            return {k: v.T.reshape(v.shape[1:] + shape).astype(np.float32) for k, v in f.items()}
        source = self._source(t)
        table = None if steps is None else self._grid_table(*steady, steps)
        block = table and table.block(xs[0] - source[0], ys[0] - source[1], shape)
        if block is not None:
            out = {}
            if "displacement" in fields:
                out["displacement"] = block[:3]
            if "gradient" in fields:
                out["gradient"] = block[3:5]
            if "foam" in fields:
                out["foam"] = (
                    np.minimum(block[5], np.float32(1), out=block[5])
                    if table.rows == 6
                    else np.zeros(shape, np.float32)
                )
            return out
        speed, (ex, ey) = steady
        ax, ay = xs - source[0], ys - source[1]
        acc = self._table(speed)[0].on_grid((ax * ex, ay * ey), (-ax * ey, ay * ex))
        ex, ey = np.float32(ex), np.float32(ey)
        out = {}
        if "displacement" in fields:
            if len(self._packed) == 6:  # the horizontal rows (none at choppiness 0)
                chop = np.float32(self.choppiness)
                dx, dy = (chop * v for v in wake_steady.turn(acc[3], acc[4], ex, ey))
            else:
                dx = dy = np.zeros(shape, np.float32)
            out["displacement"] = np.stack([dx, dy, acc[0]])
        if "gradient" in fields:
            out["gradient"] = np.stack(wake_steady.turn(acc[1], acc[2], ex, ey))
        if "foam" in fields:
            foam = self.foam_decay > 0
            out["foam"] = (
                np.minimum(acc[-1], np.float32(1)) if foam else np.zeros(shape, np.float32)
            )
        return out

    def _wave_sum(self, pts, live, weights, pos, packed):
        """(2·F − 1, M) float64 rows at pts from the emissions `live` at `pos`."""
        acc = np.zeros((2 * (len(packed) // 2) - 1, len(pts)))
        weight = (weights * self.draft).astype(np.float32)
        for idx, sel in _blocks(pts, pos, self._reach[live]):
            block = pts[idx], pos[sel], live[sel], weight[sel], packed, self._work
            acc[:, idx] += self._wave_block(*block)
        return acc

    def _from_table(self, pts, source, speed, heading):
        """The rows at pts of the steady wake of a source at `source` with this speed and
        heading: pts into its frame, the table gathered, vectors turned back to world axes."""
        table = self._table(speed)[0]
        ex, ey = heading
        d = pts - source
        local = np.column_stack([d[:, 0] * ex + d[:, 1] * ey, d[:, 1] * ex - d[:, 0] * ey])
        acc = table(local)
        ex, ey = np.float32(ex), np.float32(ey)  # the table's float32 (NumPy 2 would upcast)
        for r in range(1, len(self._packed) - 1, 2):  # (x', y') pairs of the waves → (x, y)
            acc[r], acc[r + 1] = wake_steady.turn(acc[r], acc[r + 1], ex, ey)
        return acc

    def _table(self, speed):
        """(table, support): the boat-frame table of the steady wake at `speed` (all wave rows,
        then the foam's unclipped sum if it has foam), built by the exact sums along the
        straight track (source at the origin, heading +x) on first use, and its support over
        the floors (`visible_bounds`)."""
        table = self._tables.get(speed)
        if table is None:
            e = len(self.ages)
            pos = np.column_stack([-speed * self.ages, np.zeros(e)])
            live, speeds = np.arange(e), np.full(e, speed)

            def fill(nodes):
                acc = self._wave_sum(nodes, live, self._weights, pos, self._packed)
                if self.foam_decay == 0:
                    return acc
                foam = self._foam(nodes, live, self._weights, pos, speeds)
                return np.vstack([acc, foam])

            grid = wake_steady.BoatFrameTable(
                fill,
                *self._table_box(speed),
                self._table_spacing,
            )
            # Rows: height, slope (x', y'), the horizontal displacement (x', y') before
            # choppiness (none at choppiness 0), foam.
            floors, pairs = [FLOOR_LENGTH, FLOOR_SLOPE, FLOOR_SLOPE], [(1, 2)]
            if len(self._packed) == 6:
                floors += [FLOOR_LENGTH / self.choppiness] * 2
                pairs.append((3, 4))
            if self.foam_decay > 0:
                floors.append(FLOOR_FOAM)
            table = self._tables[speed] = grid, grid.support(floors, pairs)
            self.table_bytes += grid.nbytes
            if len(self._tables) > _STEADY_TABLES:
                self.table_bytes -= self._tables.popitem(last=False)[1][0].nbytes
        self._tables.move_to_end(speed)
        return table

    def _grid_table(self, speed, heading, steps):
        """The GridTable of the steady wake at `speed` and `heading` for a grid of `steps`, or
        None if it would exceed wake_steady.MAX_NODES. Headings are rounded to turns that move
        the pattern's farthest node by a quarter of the steady tolerance (a frame's heading
        comes from its track's chord, a few ulps apart from frame to frame)."""
        table, support = self._table(speed)
        if support is None:
            return None
        x_lo, x_hi, y_max = support
        quantum = 0.25 * self._steady_tol / math.hypot(max(-x_lo, x_hi), y_max)
        turns = round(math.atan2(heading[1], heading[0]) / quantum)
        key = (speed, turns, steps)
        grid = self._grid_tables.get(key)
        if grid is None:
            angle = turns * quantum
            grid = wake_steady.GridTable(
                table,
                (math.cos(angle), math.sin(angle)),
                self.choppiness,
                support,
                steps,
                self._table_spacing,
            )
            if grid.nodes > wake_steady.MAX_NODES:
                grid = False  # remembered: frames then gather from the boat-frame table
            else:
                self.table_bytes += grid.nbytes
            self._grid_tables[key] = grid
            if len(self._grid_tables) > _STEADY_TABLES:
                dropped = self._grid_tables.popitem(last=False)[1]
                self.table_bytes -= dropped.nbytes if dropped else 0
        self._grid_tables.move_to_end(key)
        return grid or None

    def _wave_block(self, p, src, ages, weight, packed, work):
        """(2·F − 1, P): the height and the x and y of the radial fields (slope, horizontal
        displacement, as the table holds them) at points p from the emissions at `src` of age
        indices `ages` and weights `weight`. Offsets from the block's first point in float64,
        then float32 arithmetic (r to ~1e-4 m within a 1 km reach); pairs laid out (emission,
        point), so that the sums over emissions run along rows; temporaries in `work`."""
        count = len(packed) // 2
        f32 = np.float32
        shape = (len(src), len(p))
        dx, dy, u, node, i, g = (a[..., : shape[0] * shape[1]] for a in work)
        dx, dy, u, node, i = (a.reshape(shape) for a in (dx, dy, u, node, i))
        g = g[: 2 * count].reshape(2 * count, *shape)
        origin = p[0]
        p32 = (p - origin).astype(f32).T
        s32 = (src - origin).astype(f32)
        np.subtract(p32[None, 0], s32[:, 0, None], out=dx)
        np.subtract(p32[None, 1], s32[:, 1, None], out=dy)
        np.multiply(dx, dx, out=u)
        np.multiply(dy, dy, out=node)
        u += node
        np.sqrt(u, out=u)
        u *= f32(1.0 / self._dr)
        np.floor(u, out=node)
        u -= node  # the fraction between node i and i + 1
        i[...] = node
        i *= np.int32(len(self.ages))
        i += ages.astype(np.int32)[:, None]
        np.take(packed, i, axis=1, mode="clip", out=g)  # (2·count, E, P): values, steps
        value = g[:count]
        g[count:] *= u[None]
        value += g[count:]
        out = np.empty((2 * count - 1, len(p)), dtype=f32)
        # einsum, not a BLAS product: waking OpenBLAS's threads for each small product cost
        # 3-7× this block's whole arithmetic on the shared 2-core machine.
        np.einsum("e,ep->p", weight, value[0], out=out[0])
        for f in range(1, count):
            for axis, offset in enumerate((dx, dy)):
                np.multiply(value[f], offset, out=u)
                np.einsum("e,ep->p", weight, u, out=out[2 * f - 1 + axis])
        return out

    def _foam(self, pts, live, weights, pos, speed):
        age = self.ages[live]
        keep = np.flatnonzero(age <= _FOAM_AGES * self.foam_decay)
        age, pos = age[keep], pos[keep]
        width = self.radius + self.foam_spread * age
        # Line density: the distance travelled per emission over the streak's √π·width.
        density = speed[keep] * weights[keep] / (math.sqrt(math.pi) * width)
        density *= np.exp(-age / self.foam_decay)
        foam = np.zeros(len(pts))
        for idx, sel in _blocks(pts, pos, _FOAM_WIDTHS * width, _FOAM_RUN):
            d2 = (pts[idx, None, 0] - pos[sel][None, :, 0]) ** 2
            d2 += (pts[idx, None, 1] - pos[sel][None, :, 1]) ** 2
            d2 /= width[sel] ** 2
            # Cut at the culling distance, so that the trail ends where `bounds` says.
            streaks = np.where(d2 < _FOAM_WIDTHS**2, np.exp(-d2), 0.0)
            foam[idx] += np.einsum("pe,e->p", streaks, density[sel])
        return foam  # clipped to 1 by the caller (after a table's interpolation)


def _on_path(times, positions, t):
    """(x, y) floats of a path (lists of its times and (x, y)) at t, linear between samples,
    held at its ends: np.interp's, without numpy calls for one point."""
    last = len(times) - 2
    i = max(0, min(bisect.bisect_right(times, t) - 1, last))
    f = min(max((t - times[i]) / (times[i + 1] - times[i]), 0.0), 1.0)
    (x0, y0), (x1, y1) = positions[i], positions[i + 1]
    return x0 + f * (x1 - x0), y0 + f * (y1 - y0)


def _straight_runs(times, positions, tolerance):
    """The run of each path segment (T − 1,): maximal ranges of samples, found greedily, that
    all lie within `tolerance` (m) of their range's uniform motion (the chord from its first
    sample to its last, at the time it takes): a history inside one run is steady to within
    the steady tolerance without looking at its emissions (`_steady_at`)."""
    run_of = np.empty(len(times) - 1, dtype=np.int64)

    def uniform(a, b):
        f = ((times[a : b + 1] - times[a]) / (times[b] - times[a]))[:, None]
        line = positions[a] + f * (positions[b] - positions[a])
        return np.abs(positions[a : b + 1] - line).max() <= tolerance

    start, run, last = 0, 0, len(times) - 1
    while start < last:
        good, step = start + 1, 1  # one segment is always uniform
        while good + step <= last and uniform(start, good + step):  # gallop, then bisect
            good, step = good + step, 2 * step
        bad = min(good + step, last + 1)
        while bad - good > 1:
            mid = (good + bad) // 2
            good, bad = (mid, bad) if uniform(start, mid) else (good, mid)
        run_of[start:good] = run
        start, run = good, run + 1
    return run_of


def _steps(spacing, xs, ys):
    """(Δx, Δy) floats: `spacing` checked against the block's axes (their ends within 1e-3 of a
    step of xs[0] + (n − 1)·Δx)."""
    try:
        steps = tuple(float(d) for d in spacing)
    except (TypeError, ValueError):
        steps = ()
    if len(steps) != 2 or not all(math.isfinite(d) and d > 0 for d in steps):
        raise ValueError(f"spacing = {spacing!r} must be two finite steps > 0 (Δx, Δy) in metres")
    for name, axis, d in (("xs", xs, steps[0]), ("ys", ys, steps[1])):
        if abs(float(axis[-1]) - float(axis[0]) - (len(axis) - 1) * d) > 1e-3 * d:
            raise ValueError(f"{name} is not a uniform axis of step {d:g} m (spacing {spacing!r})")
    return steps


def fade_time(radius, depth=math.inf):
    """Seconds over which a path's ends fade its source in and out (one period of waves of its
    own size): frames at least history + this after the path's start and this before its end
    see no fade (and can be steady)."""
    return 2.0 * math.pi / float(dispersion.angular_frequency(1.0 / radius, depth))


def _age_nodes(step, history):
    """Quadrature ages (E,) in [0, history] and weights (E,): trapezoid rule at `step`, graded
    near age 0 from step/16 up (a new ring's first moments curve faster than the alias bound
    resolves: with the plain step, the static depression of a still patch comes out ~40 %
    shallow); emissions fade out over the history's last fifth."""
    ages, h = [0.0], step / 16.0
    while ages[-1] < history:
        ages.append(min(ages[-1] + h, history))
        h = min(step, 1.3 * h)
    ages = np.array(ages)
    gaps = np.diff(ages)
    weights = np.zeros(len(ages))
    weights[:-1] += gaps / 2
    weights[1:] += gaps / 2
    fade_start = (1.0 - _HISTORY_FADE) * history
    return ages, weights * _smooth_fade((ages - fade_start) / (_HISTORY_FADE * history))


def _in_box(pts, lo, hi):
    inside = (pts[:, 0] >= lo[0]) & (pts[:, 0] <= hi[0])
    inside &= (pts[:, 1] >= lo[1]) & (pts[:, 1] <= hi[1])
    return np.flatnonzero(inside)


def _blocks(pts, src, reach, run=_RUN):
    """(point indices, source indices) per run of `run` consecutive sources (neighbours on the
    path, of like ages and reaches), each with the points inside the bounding box of the run's
    reach, split so that no block exceeds _PAIRS pairs."""
    if len(pts) == 0 or len(src) == 0:
        return
    lo, hi = src - reach[:, None], src + reach[:, None]
    near = _in_box(pts, lo.min(axis=0), hi.max(axis=0))  # once: each run then looks at these
    near_pts = pts[near]
    for a in range(0, len(src), run):
        sel = np.arange(a, min(a + run, len(src)))
        idx = near[_in_box(near_pts, lo[sel].min(axis=0), hi[sel].max(axis=0))]
        rows = max(1, _PAIRS // len(sel))
        for s in range(0, len(idx), rows):
            yield idx[s : s + rows], sel
