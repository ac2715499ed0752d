"""The Blender properties and the core accept the same values: every property with an entry in
core.ranges has that entry's hard limits and default, and the core accepts exactly the values
between those limits."""

import dataclasses
import math

import numpy as np
import pytest

pytestmark = pytest.mark.blender

FLT_MAX = float(np.finfo(np.float32).max)


def _properties():
    from ocean_gerstner.blender.properties import OceanSettings

    return OceanSettings.bl_rna.properties


def test_every_ranged_property_has_the_core_limits_and_default(addon):
    from ocean_gerstner.core.ranges import RANGES

    props = _properties()
    checked = []
    for name, r in RANGES.items():
        if name not in props or props[name].type == "ENUM":
            continue  # a core-only setting (foam softness), or the FFT sizes (test below)
        p = props[name]
        assert p.hard_min == pytest.approx(r.low, rel=1e-6), name
        assert p.hard_max == pytest.approx(r.high if r.high != math.inf else FLT_MAX, rel=1e-6)
        default = tuple(p.default_array) if p.array_length else p.default
        assert default == pytest.approx(r.default, rel=1e-6), name
        if r.soft_low is not None:
            assert p.soft_min == pytest.approx(r.soft_low, rel=1e-6), name
        if r.soft_high is not None:
            assert p.soft_max == pytest.approx(r.soft_high, rel=1e-6), name
        checked.append(name)
    print(f"{len(checked)} properties match core.ranges: {', '.join(checked)}")
    # Every engine setting of OceanParams except the FFT resolution enum is a ranged property.
    from ocean_gerstner.core import OceanParams, params

    numeric = {f.name for f in dataclasses.fields(OceanParams)} - set(params.CHOICES)
    assert numeric - {"resolution"} <= set(checked)


def test_the_core_accepts_exactly_the_range_of_each_ocean_parameter(addon):
    from ocean_gerstner.core import OceanParams
    from ocean_gerstner.core.ranges import RANGES

    for f in dataclasses.fields(OceanParams):
        if f.name not in RANGES or f.name == "resolution":
            continue
        r = RANGES[f.name]
        step = 1 if r.integer else max(abs(r.low), abs(r.high), 1.0) * 1e-6
        for value in (r.low, r.high):
            if math.isfinite(value):
                OceanParams(**{f.name: value})
        with pytest.raises(ValueError, match=f"{f.name} = "):
            OceanParams(**{f.name: r.low - step})
        if math.isfinite(r.high):
            with pytest.raises(ValueError, match=f"{f.name} = "):
                OceanParams(**{f.name: r.high + step})


def test_core_defaults_are_the_table_defaults(addon):
    from ocean_gerstner.core import OceanParams, foam
    from ocean_gerstner.core.ranges import RANGES

    p = OceanParams()
    for f in dataclasses.fields(OceanParams):
        if f.name in RANGES and f.name != "depth":  # deep water unless finite depth is on
            assert getattr(p, f.name) == RANGES[f.name].default, f.name
    assert p.depth == math.inf
    history = foam.FoamHistory(lambda t: np.ones(1))
    assert (history.threshold, history.softness, history.decay_time) == (
        RANGES["foam_threshold"].default,
        RANGES["foam_softness"].default,
        RANGES["foam_decay_time"].default,
    )


def test_every_fft_resolution_offered_is_one_the_core_takes(addon):
    from ocean_gerstner.core import OceanParams

    props = _properties()
    for name in ("resolution", "render_resolution"):
        for item in props[name].enum_items:
            assert OceanParams(resolution=int(item.identifier)).resolution == int(item.identifier)


def test_the_choice_enums_offer_the_core_choices(addon):
    from ocean_gerstner.core import params

    props = _properties()
    for name, choices in params.CHOICES.items():
        assert tuple(i.identifier for i in props[name].enum_items) == tuple(choices), name


def test_the_model_enum_is_the_registry(addon):
    from ocean_gerstner.core import models

    items = _properties()["model"].enum_items
    assert tuple(i.identifier for i in items) == models.names()
