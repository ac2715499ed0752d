"""J0 and J1 against their integral representation J_n(x) = (1/π)∫₀^π cos(nθ − x·sin θ) dθ."""

import numpy as np

from ocean_gerstner.core import bessel


def test_j0_j1_match_the_integral_representation():
    x = np.concatenate([np.linspace(-30, 30, 601), np.geomspace(30, 3000, 200)])
    theta = (np.arange(4096) + 0.5) / 4096 * np.pi  # midpoint rule: exact for x < ~4000
    for n, f in ((0, bessel.j0), (1, bessel.j1)):
        ref = np.cos(n * theta[None, :] - x[:, None] * np.sin(theta)[None, :]).mean(axis=1)
        assert np.abs(f(x) - ref).max() < 1e-7
