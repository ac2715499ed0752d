"""OceanParams: the validated, immutable description of one ocean (presets store it as a dict)."""

import dataclasses
import math
import numbers

from .spectra import JONSWAP_NORMALISATIONS
from .spreading import SPREADINGS

SPECTRA = ("phillips", "pierson_moskowitz", "jonswap", "tma")
MIN_RESOLUTION = 16
MAX_RESOLUTION = 4096

# (low, high) inclusive bounds of the float fields, in SI units; None = unbounded on that side.
_FLOAT_RANGES = {
    "wind_speed": (0.0, 60.0),
    "wind_direction": (-4.0 * math.pi, 4.0 * math.pi),
    "fetch": (1.0, 1e7),
    "depth": (0.1, math.inf),
    "swell": (0.0, 1.0),
    "tile_size": (0.01, 1e5),
    "choppiness": (0.0, 10.0),
}
_INT_RANGES = {"resolution": (MIN_RESOLUTION, MAX_RESOLUTION), "seed": (0, 2**32 - 1)}
_CHOICES = {
    "spectrum": SPECTRA,
    "spreading": SPREADINGS,
    "jonswap_normalisation": JONSWAP_NORMALISATIONS,
}


def _check_float(name, value):
    low, high = _FLOAT_RANGES[name]
    allowed = f"[{low:g}, {high:g}]"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} = {value!r} must be a number in {allowed}")
    value = float(value)
    finite_ok = math.isfinite(value) or (name == "depth" and value == math.inf)
    if not finite_ok or not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is outside the allowed range {allowed}")
    return value


def _check_int(name, value):
    low, high = _INT_RANGES[name]
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise ValueError(f"{name} = {value!r} must be an integer in [{low}, {high}]")
    value = int(value)
    if not low <= value <= high:
        raise ValueError(f"{name} = {value!r} is outside the allowed range [{low}, {high}]")
    if name == "resolution" and value % 2:
        raise ValueError(f"resolution = {value} must be even, in [{low}, {high}]")
    return value


def _check_choice(name, value):
    if value not in _CHOICES[name]:
        raise ValueError(f"{name} = {value!r} is not one of {', '.join(_CHOICES[name])}")
    return value


@dataclasses.dataclass(frozen=True)
class OceanParams:
    """One ocean. SI units: m/s for U10 `wind_speed`, radians for `wind_direction` (the direction
    the wind blows towards, 0 = +x, counter-clockwise), metres for `fetch`, `depth` (inf = deep)
    and `tile_size` (the FFT tile's side). `resolution` is the FFT grid's side (even, 16..4096),
    `choppiness` the horizontal displacement factor λ, `swell` 0..1 narrows the spreading."""

    spectrum: str = "jonswap"
    wind_speed: float = 10.0
    wind_direction: float = 0.0
    fetch: float = 100e3
    depth: float = math.inf
    spreading: str = "hasselmann"
    swell: float = 0.0
    tile_size: float = 200.0
    resolution: int = 256
    choppiness: float = 1.0
    seed: int = 0
    # JONSWAP's (and TMA's) energy: the measured energy–fetch law, or the α fit (spectra.py).
    jonswap_normalisation: str = "energy_law"

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name in _FLOAT_RANGES:
                value = _check_float(f.name, value)
            elif f.name in _INT_RANGES:
                value = _check_int(f.name, value)
            else:
                value = _check_choice(f.name, value)
            object.__setattr__(self, f.name, value)  # normalised type (e.g. int → float)

    def to_dict(self):
        """Plain JSON-ready dict; infinite depth is stored as the string "inf"."""
        d = dataclasses.asdict(self)
        if math.isinf(d["depth"]):
            d["depth"] = "inf"
        return d

    @classmethod
    def from_dict(cls, data):
        """Inverse of to_dict(). Unknown keys are refused (a typo must not pass silently);
        missing keys take the defaults."""
        if not isinstance(data, dict):
            raise ValueError(f"ocean parameters must be a mapping, got {type(data).__name__}")
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - names)
        if unknown:
            raise ValueError(
                f"unknown ocean parameter(s) {', '.join(unknown)}; known: "
                f"{', '.join(sorted(names))}"
            )
        data = dict(data)
        if data.get("depth") in ("inf", "Infinity", "infinity"):
            data["depth"] = math.inf
        return cls(**data)
