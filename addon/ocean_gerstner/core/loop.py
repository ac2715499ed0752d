"""Seamless loops: every wave's angular frequency made a whole multiple of ω0 = 2π/T, so the
surface at t + T is the surface at t (Tessendorf's looping construction).

Tessendorf floors, ω' = ⌊ω/ω0⌋·ω0. Here ω' = max(1, round(ω/ω0))·ω0 instead:
- nearest rounding moves each frequency by at most ω0/2 (the floor by up to ω0, always down:
  every wave a little slower), so phase speeds stay closest to the dispersion relation;
- a wave whose ω rounds (or floors) to 0 would stop travelling and stand still in the loop;
  it travels at the slowest loopable frequency ω0 instead. Amplitudes are untouched, so no
  energy is lost: the time-averaged Hs is unchanged (tests/core/test_loop.py measures it).
ω = 0 (the FFT's dropped k = 0 and Nyquist modes, a flat sea's zero waves) stays 0.

Periods are seconds of ocean time; 0 means off. A loop shorter than 2 frames cannot show a
wave travelling and is refused where the frame rate is known (check_period with fps).
"""

import math

import numpy as np

from . import ranges

FIELD = "loop_period"


def check_period(period, fps=None, name=FIELD):
    """`period` in seconds as a float: 0 (off) or within [2 frames, 1e6 s] (2 frames at `fps`
    when given, else any positive time). ValueError naming `name`, the value and the range."""
    r = ranges.RANGES[FIELD]
    period = ranges.check_number(name, period, r.low, r.high)
    low = 2.0 / fps if fps else 0.0
    if 0.0 < period < low:
        raise ValueError(
            f"{name} = {period:g} s is shorter than 2 frames at {fps:g} fps: allowed 0 (off) "
            f"or [{low:g}, {r.high:g}] s"
        )
    return period


def fundamental(period):
    """ω0 = 2π/T (rad/s) of a loop period T > 0."""
    return 2.0 * math.pi / period


def quantise(omega, period):
    """ω' = max(1, round(ω/ω0))·ω0 for ω > 0, 0 where ω = 0; `omega` unchanged when period is 0.
    float64."""
    omega = np.asarray(omega, dtype=np.float64)
    if not period:
        return omega
    w0 = fundamental(period)
    return np.where(omega > 0, np.maximum(np.rint(omega / w0), 1.0) * w0, 0.0)


def looped(waves, period):
    """A Gerstner set (WaveSet or ReportWaves) with its time frequencies quantised to `period`;
    the same object when the period is 0 (off)."""
    if not period:
        return waves
    return waves.retimed(quantise(waves.omega, period))


def lattice_step(period, step):
    """The foam lattice's step nearest below `step` that divides the loop period T into a whole
    number of steps (so lattice times repeat every T); `step` itself without a loop."""
    if not period:
        return step
    return period / math.ceil(period / step)
