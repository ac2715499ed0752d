"""Foam from the Jacobian: coverage law and order-independent persistence."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import foam


def test_coverage_is_zero_above_threshold_and_one_well_below():
    j = np.array([1.5, 0.4, 0.25, 0.1, -0.5])
    np.testing.assert_allclose(
        foam.coverage(j, threshold=0.4, softness=0.3), [0.0, 0.0, 0.5, 1.0, 1.0]
    )


def _pulse(t):
    # One breaking event: J dips below 0 only for 1 ≤ t < 1.5 at the first point.
    return np.array([-1.0 if 1.0 <= t < 1.5 else 1.0, 1.0])


def test_foam_decays_exponentially_after_the_event():
    hist = foam.FoamHistory(_pulse, threshold=0.4, softness=0.3, decay_time=2.0, step=0.25)
    assert hist(1.25)[0] == 1.0
    for t in (2.0, 3.0, 5.0):
        # last lattice time inside the event is 1.25 s
        assert hist(t)[0] == pytest.approx(math.exp(-(t - 1.25) / 2.0))
    assert hist(3.0)[1] == 0.0
    assert hist(1.25 + 3 * 2.0 + 1.0)[0] == 0.0  # beyond the 3τ window


def test_foam_does_not_depend_on_which_frames_came_before():
    rng = np.random.default_rng(0)
    base = rng.normal(size=500)

    def jac(t):
        return 0.6 + 0.8 * np.sin(base * 3.0 + 1.7 * t)

    times = np.arange(0, 10, 1 / 24)
    fresh = [foam.FoamHistory(jac, decay_time=1.5)(t) for t in times[::37]]
    played = foam.FoamHistory(jac, decay_time=1.5)
    seq = [played(t) for t in times][::37]
    shuffled = foam.FoamHistory(jac, decay_time=1.5)
    order = rng.permutation(len(times))
    values = {}
    for i in order:
        values[i] = shuffled(times[i])
    for a, b, c in zip(fresh, seq, [values[i] for i in range(0, len(times), 37)], strict=True):
        np.testing.assert_array_equal(a, b)
        np.testing.assert_array_equal(a, c)


@pytest.mark.parametrize(
    ("name", "value"),
    [("threshold", 5.0), ("softness", 0.0), ("decay_time", -1.0), ("decay_time", math.nan)],
)
def test_bad_settings_are_refused(name, value):
    kwargs = {"threshold": 0.4, "softness": 0.3, "decay_time": 2.0, name: value}
    with pytest.raises(ValueError, match=f"{name} = "):
        foam.FoamHistory(_pulse, **kwargs)


def test_persistent_foam_is_the_faded_maximum_over_the_lattice_window():
    """foam(t) = max(c(t), max_j c(t_j)·exp(−(t − t_j)/τ)) over the lattice times t_j within
    3τ before t, written out directly, at arbitrary times and in float32 as Blender gets it."""
    rng = np.random.default_rng(3)
    base = rng.normal(size=300)

    def jac(t):
        return (0.6 + 0.8 * np.sin(base * 3.0 + 1.7 * t)).astype(np.float32)

    tau, step = 1.5, 0.375
    hist = foam.FoamHistory(jac, threshold=0.4, softness=0.3, decay_time=tau, step=step)
    for t in rng.uniform(0.0, 40.0, size=25):
        last = math.floor(t / step)
        want = foam.coverage(jac(t), 0.4, 0.3).astype(np.float64)
        for index in range(last, last - math.ceil(3 * tau / step) - 1, -1):
            faded = foam.coverage(jac(index * step), 0.4, 0.3) * math.exp(-(t - index * step) / tau)
            want = np.maximum(want, faded)
        got = hist(t)
        assert got.dtype == np.float32
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-6)


def test_foam_into_a_kept_array_is_the_same_foam():
    rng = np.random.default_rng(3)
    base = rng.normal(size=300).astype(np.float32)

    def jac(t):
        return (0.6 + 0.8 * np.sin(base * 3.0 + 1.7 * t)).astype(np.float32)

    fresh, kept = foam.FoamHistory(jac, decay_time=1.5), foam.FoamHistory(jac, decay_time=1.5)
    out = np.empty(300, np.float32)
    for t in np.arange(0, 6, 0.37):
        got = kept(t, jac(t), out=out)
        assert got is out
        np.testing.assert_array_equal(got, fresh(t, jac(t)))
