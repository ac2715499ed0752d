"""Property tests over the whole accepted OceanParams space: every field finite, unit normals,
Gerstner displacement within its theoretical bound and no loops under the steepness bound."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, foam, spectra
from ocean_gerstner.core.params import SPECTRA
from ocean_gerstner.core.spreading import SPREADINGS


def _log_uniform(low, high):
    # exp(log(x)) can land one ulp outside [low, high]: clamp back into the accepted range.
    return st.floats(math.log(low), math.log(high)).map(lambda v: min(max(math.exp(v), low), high))


# The accepted ranges of params.py, with log-uniform draws where they span decades (a uniform
# draw of fetch in [1, 1e7] would almost never be short); resolution kept small for speed.
params_strategy = st.builds(
    OceanParams,
    spectrum=st.sampled_from(SPECTRA),
    wind_speed=st.one_of(st.just(0.0), st.floats(0.0, 60.0), _log_uniform(0.01, 60.0)),
    wind_direction=st.floats(-4 * math.pi, 4 * math.pi),
    fetch=_log_uniform(1.0, 1e7),
    depth=st.one_of(st.just(math.inf), _log_uniform(0.1, 1e4)),
    spreading=st.sampled_from(SPREADINGS),
    swell=st.floats(0.0, 1.0),
    tile_size=_log_uniform(0.01, 1e5),
    resolution=st.sampled_from([16, 32, 48, 64]),
    choppiness=st.floats(0.0, 10.0),
    seed=st.integers(0, 2**31 - 1),
    jonswap_normalisation=st.sampled_from(spectra.JONSWAP_NORMALISATIONS),
)
times = st.one_of(st.just(0.0), st.floats(0.0, 1e8))

# A NaN starts as a floating-point warning: make every one an error (the code silences only the
# branches np.where discards).
pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")


def _unit_error(v):
    return np.max(np.abs(np.linalg.norm(v, axis=-1) - 1.0))


@given(p=params_strategy, t=times, seed=st.integers(0, 2**31))
def test_fft_fields_are_finite_with_unit_normals(p, t, seed):
    ocean = FFTOcean(p)
    f = ocean.evaluate(t)
    for name, value in f.items():
        assert np.all(np.isfinite(value)), name
    assert _unit_error(f["normal"]) < 1e-6
    c = foam.coverage(f["jacobian"])
    assert np.all((c >= 0) & (c <= 1))
    # Off-grid samples (bilinear, renormalised normals) stay finite and unit too.
    pts = np.random.default_rng(seed).uniform(-2, 2, (64, 2)) * p.tile_size
    g = ocean.sample(pts, t)
    for name, value in g.items():
        assert np.all(np.isfinite(value)), name
    assert _unit_error(g["normal"]) < 1e-6


@given(
    p=params_strategy,
    t=times,
    count=st.integers(1, 32),
    q=st.floats(0.0, 1.0),
    spacing=st.one_of(st.just(0.0), _log_uniform(1e-3, 1e3)),
    seed=st.integers(0, 2**31),
)
def test_gerstner_fields_are_bounded_with_unit_normals_and_no_loops(p, t, count, q, spacing, seed):
    w = WaveSet.from_spectrum(p, count, steepness=q, min_wavelength=spacing)
    span = 2 * math.pi / max(np.hypot(*w.wavevector.T).min(), 1e-6)  # a few longest wavelengths
    pts = np.random.default_rng(seed).uniform(-span, span, (256, 2))
    f = w.evaluate(pts, t)
    for name, value in f.items():
        assert np.all(np.isfinite(value)), name
    horizontal, vertical = w.max_displacement
    d = f["displacement"]
    slack = 1e-9 * (vertical + 1e-300)
    assert np.max(np.hypot(d[:, 0], d[:, 1])) <= horizontal + slack
    assert np.max(np.abs(d[:, 2])) <= vertical + slack
    for name in ("normal", "tangent", "binormal"):
        assert _unit_error(f[name]) < 1e-6, name
    # J ≥ (1 − Σ Q|k|A)², the no-loop bound; Σ Q|k|A = q by construction of from_spectrum.
    assert w.steepness_sum <= q + 1e-12
    assert np.min(f["jacobian"]) >= (1.0 - w.steepness_sum) ** 2 - 1e-9
    if w.steepness_sum < 1.0 - 1e-6:
        assert np.min(f["jacobian"]) > 0
