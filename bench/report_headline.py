"""The report's headline figure beside ours: its 900-vertex, four-wave Gerstner scene took 58.9 ms
a frame on average for its whole application (an OpenGL window of 800 × 600) on a 2013 laptop
(i7 2.8 GHz, Intel Iris integrated GPU). Ours, on this machine, for the seed_report preset (the
same 900 vertices and four waves): the per-frame update (`scene.frame_set`: engine and mesh
write, no drawing) and a whole 800 × 600 frame rendered by EEVEE (Mesa's software GL, no GPU)
and by Cycles (CPU), at the samples of the preset gallery (scripts/render_presets.sh, denoised)
and at one sample a pixel, as a rasteriser draws (the report's shading is emitted: one sample
is converged but for anti-aliasing).

    python -m bench.report_headline [--quick]
"""

import argparse
import sys
import time

import numpy as np

from .common import frame_set_ms

REPORT = {
    "vertices": 900,
    "waves": 4,
    "ms": 58.9,
    "size": "800 × 600",
    "hardware": "2013 laptop, i7 2.8 GHz, Intel Iris integrated GPU",
}
SIZE = (800, 600)
# (engine, samples, denoise): the gallery's (scripts/render_presets.sh), then one sample a pixel.
RENDERS = (("EEVEE", 16, True), ("CYCLES", 32, True), ("EEVEE", 1, False), ("CYCLES", 1, False))


def run(log=print, quick=False):
    """Timings of the seed_report scene (builds its own scene; registers the add-on if needed)."""
    import bpy

    from ocean_gerstner import cli

    scene = cli.build_preset_scene("seed_report")
    obj = bpy.data.objects["Ocean"]
    vertices = len(obj.data.vertices)
    update_ms = frame_set_ms(scene, 20 if quick else 240)
    out = {"vertices": vertices, "frame_set_ms": update_ms, "render": []}
    log(f"  seed_report frame_set ({vertices} vertices): {out['frame_set_ms']:.3f} ms")
    repeats = 1 if quick else 3
    for engine, spp, denoise in RENDERS:
        cli.configure(scene, engine, SIZE, spp, denoise=denoise)
        times = []
        for i in range(1 + repeats):  # the first compiles shaders (EEVEE) and kernels: not timed
            scene.frame_set(12 + i)
            start = time.perf_counter()
            bpy.ops.render.render(write_still=False)
            times.append(time.perf_counter() - start)
        row = {"engine": engine, "samples": spp, "denoise": denoise, "first_s": times[0]}
        row["s"] = float(np.median(times[1:]))
        out["render"].append(row)
        log(f"  {engine} 800×600 at {spp} samples: {row['s']:.2f} s (first {times[0]:.1f} s)")
    return out


def table(r):
    """The section's table rows (markdown)."""
    lines = [
        "| | vertices | waves | per-frame update | whole 800 × 600 frame | hardware |",
        "| --- | --- | --- | --- | --- | --- |",
        f"| the report | {REPORT['vertices']} | {REPORT['waves']} | – | {REPORT['ms']} ms "
        f"(whole application, {REPORT['size']} window, average) | {REPORT['hardware']} |",
        f"| ours, update | {r['vertices']} | 4 | {r['frame_set_ms']:.2f} ms (`frame_set`, "
        "median) | – | this machine's CPU |",
    ]
    for row in r["render"]:
        gl = ", Mesa software GL" if row["engine"] == "EEVEE" else ""
        how = f"{row['samples']} sample{'s' if row['samples'] > 1 else ''}"
        how += ", denoised" if row["denoise"] else ""
        lines.append(
            f"| ours, {row['engine'].title()} | {r['vertices']} | 4 | – | "
            f"{row['s']:.2f} s ({how}; first frame {row['first_s']:.1f} s) | "
            f"this CPU{gl} |"
        )
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="few repeats (smoke test)")
    args = parser.parse_args(argv)
    print(table(run(quick=args.quick)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
