"""The shipped presets' seas, read from their JSON files (no Blender): every FFT tile spans at
least four peak wavelengths (a tile that holds fewer repeats its largest waves visibly and starves
the peak of modes), and the peak period and wavelength a description states are the spectrum's."""

import json
import math
import pathlib
import re

import pytest

import ocean_gerstner
from ocean_gerstner.core import OceanParams, dispersion, spectra

PRESETS = pathlib.Path(ocean_gerstner.__file__).parent / "presets"
NAMES = sorted(p.stem for p in PRESETS.glob("*.json"))


def _load(name):
    return json.loads((PRESETS / f"{name}.json").read_text())


def _sea(name):
    """OceanParams of a preset with a spectrum (as the add-on builds them), or None."""
    v = _load(name)["settings"]
    if v.get("model") == "SEED_REPORT":
        return None
    return OceanParams(
        spectrum=v["spectrum"],
        wind_speed=v["wind_speed"],
        fetch=v["fetch"],
        depth=v["depth"] if v["use_finite_depth"] else math.inf,
        spreading=v["spreading"],
        swell=v["swell"],
        tile_size=v["tile_size"],
    )


def _peak(p):
    """(Tp in s, peak wavelength in m, finite depth honoured)."""
    wp = spectra.peak_frequency(p)
    return 2 * math.pi / wp, 2 * math.pi / float(dispersion.wavenumber(wp, p.depth))


def test_only_the_report_preset_has_no_spectrum():
    assert [n for n in NAMES if _sea(n) is None] == ["seed_report"]


@pytest.mark.parametrize("name", [n for n in NAMES if n != "seed_report"])
def test_tile_spans_four_peak_wavelengths(name):
    p = _sea(name)
    tp, wavelength = _peak(p)
    print(f"{name}: Tp {tp:.2f} s, peak wavelength {wavelength:.1f} m, tile {p.tile_size:g} m")
    assert p.tile_size >= 4 * wavelength


@pytest.mark.parametrize("name", [n for n in NAMES if n != "seed_report"])
def test_stated_peak_period_and_wavelength_are_the_spectrums(name):
    text = _load(name)["description"]
    tp, wavelength = _peak(_sea(name))
    stated = re.search(r"peak period ([0-9.]+) s", text)
    if stated:
        assert float(stated[1]) == pytest.approx(tp, rel=0.05)
    stated = re.search(r"([0-9.]+) m long|wavelength about ([0-9.]+) m", text)
    if stated:
        assert float(stated[1] or stated[2]) == pytest.approx(wavelength, rel=0.1)
