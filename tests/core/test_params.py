"""OceanParams validation and dict round trip; the memory budget refusal."""

import math

import numpy as np
import pytest

from ocean_gerstner.core import FFTOcean, OceanParams, estimate_memory

BAD_VALUES = [
    ("wind_speed", -1.0, "[0, 60]"),
    ("wind_speed", 61.0, "[0, 60]"),
    ("wind_speed", math.nan, "[0, 60]"),
    ("wind_speed", math.inf, "[0, 60]"),
    ("wind_direction", math.nan, "range"),
    ("fetch", -5.0, "[1, 1e+07]"),
    ("fetch", 0.5, "[1, 1e+07]"),
    ("fetch", math.inf, "[1, 1e+07]"),
    ("depth", 0.0, "[0.1, inf]"),
    ("depth", -3.0, "[0.1, inf]"),
    ("depth", math.nan, "[0.1, inf]"),
    ("depth", -math.inf, "[0.1, inf]"),
    ("swell", 1.5, "[0, 1]"),
    ("swell", -0.1, "[0, 1]"),
    ("tile_size", 0.0, "[0.01, 100000]"),
    ("tile_size", -10.0, "[0.01, 100000]"),
    ("tile_size", math.inf, "[0.01, 100000]"),
    ("choppiness", -0.5, "[0, 10]"),
    ("choppiness", math.nan, "[0, 10]"),
    ("resolution", 255, "even"),
    ("resolution", 8, "[16, 4096]"),
    ("resolution", 8192, "[16, 4096]"),
    ("resolution", 256.0, "integer"),
    ("seed", -1, "[0, 2147483647]"),
    ("seed", 2**31, "[0, 2147483647]"),
    ("spectrum", "gaussian", "phillips, pierson_moskowitz, jonswap, tma"),
    ("spreading", "cos4", "none, cos2s, hasselmann, donelan_banner"),
    ("wind_speed", "10", "number"),
    ("wind_speed", True, "number"),
]


@pytest.mark.parametrize(("field", "value", "allowed"), BAD_VALUES)
def test_bad_value_names_field_value_and_range(field, value, allowed):
    with pytest.raises(ValueError) as err:
        OceanParams(**{field: value})
    msg = str(err.value)
    assert msg.startswith(f"{field} = ")
    assert repr(value) in msg
    assert allowed in msg


def test_infinite_depth_and_extremes_are_accepted():
    p = OceanParams(
        depth=math.inf,
        wind_speed=0.0,
        fetch=1.0,
        tile_size=1e4,
        swell=1.0,
        resolution=16,
        choppiness=10.0,
    )
    assert p.depth == math.inf
    assert OceanParams(wind_speed=60.0, fetch=1e7, depth=0.1, resolution=4096).fetch == 1e7


def test_frozen():
    p = OceanParams()
    with pytest.raises(AttributeError):
        p.wind_speed = 3.0


def test_dict_round_trip_including_infinite_depth():
    for p in (OceanParams(), OceanParams(spectrum="tma", depth=12.5, seed=7, swell=0.3)):
        d = p.to_dict()
        assert all(isinstance(v, (str, int, float)) for v in d.values())
        assert OceanParams.from_dict(d) == p
    assert OceanParams().to_dict()["depth"] == "inf"


def test_from_dict_refuses_unknown_keys_and_bad_values():
    with pytest.raises(ValueError, match="unknown ocean parameter.*wind_sped"):
        OceanParams.from_dict({"wind_sped": 3.0})
    with pytest.raises(ValueError, match="fetch = -1.0"):
        OceanParams.from_dict({"fetch": -1.0})
    with pytest.raises(ValueError, match="mapping"):
        OceanParams.from_dict([1, 2])


def test_memory_budget_refused_before_allocation(monkeypatch):
    p = OceanParams(resolution=2048)
    need = estimate_memory(2048)
    assert need > 64 * 2**20
    allocations = []
    real_empty = np.empty
    monkeypatch.setattr(np, "empty", lambda *a, **k: allocations.append(a) or real_empty(*a, **k))
    with pytest.raises(ValueError) as err:
        FFTOcean(p, memory_budget=64 * 2**20)
    msg = str(err.value)
    assert "resolution = 2048" in msg and "GiB" in msg and f"{need / 2**30:.2f}" in msg
    assert allocations == []


def test_default_budget_refuses_the_largest_grid():
    # 4096² with every field needs more than 4 GiB: refused with the estimate, not an OOM.
    with pytest.raises(ValueError, match=r"resolution = 4096 needs about \d+\.\d+ GiB"):
        FFTOcean(OceanParams(resolution=4096))


def test_estimate_is_at_least_the_arrays_it_must_hold():
    # The output alone: displacement + normal (3 float64 each) and jacobian per node.
    n = 512
    assert estimate_memory(n) >= n * n * 7 * 8
