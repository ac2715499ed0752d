"""OceanParams: the validated, immutable description of one ocean (presets store it as a dict)."""

import dataclasses
import math

from . import ranges
from .spectra import JONSWAP_NORMALISATIONS
from .spreading import SPREADINGS

SPECTRA = ("phillips", "pierson_moskowitz", "jonswap", "tma")
MIN_RESOLUTION = ranges.RANGES["resolution"].low
MAX_RESOLUTION = ranges.RANGES["resolution"].high
CHOICES = {
    "spectrum": SPECTRA,
    "spreading": SPREADINGS,
    "jonswap_normalisation": JONSWAP_NORMALISATIONS,
}


def check_resolution(value, name="resolution"):
    """An even FFT resolution in [16, 4096]."""
    value = ranges.check_number(name, value, MIN_RESOLUTION, MAX_RESOLUTION, integer=True)
    if value % 2:
        raise ValueError(
            f"{name} = {value} must be an even integer in [{MIN_RESOLUTION}, {MAX_RESOLUTION}]"
        )
    return value


def _check_choice(name, value):
    if value not in CHOICES[name]:
        raise ValueError(f"{name} = {value!r} is not one of {', '.join(CHOICES[name])}")
    return value


@dataclasses.dataclass(frozen=True)
class OceanParams:
    """One ocean. SI units: m/s for U10 `wind_speed`, radians for `wind_direction` (the direction
    the wind blows towards, 0 = +x, counter-clockwise), metres for `fetch`, `depth` (inf = deep)
    and `tile_size` (the FFT tile's side). `resolution` is the FFT grid's side (even, 16..4096),
    `choppiness` the horizontal displacement factor λ, `swell` 0..1 narrows the spreading."""

    spectrum: str = "jonswap"
    wind_speed: float = ranges.default("wind_speed")
    wind_direction: float = ranges.default("wind_direction")
    fetch: float = ranges.default("fetch")
    depth: float = math.inf
    spreading: str = "hasselmann"
    swell: float = ranges.default("swell")
    tile_size: float = ranges.default("tile_size")
    resolution: int = ranges.default("resolution")
    choppiness: float = ranges.default("choppiness")
    seed: int = ranges.default("seed")
    # JONSWAP's (and TMA's) energy: the measured energy–fetch law, or the α fit (spectra.py).
    jonswap_normalisation: str = "energy_law"
    # Seconds after which the sea repeats exactly (frequencies quantised, core.loop); 0 = off.
    loop_period: float = ranges.default("loop_period")

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "resolution":
                value = check_resolution(value)
            elif f.name in CHOICES:
                value = _check_choice(f.name, value)
            else:
                value = ranges.check(f.name, value)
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
