"""Speed of this tree's core against the core at BASELINE (before issue 5's changes), same run.

The baseline modules are read with `git show` (nothing in the work tree changes) and loaded
under private names inside the ocean_gerstner.core package, so their relative imports resolve
to the same spectra/modes/phase modules as ours.
"""

import subprocess
import sys
import types

import numpy as np

from ocean_gerstner.core import FFTOcean, GridSampler

from .common import ROOT, interleaved_ms, sea

BASELINE = "3ada8f4ea96063cd9c27b2ee8380d6656dc67f46"
FIELDS = ("displacement", "normal", "jacobian")


def _baseline(module):
    path = f"addon/ocean_gerstner/core/{module}.py"
    source = subprocess.run(
        ["git", "-C", str(ROOT), "show", f"{BASELINE}:{path}"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    name = f"ocean_gerstner.core._baseline_{module}"
    mod = types.ModuleType(name)
    mod.__package__ = "ocean_gerstner.core"
    sys.modules[name] = mod
    exec(compile(source, f"{BASELINE[:7]}:{path}", "exec"), mod.__dict__)
    return mod


def run(log=print, quick=False):
    old_fft, old_sampling = _baseline("fft_ocean"), _baseline("sampling")
    rows = []
    for n in (64, 128, 256, 512, 1024):
        p = sea(resolution=n)
        old, new, serial = old_fft.FFTOcean(p), FFTOcean(p), FFTOcean(p)
        serial._threaded = False  # the same code on one thread: what the second core adds
        a, b = old.evaluate(5.0, FIELDS), new.evaluate(5.0, FIELDS)
        diff = max(float(np.max(np.abs(a[k] - b[k]))) for k in FIELDS)
        repeats = 3 if quick else max(5, min(25, int(3e6 / n**2)))
        t = interleaved_ms(
            {
                "old": lambda i, o=old: o.evaluate(i / 24, FIELDS, np.float32),
                "new": lambda i, o=new: o.evaluate(i / 24, FIELDS, np.float32),
                "serial": lambda i, o=serial: o.evaluate(i / 24, FIELDS, np.float32),
            },
            repeats,
        )
        axis = np.linspace(-0.5 * p.tile_size, 0.5 * p.tile_size, n + 1)
        x, y = np.meshgrid(axis, axis, indexing="ij")
        pts = np.stack([x.ravel(), y.ravel()], axis=1)
        s_old = old_sampling.GridSampler(pts, p.tile_size, n)
        s_new = GridSampler(pts, p.tile_size, n)
        field = b["normal"].astype(np.float32)
        same = np.array_equal(s_old(field), s_new(field))
        ts = interleaved_ms(
            {"old": lambda i, s=s_old, f=field: s(f), "new": lambda i, s=s_new, f=field: s(f)},
            repeats * 2,
        )
        rows.append(
            {
                "n": n,
                "old_ms": t["old"],
                "new_ms": t["new"],
                "serial_ms": t["serial"],
                "max_diff": diff,
                "gather_old_ms": ts["old"],
                "gather_new_ms": ts["new"],
                "gather_same": same,
            }
        )
        log(
            f"  core N={n}: evaluate {t['old']:.2f} -> {t['new']:.2f} ms, "
            f"gather {ts['old']:.3f} -> {ts['new']:.3f} ms"
        )
    return rows
