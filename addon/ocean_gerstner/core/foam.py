"""Foam from surface compression: where the horizontal map's Jacobian J drops below a threshold
the surface folds towards breaking (Tessendorf). Persistence is computed from a fixed lattice of
past times, so the foam at time t is a function of t alone, not of which frames came before.
With a loop period T the lattice divides T and its indices wrap modulo T's step count, so foam
made near the end of the loop fades on into its start: a looped bake has no foam jump."""

import math

import numpy as np

from . import loop, ranges


def check_settings(threshold, softness, decay_time):
    """ValueError naming the setting unless it is within its range (core.ranges)."""
    ranges.check("foam_threshold", threshold, "threshold")
    ranges.check("foam_softness", softness, "softness")
    ranges.check("foam_decay_time", decay_time, "decay_time")


THRESHOLD = ranges.default("foam_threshold")
SOFTNESS = ranges.default("foam_softness")
DECAY_TIME = ranges.default("foam_decay_time")


def coverage(jacobian, threshold=THRESHOLD, softness=SOFTNESS):
    """Instantaneous foam in [0, 1]: 0 for J ≥ threshold, rising linearly to 1 at
    J = threshold − softness. float32 in, float32 out (it goes to Blender); else float64."""
    j = np.asarray(jacobian)
    if j.dtype != np.float32:
        j = j.astype(np.float64)
    return np.clip((threshold - j) / softness, 0.0, 1.0)


def whitecap_fraction(wind_speed):
    """Monahan & O'Muircheartaigh's (1980) whitecap coverage W = 3.84·10⁻⁶·U10^3.41 (fraction
    of the sea surface, U10 in m/s; ≈ 1 % at 10 m/s, 22 % at 25 m/s), capped at 1."""
    u = ranges.check("wind_speed", wind_speed)
    return min(1.0, 3.84e-6 * u**3.41)


class FoamHistory:
    """Persistent foam: foam(t) = max(c(t), max_j c(t_j)·exp(−(t − t_j)/τ)) over lattice times
    t_j = (⌊t/Δ⌋ − j)·Δ within 3τ before t, c = coverage of J. `jacobian_at(t)` gives J on the
    points; lattice values are cached (pure function values, so the cache changes speed only).
    With `period` T > 0 (a looped sea) Δ divides T and t_j is taken modulo T."""

    def __init__(
        self,
        jacobian_at,
        threshold=THRESHOLD,
        softness=SOFTNESS,
        decay_time=DECAY_TIME,
        step=None,
        cache_size=64,
        period=0.0,
    ):
        check_settings(threshold, softness, decay_time)
        period = loop.check_period(period)
        self._jacobian_at = jacobian_at
        self.threshold, self.softness, self.decay_time = threshold, softness, decay_time
        self.period = period
        self.step = loop.lattice_step(
            period, step if step is not None else max(decay_time / 4, 1e-3)
        )
        # Lattice indices repeat every `_wrap` steps (one loop period); None: no loop.
        self._wrap = round(period / self.step) if period else None
        self._cache = {}
        self._cache_size = cache_size
        self._window_cache = {}
        self._faded = None  # work array of __call__(out=...)

    def _lattice_coverage(self, index):
        if self._wrap:
            index %= self._wrap
        c = self._cache.get(index)
        if c is None:
            c = coverage(self._jacobian_at(index * self.step), self.threshold, self.softness)
            if len(self._cache) >= self._cache_size:
                self._cache.pop(next(iter(self._cache)))  # oldest first (dicts keep order)
            self._cache[index] = c
        return c

    def _window_max(self, last):
        """max_j c(t_j)·exp(−(t_last − t_j)/τ) over the lattice window ending at index `last`:
        a function of `last` alone, so caching it keeps foam order-independent and a frame
        costs one fade and one maximum instead of one per lattice time."""
        if self._wrap:
            last %= self._wrap
        m = self._window_cache.get(last)
        if m is None:
            count = math.ceil(3.0 * self.decay_time / self.step)
            m = self._lattice_coverage(last)
            for index in range(last - 1, last - count - 1, -1):
                fade = math.exp(-(last - index) * self.step / self.decay_time)
                m = np.maximum(m, self._lattice_coverage(index) * fade)
            if len(self._window_cache) >= 4:
                self._window_cache.pop(next(iter(self._window_cache)))
            self._window_cache[last] = m
        return m

    def __call__(self, t, jacobian_now=None, out=None):
        """Foam in [0, 1] at time t; pass J(t) if already computed to save one evaluation, and a
        float32 array `out` of J's shape to receive it (else a fresh array is returned)."""
        j = self._jacobian_at(t) if jacobian_now is None else jacobian_now
        if out is None:
            foam = coverage(j, self.threshold, self.softness)
        else:  # coverage() step by step in `out`: no frame-sized temporaries
            foam = np.subtract(np.float32(self.threshold), j, out=out)
            np.divide(foam, np.float32(self.softness), out=foam)
            np.clip(foam, 0.0, 1.0, out=foam)
        if self.decay_time <= 0:
            return foam
        last = math.floor(t / self.step)
        fade = math.exp(-(t - last * self.step) / self.decay_time)
        window = self._window_max(last)
        if out is None:
            return np.maximum(foam, window * fade, out=foam)
        faded = self._faded
        if faded is None or faded.shape != window.shape or faded.dtype != window.dtype:
            faded = self._faded = np.empty_like(window)
        return np.maximum(foam, np.multiply(window, fade, out=faded), out=foam)
