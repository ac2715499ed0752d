"""The horizon mesh (core.horizon) and the cascade model behind the model interface."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import OceanParams, cascades, horizon, models


def _edges(layout):
    loops, starts, sizes = layout.faces()
    count = {}
    for s, n in zip(starts, sizes, strict=True):
        f = loops[s : s + n]
        for a, b in zip(f, np.roll(f, -1), strict=True):
            key = (min(a, b), max(a, b))
            count[key] = count.get(key, 0) + 1
    return count, starts.size


@pytest.mark.parametrize("h0, outer", [(0.64, 1e3), (0.05, 20e3), (3.0, 1e6)])
def test_one_connected_disc_without_cracks(h0, outer):
    """Every edge is shared by two faces except the rim's, which all lie on the outer ring,
    and V − E + F = 1 (a disc): no T-junction, hole or crack anywhere."""
    layout = horizon.Layout(h0, outer)
    count, faces = _edges(layout)
    assert set(count.values()) <= {1, 2}
    rim = {v for e, n in count.items() if n == 1 for v in e}
    first_outer = 1 + (layout.radii.size - 1) * layout.segments
    assert rim == set(range(first_outer, layout.vertex_count))
    assert layout.vertex_count - len(count) + faces == 1


def test_faces_never_fold_wherever_the_viewpoint_is():
    """Each ring snaps on its own lattice: the shifted rings still make counter-clockwise
    faces (positive area seen from +Z) for any viewpoint."""
    layout = horizon.Layout(0.64, 30e3)
    loops, starts, sizes = layout.faces()
    rng = np.random.default_rng(1)
    for eye in rng.uniform(-5e3, 5e3, size=(20, 2)):
        xy = layout.rest_xy(eye)
        for n in (3, 4):
            sel = starts[sizes == n]
            idx = loops[sel[:, None] + np.arange(n)]
            p = xy[idx]
            area = 0.5 * np.sum(
                p[:, :, 0] * np.roll(p[:, :, 1], -1, 1) - np.roll(p[:, :, 0], -1, 1) * p[:, :, 1],
                axis=1,
            )
            assert area.min() > 0


def test_vertex_count_is_bounded_and_barely_grows_with_the_extent():
    for h0 in (0.01, 0.64, 10.0):
        counts = [horizon.Layout(h0, r).vertex_count for r in (1e3, 20e3, 1e6)]
        assert max(counts) < 100_000
        # 1 km → 20 km → 1000 km: a few far rings (beyond FAR_RADIUS rings grow like r²)
        assert counts[1] - counts[0] <= 16 * horizon.SEGMENTS
        assert counts[2] - counts[1] <= 4 * horizon.SEGMENTS


@pytest.mark.parametrize("height", [0.0, 0.5, 2.0, 40.0, 300.0, 3000.0])
def test_reach_goes_past_the_horizon(height):
    """The geometric horizon from height h is sqrt(2Rh + h²) ≈ sqrt(2Rh) (R = 6371 km)."""
    r = horizon.reach(height, 1e7)
    assert r >= 20e3
    assert r >= math.sqrt(2 * 6.371e6 * height + height**2)
    assert horizon.reach(height, 5e3) == 5e3  # the user's cap wins
    layout = horizon.Layout(0.64, r)
    assert layout.radii[-1] == pytest.approx(r)


def test_a_ring_does_not_move_while_the_camera_stays_in_its_snap_cell():
    layout = horizon.Layout(0.64, 20e3)
    m = layout.segments
    rng = np.random.default_rng(2)
    for ring in (0, 50, 120, layout.radii.size - 1):
        step = layout.snap[ring]
        centre = np.array([37.0, -12.0]) // step * step  # a lattice point of this ring
        before = layout.rest_xy(centre)[1 + ring * m : 1 + (ring + 1) * m]
        for d in rng.uniform(-0.49, 0.49, size=(5, 2)) * step:
            after = layout.rest_xy(centre + d)[1 + ring * m : 1 + (ring + 1) * m]
            np.testing.assert_array_equal(before, after)
        moved = layout.rest_xy(centre + [0.6 * step, 0.0])[1 + ring * m : 1 + (ring + 1) * m]
        np.testing.assert_allclose(moved - before, [[step, 0.0]] * m, atol=1e-6 * step)


def test_masks_skip_exactly_what_visible_cascades_skips():
    ocean = cascades.CascadeOcean(OceanParams(wind_speed=10.0))
    spacing = np.geomspace(0.01, 5e3, 400)
    masks = horizon.cascade_masks(ocean.bands, spacing)
    for s, m in zip(spacing, masks.T, strict=True):
        shown = set(cascades.visible_cascades(ocean.bands, s))
        assert {c for c in range(ocean.count) if m[c] > 0} <= shown
        assert {c for c in range(ocean.count) if m[c] >= 1} >= {0}


def test_the_cascade_model_is_registered_and_refuses_bad_settings():
    cls = models.get("CASCADES")
    assert cls.label == "FFT Cascades" and cls.textured
    assert {"cascade_count", "cascade_size"} <= cls.settings
    p = OceanParams(wind_speed=10.0, resolution=128)
    for kwargs, field in (
        ({"cascade_count": 5}, "cascade_count = 5"),
        ({"cascade_count": 0}, "cascade_count = 0"),
        ({"cascade_size": -1.0}, "cascade_size = -1.0"),
        ({"cascade_size": 0.005}, "cascade_size = 0.005"),
    ):
        with pytest.raises(ValueError, match=field) as info:
            cls.choose_detail(p, 1.0, 64, None, **kwargs)
        assert "range" in str(info.value)
    detail = cls.choose_detail(p, 1.0, 64, None, cascade_count=2, cascade_size=500.0)
    assert cls(detail, 0.0).ocean.sizes[0] == 500.0


def test_the_cascade_model_evaluates_the_summed_sea_at_points():
    """The model's CPU path is the core's sampler: same fields as CascadeOcean.sample (exact
    sums, a second method, agree with its bilinear gathers to the grid's error)."""
    p = OceanParams(wind_speed=8.0, resolution=128)
    cls = models.get("CASCADES")
    model = cls(cls.choose_detail(p, 0.05, 64, None, cascade_count=3, cascade_size=0.0), 0.0)
    pts = np.random.default_rng(3).uniform(-300, 300, size=(200, 2))
    out = model.evaluate(model.prepare(pts), 4.0)
    exact = model.ocean.sample(pts, 4.0, ("displacement",), interpolation="exact")
    hs = 4.0 * np.std(exact["displacement"][:, 2])
    err = np.abs(out["displacement"] - exact["displacement"]).max()
    assert err < 0.05 * hs
    assert np.allclose(np.linalg.norm(out["normal"], axis=1), 1.0, atol=1e-5)
