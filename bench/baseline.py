"""Per-frame update of this tree against an earlier revision, in the same run: the baseline's
add-on is extracted with `git archive` and both are timed in alternating fresh processes (same
operator call, same frames), so load from other processes falls on both alike.

    python -m bench.baseline --before 3e49626      # prints a markdown table
"""

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tarfile
import tempfile

import numpy as np

from .common import ROOT

# (vertices per side, FFT resolution typed): on the FFT nodes, and a vertex count typed off them.
CASES = ((65, 64), (257, 256), (256, 256), (1025, 1024))
FRAMES = {65: 40, 257: 20, 256: 20, 1025: 6}

# Runs in a fresh process with PYTHONPATH at one tree's addon/: only the public operator API.
_WORKER = r"""
import json, sys, time
import bpy
import ocean_gerstner
bpy.ops.wm.read_factory_settings(use_empty=True)
ocean_gerstner.register()
out = {}
for v, n, frames, foam in json.loads(sys.argv[1]):
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.ocean_gerstner.add(model="FFT", preset="moderate_sea", size=200.0, tile_size=200.0,
                               vertex_resolution=v, resolution=str(n), foam_enabled=foam,
                               add_camera=False, add_sun=False, add_sky=False,
                               add_horizon=False)
    scene = bpy.context.scene
    for f in range(1, 4):
        scene.frame_set(f)
    samples = []
    for f in range(4, 4 + frames):
        start = time.perf_counter()
        scene.frame_set(f)
        samples.append(1e3 * (time.perf_counter() - start))
    out[f"{v} {n} {foam}"] = samples
ocean_gerstner.unregister()
print("RESULT " + json.dumps(out))
"""


def _extract(revision, into):
    """The baseline revision's addon/ folder, extracted under `into`; returns its path."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", revision, "addon"],
        check=True,
        capture_output=True,
    ).stdout
    path = pathlib.Path(into) / "tree.tar"
    path.write_bytes(archive)
    with tarfile.open(path) as tar:
        tar.extractall(into, filter="data")
    return pathlib.Path(into) / "addon"


def _time(addon_dir, jobs):
    env = dict(os.environ, PYTHONPATH=str(addon_dir))
    done = subprocess.run(
        [sys.executable, "-c", _WORKER, json.dumps(jobs)],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
        check=True,
    )
    line = next(x for x in done.stdout.splitlines() if x.startswith("RESULT "))
    return json.loads(line[len("RESULT ") :])


def run(before, rounds=3, quick=False, log=print):
    """[{vertices, n, foam, before_ms, after_ms}] medians over `rounds` alternating processes
    each."""
    jobs = [
        (v, n, max(3, FRAMES[v] // (4 if quick else 1)), foam) for v, n in CASES for foam in (0, 1)
    ]
    samples = {"before": {}, "after": {}}
    with tempfile.TemporaryDirectory() as tmp:
        trees = {"before": _extract(before, tmp), "after": ROOT / "addon"}
        for r in range(1 if quick else rounds):
            for which in ("before", "after") if r % 2 == 0 else ("after", "before"):
                for key, values in _time(trees[which], jobs).items():
                    samples[which].setdefault(key, []).extend(values)
                log(f"  round {r + 1}: {which} done")
    rows = []
    for v, n, _, foam in jobs:
        key = f"{v} {n} {foam}"
        b, a = (float(np.median(samples[w][key])) for w in ("before", "after"))
        rows.append({"vertices": v, "n": n, "foam": bool(foam), "before_ms": b, "after_ms": a})
    return rows


def table(rows, before):
    lines = [
        f"| vertices, FFT | foam | before ({before}) ms | after ms | after / before |",
        "| --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        ratio = r["after_ms"] / r["before_ms"]
        lines.append(
            f"| {r.get('vertices', r['n'] + 1)}², {r['n']} | {'on' if r['foam'] else 'off'} | "
            f"{r['before_ms']:.2f} | "
            f"{r['after_ms']:.2f} | {ratio:.2f} |"
        )
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--before", required=True, help="git revision to compare against")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args(argv)
    print(table(run(args.before, args.rounds), args.before))


if __name__ == "__main__":
    main()
