"""The engine computes only what is consumed: FFTOcean transforms only the spectral fields the
requested outputs need, builds h̃0 once per ocean, and WaveSet skips what it is not asked for.

numpy's inverse FFTs are wrapped and every transform's output is identified against the real
fields Σ m(k)·h̃(k,t)·e^{ik·x}, computed here for the multipliers m written out from their
definitions. Outputs, not inputs: the engine may pack two fields into one complex transform
(real and imaginary parts), transpose, or split a 2-D transform into 1-D passes."""

import threading

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, dispersion, gerstner, modes, spectra

T = 4.2
_INVERSE_FFTS = ("ifft", "ifft2", "ifftn", "irfft", "irfft2", "irfftn")


def _reference_fields(ocean, t):
    """The eight real fields an output may need (D = i k̂ h̃; derivatives multiply by i k)."""
    kx, ky, *_ = (np.asarray(a) for a in ocean.modes)
    k = np.hypot(kx, ky)
    inv_k = np.where(k > 0, 1.0 / np.where(k > 0, k, 1.0), 0.0)
    ht = ocean.spectrum(t)
    spectra_ = {
        "h": ht,
        "dx": 1j * kx * inv_k * ht,
        "dy": 1j * ky * inv_k * ht,
        "h_x": 1j * kx * ht,
        "h_y": 1j * ky * ht,
        "dx_x": -kx * kx * inv_k * ht,
        "dy_y": -ky * ky * inv_k * ht,
        "dx_y": -kx * ky * inv_k * ht,
    }
    n = ocean.resolution
    return {name: np.fft.irfft2(c, s=(n, n), norm="forward") for name, c in spectra_.items()}


class _TransformLog:
    """Wraps numpy's inverse FFTs and keeps the output of each outermost call."""

    def __init__(self, monkeypatch):
        self.outputs = []
        self._local = threading.local()  # the engine may transform on worker threads
        for name in _INVERSE_FFTS:
            monkeypatch.setattr(np.fft, name, self._wrap(getattr(np.fft, name)))

    def _wrap(self, fn):
        def wrapped(*args, **kwargs):
            depth = getattr(self._local, "depth", 0)
            self._local.depth = depth + 1
            try:
                result = fn(*args, **kwargs)
            finally:
                self._local.depth = depth
            if depth == 0:
                self.outputs.append(result)
            return result

        return wrapped

    def fields(self, references):
        """Names of the reference fields found among the outputs (any stacked N×N slice, its
        real or imaginary part, as is or transposed); 1-D passes of a split transform match
        nothing."""
        found = []
        for out in self.outputs:
            if out.ndim < 2:
                continue
            for piece in out.reshape((-1,) + out.shape[-2:]):
                parts = [piece.real, piece.imag] if np.iscomplexobj(piece) else [piece]
                found += [
                    name
                    for part in parts
                    for name, ref in references.items()
                    if _same_field(part, ref)
                ]
        return found


def _same_field(part, ref):
    if part.shape != ref.shape:
        return False
    atol = 1e-9 * np.abs(ref).max()
    return any(np.allclose(v, ref, rtol=0, atol=atol) for v in (part, part.T))


@pytest.mark.parametrize(
    ("fields", "chop", "expected"),
    [
        (("displacement",), 0.0, {"h"}),
        (("displacement",), 1.0, {"h", "dx", "dy"}),
        (("normal",), 0.0, {"h_x", "h_y"}),
        (("normal",), 1.0, {"h_x", "h_y", "dx_x", "dy_y", "dx_y"}),
        (("jacobian",), 0.0, set()),  # J = 1 without horizontal displacement: nothing to transform
        (("jacobian",), 1.0, {"dx_x", "dy_y", "dx_y"}),
        (("displacement", "jacobian"), 0.0, {"h"}),
        (
            ("displacement", "normal", "jacobian"),
            1.3,
            {"h", "dx", "dy", "h_x", "h_y", "dx_x", "dy_y", "dx_y"},
        ),
    ],
)
def test_fft_transforms_only_the_fields_the_outputs_need(monkeypatch, fields, chop, expected):
    ocean = FFTOcean(OceanParams(resolution=32, tile_size=60.0, choppiness=chop, seed=4))
    references = _reference_fields(ocean, T)
    log = _TransformLog(monkeypatch)
    out = ocean.evaluate(T, fields)
    assert set(out) == set(fields)
    if not expected:
        assert log.outputs == []
    assert sorted(log.fields(references)) == sorted(expected)  # each needed one once, no other


def test_h0_and_dispersion_are_computed_once_per_ocean(monkeypatch):
    calls = {"wavevector_spectrum": 0, "gaussian_pairs": 0, "angular_frequency": 0}

    def counting(module, name):
        fn = getattr(module, name)

        def wrapped(*args, **kwargs):
            calls[name] += 1
            return fn(*args, **kwargs)

        monkeypatch.setattr(module, name, wrapped)

    counting(spectra, "wavevector_spectrum")
    counting(modes, "gaussian_pairs")
    counting(dispersion, "angular_frequency")
    ocean = FFTOcean(OceanParams(resolution=32, tile_size=60.0, seed=4))
    built = dict(calls)
    assert built["wavevector_spectrum"] > 0 and built["gaussian_pairs"] > 0  # the wraps see it
    for t in (0.0, 1.0, 2.5, 1e5):
        ocean.evaluate(t)
    ocean.sample(np.array([[1.3, 2.7], [40.0, -3.0]]), 3.0)
    assert calls == built


def test_gerstner_computes_normals_only_when_asked(monkeypatch):
    count = {"unit_vectors": 0}
    real = gerstner.unit_vectors

    def wrapped(*args, **kwargs):
        count["unit_vectors"] += 1
        return real(*args, **kwargs)

    monkeypatch.setattr(gerstner, "unit_vectors", wrapped)
    w = WaveSet.from_spectrum(OceanParams(), 16)
    pts = np.random.default_rng(0).uniform(0, 50, (100, 2))
    w.evaluate(pts, T, ("displacement", "jacobian"))
    assert count["unit_vectors"] == 0
    w.evaluate(pts, T, ("normal",))
    assert count["unit_vectors"] == 1  # one block of points, one normalisation
