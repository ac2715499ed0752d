"""The allowed range and the default of every setting the engine validates: one table, read by
the core's checks and by the Blender properties (their hard limits and defaults), so the two
cannot disagree. Soft limits are only the UI's slider span.

The shading entries (water colour, roughness, absorption) are checked by no core code, but the
water material's node group and the object settings both take their defaults from here.
"""

import dataclasses
import math
import numbers


@dataclasses.dataclass(frozen=True)
class Range:
    low: float
    high: float
    default: object
    integer: bool = False
    low_open: bool = False
    soft_low: float | None = None
    soft_high: float | None = None


RANGES = {
    # OceanParams
    "wind_speed": Range(0.0, 60.0, 10.0, soft_high=35.0),
    "wind_direction": Range(
        -4.0 * math.pi, 4.0 * math.pi, 0.0, soft_low=-2.0 * math.pi, soft_high=2.0 * math.pi
    ),
    "fetch": Range(1.0, 1e7, 100e3, soft_high=1e6),
    # The default is the depth offered when finite depth is switched on; OceanParams' own
    # default is deep water (inf).
    "depth": Range(0.1, math.inf, 20.0, soft_high=1e4),
    "swell": Range(0.0, 1.0, 0.0),
    "tile_size": Range(0.01, 1e5, 200.0, soft_low=1.0, soft_high=1e4),
    "choppiness": Range(0.0, 10.0, 1.0, soft_high=4.0),
    "resolution": Range(16, 4096, 256, integer=True),
    # 2**31 − 1: Blender's IntProperty is a signed 32-bit integer.
    "seed": Range(0, 2**31 - 1, 0, integer=True),
    # seconds of ocean time after which the sea repeats; 0 = off (core.loop)
    "loop_period": Range(0.0, 1e6, 0.0, soft_high=600.0),
    # Gerstner sets and level of detail
    "wave_count": Range(1, 4096, 64, integer=True, soft_high=1024),
    "steepness": Range(0.0, 1.0, 0.6),
    "tolerance": Range(0.0, 1.0, 0.01, low_open=True, soft_low=0.001, soft_high=0.5),
    # cascades and the horizon surface (models.CascadeModel, core.horizon)
    "cascade_count": Range(1, 4, 3, integer=True),
    "cascade_size": Range(0.0, 1e5, 0.0, soft_high=1e4),  # largest tile (m); 0 = from the spectrum
    "horizon_distance": Range(100.0, 1e6, 200e3, soft_high=500e3),  # user cap on the reach (m)
    # foam
    "foam_threshold": Range(-1.0, 2.0, 0.87),
    "foam_softness": Range(0.0, 2.0, 0.3, low_open=True),
    "foam_decay_time": Range(0.0, 600.0, 2.0, soft_high=60.0),
    # caustics
    "floor_depth": Range(0.01, 1000.0, 3.0),
    # shading
    "water_color": Range(0.0, 1.0, (0.02, 0.12, 0.16)),
    "roughness": Range(0.0, 1.0, 0.05),
    "absorption_distance": Range(0.01, 1000.0, 8.0),
}


def check_number(name, value, low, high, integer=False, low_open=False, allow_inf=None):
    """`value` as a float (int with integer=True) within [low, high] ((low, high] with
    low_open), or ValueError naming the parameter, the value and the range. Infinity passes
    where `high` is infinite unless allow_inf=False."""
    if allow_inf is None:
        allow_inf = high == math.inf
    spec = "" if integer else "g"
    close = ")" if high == math.inf and not allow_inf else "]"
    allowed = f"{'(' if low_open else '['}{low:{spec}}, {high:{spec}}{close}"
    kind = numbers.Integral if integer else numbers.Real
    if isinstance(value, bool) or not isinstance(value, kind):
        what = "an integer" if integer else "a number"
        raise ValueError(f"{name} = {value!r} must be {what} in {allowed}")
    value = int(value) if integer else float(value)
    finite_ok = math.isfinite(value) or (value == math.inf and allow_inf)
    inside = (low < value if low_open else low <= value) and value <= high
    if not (finite_ok and inside):
        raise ValueError(f"{name} = {value!r} is outside the allowed range {allowed}")
    return value


def check_positive(name, value):
    """A finite number > 0, as a float."""
    return check_number(name, value, 0.0, math.inf, low_open=True, allow_inf=False)


def check(key, value, name=None):
    """`value` checked against RANGES[key] (see check_number); errors call it `name` (default
    `key`), the name the caller knows it by."""
    r = RANGES[key]
    return check_number(name or key, value, r.low, r.high, r.integer, r.low_open)


def default(name):
    return RANGES[name].default
