"""Regenerate bench/results.md and bench/time_vs_error.png: `bash scripts/bench.sh`
(`--quick` for a smoke run with few repeats; its numbers are not for the record)."""

import argparse
import datetime
import json
import pathlib
import sys
import time

from . import accuracy, baseline, blender_side, core_speedup, horizon, report_headline
from . import bake as bench_bake
from . import floating as bench_floating
from . import models as bench_models
from .common import git_revision, machine, versions

HERE = pathlib.Path(__file__).resolve().parent
PANELS = (
    ("rms_disp", "RMS displacement error / Hs (same sea, FFT only)"),
    ("rms_angle_deg", "RMS normal angle error, degrees (same sea, FFT only)"),
    ("spectral", "slope-spectrum distance to the reference (0..1)"),
)


def _plot(rows, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, axes = plt.subplots(1, len(PANELS), figsize=(16, 5.2))
    for ax, (key, title) in zip(axes, PANELS, strict=True):
        front = {id(r) for r in accuracy.pareto(rows, key)}
        for m in methods:
            pts = [r for r in rows if r["method"] == m and key in r]
            if not pts:
                continue
            ax.plot([r["ms"] for r in pts], [r[key] for r in pts], "o-", label=m, ms=4)
            for r in pts:
                if m != "FFT float64":  # it sits on float32's points: one label is enough
                    ax.annotate(
                        str(r["setting"]),
                        (r["ms"], r[key]),
                        fontsize=7,
                        textcoords="offset points",
                        xytext=(3, 3),
                    )
                if r["default"]:
                    ax.plot(r["ms"], r[key], "*", ms=16, mfc="none", mec="black")
                    ax.annotate(
                        r["default"],
                        (r["ms"], r[key]),
                        fontsize=7,
                        textcoords="offset points",
                        xytext=(6, -11),
                    )
        frontier = sorted((r for r in rows if id(r) in front), key=lambda r: r["ms"])
        ax.step(
            [r["ms"] for r in frontier],
            [r[key] for r in frontier],
            where="post",
            color="grey",
            lw=0.8,
            ls="--",
            label="Pareto front",
        )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("median time per frame (ms)")
        ax.set_title(title, fontsize=9)
        ax.grid(True, which="both", alpha=0.3)
    axes[-1].legend(fontsize=7, loc="lower left")
    fig.suptitle(
        "ocean_gerstner: time per frame vs error (★ = shipped defaults; numbers = N or wave count)",
        fontsize=10,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _fmt(x, digits=3):
    if x is None or x == "":
        return "–"
    if isinstance(x, str):
        return x
    return f"{x:.{digits}g}"


def _on_front(rows):
    out = []
    for key, title in PANELS:
        everything = accuracy.pareto(rows, key)
        for r in rows:
            if not (r["default"] and key in r):
                continue
            family = [
                o
                for o in rows
                if o["method"].split(",")[0].split(" ")[0]
                == r["method"].split(",")[0].split(" ")[0]
            ]
            own = accuracy.pareto(family, key)
            verdict = "**on**" if r in everything else "**not on**"
            out.append(
                f"- {r['method']} {r['setting']} ({r['default']}), “{title}”: {verdict} "
                f"the front of all methods; {'on' if r in own else 'not on'} the front "
                f"of its own model ({r['method'].split(' ')[0]} settings only)."
            )
    return out


def write_results(ctx, path):
    ref, rows = ctx["accuracy"]
    lines = [
        "# Benchmarks: run time against error, and against Blender's Ocean modifier",
        "",
        f"Generated {ctx['date']} by `{ctx['command']}` in {ctx['elapsed']:.0f} s "
        f"(tree {ctx['revision']}).",
        "",
        f"- Machine: {ctx['machine']['cpu']}, {ctx['machine']['cores']} cores; load average "
        f"(1, 5, 15 min) at start {ctx['load_start']}, at end {ctx['machine']['load']}. The "
        "machine is shared: every figure is a median, and every comparison (old/new core, ours/"
        "modifier) is measured interleaved in the same process and run.",
        f"- Versions: Python {ctx['versions']['python']}, numpy {ctx['versions']['numpy']}, "
        f"bpy {ctx['versions']['bpy']}.",
        "- Plot: matplotlib (bench-only, pinned in requirements-bench.txt, installed by "
        "scripts/bench.sh into .venv with requirements.txt as constraints so numpy stays "
        "1.26.4): labelled log–log axes are what a reader needs, and a hand-written PNG encoder "
        "would be bench code nobody should maintain. The add-on itself gains no dependency.",
        "",
        "## 1. Ours against Blender's Ocean modifier (`scene.frame_set(f)` wall time)",
        "",
        "Same scene, same tile (200 m) and grid cells, JONSWAP 10 m/s, choppiness 1, normals on;"
        " foam on in the second set (ours: persistent foam from the Jacobian; theirs: "
        '`use_foam`). Ours: `bpy.ops.ocean_gerstner.add(model="FFT", preset="moderate_sea", '
        "size=200, tile_size=200, vertex_resolution=V, resolution=str(N), foam_enabled=…)`: "
        "V = N + 1 puts the vertices on the FFT nodes (rows “N²”); the rows “V vertices, FFT N "
        "typed” are vertex counts a user types with the FFT left at 256 (the engine takes the "
        "largest fast FFT size the mesh can show, and evaluates the tile's Fourier sum at the "
        "vertices exactly, on a V − 1 point lattice). Theirs: an OCEAN modifier in GENERATE "
        "mode, `resolution = viewport_resolution = r` (grid r² cells per side), `time` keyed "
        "linearly to frame/24. Consecutive frames, medians over alternating blocks; the hidden one"
        " of the two is not evaluated.",
        "",
        "| case (ours: cells, FFT tile, lattice) | modifier | fields | ours (ms) | modifier (ms) |"
        " modifier / ours | ours: FFTModel.evaluate alone (ms) | bare stacked irfft2 ×8 at the "
        "lattice size (ms) | ours without the evaluation (ms) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in ctx["blender"][0]:
        case = row.get("case", f"{row['n']}²")
        where = f"{row['ours_grid']}² cells, tile {row.get('tile_resolution', row['n'])}²"
        if row.get("lattice"):
            where += f", lattice {row['lattice']}²"
        for r, v in row["theirs"].items():
            lines.append(
                f"| {case} ({where}) | r={r}: {v['grid']}² | {row['fields']} | "
                f"{row['ours_ms']:.2f} | {v['ms']:.2f} | **{v['ratio']:.2f}×** | "
                f"{row['core_frame_ms']:.2f} | {row['bare_irfft2x8_ms']:.2f} | "
                f"{row['floor_ms']:.2f} |"
            )
    # The conservative comparison per row: the modifier grid with the fewest cells.
    verdicts = [
        (row, min(row["theirs"].values(), key=lambda v: v["grid"])["ratio"])
        for row in ctx["blender"][0]
    ]
    missed = [
        f"{row.get('case', row['n'])} {row['fields']} ({ratio:.2f}×)"
        for row, ratio in verdicts
        if ratio < 3.0
    ]
    lines += [
        "",
        "Target ours ≥ 3× faster with the same fields: "
        + (
            f"**missed** at {', '.join(missed)}; met at every other case and field set."
            if missed
            else "**met** at every case and field set."
        )
        + " (Against the modifier grid with the fewest cells where two are listed.)",
        "",
        "The modifier has no 512² grid: r = 22 (484², fewer cells than ours, the conservative "
        "ratio) and r = 23 (529²) bracket it; for 200 vertices r = 14 (196²) has fewer. Means of "
        "our frames (the foam lattice adds one Jacobian-only evaluation every 12 frames): "
        + ", ".join(
            f"{r.get('case', r['n'])} {r['fields']}: {r['ours_mean_ms']:.2f} ms"
            for r in ctx["blender"][0]
        )
        + ".",
        "",
        "“bare stacked irfft2 ×8” is numpy's `irfft2` of 8 half-spectra (h, Dx, Dy, ∂h/∂x, "
        "∂h/∂y, ∂Dx/∂x, ∂Dy/∂y, ∂Dx/∂y) at the size our frame transforms, same run: the "
        "transform cost of the straightforward approach. “Without the evaluation”: our "
        "`frame_set` with the engine's evaluation replaced by a kept result (Blender, the "
        "handler's glue and the mesh write): the part no faster engine removes.",
        "",
        "### Where our frame goes (cProfile, ms per frame)",
        "",
    ]
    profiles = ctx["blender"][1]
    names = list(profiles[0]["parts"])
    lines.append(
        "| part | "
        + " | ".join(f"{p.get('case', str(p['n']) + '²')} {p['fields']}" for p in profiles)
        + " |"
    )
    lines.append("| --- |" + " --- |" * len(profiles))
    for name in names:
        cells = " | ".join(f"{p['parts'][name]:.2f}" for p in profiles)
        lines.append(
            f"| {name.strip() if not name.startswith(' ') else '↳ ' + name.strip()} | {cells} |"
        )
    lines += [
        "",
        "cProfile adds its own overhead (the profiled frame is slower than the timed one) and "
        "sees one thread, so the evaluator's two-thread split is off while profiling: read the "
        "rows as shares.",
        "",
        "## 2. Core speed-up of this issue (same run, interleaved)",
        "",
        f"Baseline: the core at {core_speedup.BASELINE[:10]} (loaded with `git show`). "
        "FFTOcean.evaluate(t, all fields, float32) and the GridSampler gather of an (N+1)² mesh "
        "on the tile's nodes. “1 thread” is the new code with its thread split turned off.",
        "",
        "| N | evaluate before (ms) | after (ms) | after, 1 thread (ms) | speed-up | max abs "
        "difference | gather before (ms) | after (ms) | identical |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in ctx["core"]:
        lines.append(
            f"| {r['n']} | {r['old_ms']:.2f} | {r['new_ms']:.2f} | {r['serial_ms']:.2f} "
            f"| **{r['old_ms'] / r['new_ms']:.2f}×** | {r['max_diff']:.1e} | "
            f"{r['gather_old_ms']:.3f} | {r['gather_new_ms']:.3f} | {r['gather_same']} |"
        )
    lines += [
        "",
        "## 3. Time per frame against error",
        "",
        f"Reference: a float64 FFT tile of {accuracy.REF_RESOLUTION}² with the same parameters "
        "(moderate_sea: JONSWAP, U10 10 m/s, fetch 100 km, Hasselmann spreading, tile 200 m, "
        "choppiness 1). Its modes are hashed from the wave-vector index, so every smaller tile "
        "is exactly its low-k subset and is compared with it at the smaller tile's own nodes "
        f"(the same sea). The reference's float64 FFT matches a direct float64 sum of its "
        f"modes to {ref.direct_error:.1e} Hs (12 nodes). It is itself truncated at "
        f"{accuracy.REF_RESOLUTION}/2 modes per axis: errors are against the sea a "
        f"{accuracy.REF_RESOLUTION}² tile holds, not the infinite spectrum. Hs = 4·sqrt(m0) of "
        f"the spectrum = {ref.hs:.3f} m; the reference's RMS tilt is {ref.tilt:.2f}°. "
        f"Fields: displacement, normal, Jacobian; errors over t = "
        f"{', '.join(str(t) for t in accuracy.TIMES)} s at the nodes (interpolation between "
        "nodes is not included).",
        "",
        "Gerstner: `WaveSet.from_spectrum(p, count)` draws a new realisation for every count, so "
        "it has no same-sea reference (two independent seas differ by ≈0.35 Hs RMS whatever the "
        "count). It is scored on the spectrum it carries: the **slope-spectrum distance**, the "
        "total variation ½Σ|p − q| between the fractions of slope variance (k²·energy) in "
        "half-octave |k| × 16-direction bins of the method and of the reference (0 = same "
        "distribution of slopes over scales and directions, 1 = disjoint). Every method gets it,"
        " FFT included (an N tile misses everything above its Nyquist). The RMS tilt error is "
        "listed for information only: 4 waves already match it, so it says nothing about the "
        "sea. The Hs error compares 4·std(z) of each output with the spectrum's Hs; the FFT "
        "tiles' ≈18 % is the realisation of this seed on a 200 m tile (3.3 peak wavelengths, few"
        " energetic modes), the same at every N. Gerstner is timed on the 128 × 128 viewport "
        "mesh (16384 points) as the add-on runs a mesh: cos/sin(k·x) tabulated once per mesh "
        "(`PointEvaluator`, not timed), one matrix product per frame, so its cost scales with "
        "points × waves; the LOD series drops waves shorter than twice that mesh's vertex"
        " spacing (`min_wavelength`).",
        "",
        "| method | N / waves | points | ms / frame | RMS disp / Hs | max disp / Hs | RMS "
        "angle (°) | max angle (°) | slope-spectrum distance | RMS tilt error (°) | Hs error | "
        "default |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        lines.append(
            f"| {r['method']} | {r['setting']} | {r['points']} | {r['ms']:.2f} | "
            f"{_fmt(r.get('rms_disp'))} | {_fmt(r.get('max_disp'))} | "
            f"{_fmt(r.get('rms_angle_deg'))} | {_fmt(r.get('max_angle_deg'))} | "
            f"{_fmt(r['spectral'])} | {_fmt(r['tilt_error_deg'])} | {_fmt(r['hs_error'])} | "
            f"{r['default'] or ''} |"
        )
    fft32 = [r for r in rows if r["method"] == "FFT float32"]
    gerstner = [r for r in rows if r["method"].startswith("Gerstner")]
    lines += [
        "",
        "float32 against float64 output of the same method and time: FFT (float32 assembles "
        "normals and Jacobian in float32, transforms stay float64), at most "
        f"{max(r['float32_vs_float64'] for r in fft32):.1e} Hs in displacement and "
        f"{max(r['normal_f32_vs_f64_deg'] for r in fft32):.1e}° in normals; Gerstner (float64 "
        f"inside, cast once), at most {max(r['float32_vs_float64'] for r in gerstner):.1e} Hs. "
        "Both are far below the truncation errors above, which is why the float32 and float64 "
        "series coincide.",
        "",
        "![time vs error](time_vs_error.png)",
        "",
        "### Are the defaults on the Pareto front?",
        "",
        *_on_front(rows),
        "",
        f"A point is dominated only by one at least {100 * (1 - accuracy.TIME_MARGIN):.0f} % "
        f"faster and no less accurate, or at least {100 * (1 - accuracy.ERROR_MARGIN):.0f} % more"
        " accurate and no slower (timing noise on this shared machine is larger than the "
        "float32/float64 difference of one FFT size: the same float64 transforms).",
        "",
    ]
    lines += [
        "## 4. Per-frame update at 256² for each model",
        "",
        "`scene.frame_set` through the updater, 257² vertices on one 200 m tile (moderate_sea;",
        "Gerstner: 64 waves drawn from its spectrum; SEED_REPORT: the report's four waves, at",
        "the Froude scale s = 50 that fits them to the 200 m plane).",
        "",
        "| model | foam | ms / frame |",
        "| --- | --- | --- |",
    ]
    for r in ctx["models"]:
        lines.append(f"| {r['model']} | {'on' if r['foam'] else 'off'} | {r['ms']:.2f} |")
    lines += ["", "## 5. Bake against Blender's Ocean bake, and baked playback", ""]
    lines += [bench_bake.table(ctx["bake"]), ""]
    lines += ["", *headline_section(ctx["headline"]), ""]
    if ctx.get("baseline"):
        rev = ctx["baseline_revision"]
        lines += [
            f"## 7. Per-frame update against {rev} (same run)",
            "",
            f"`bench/baseline.py`: the add-on of {rev} (`git archive`) and this tree, each in",
            "fresh processes alternating over rounds, the same operator call (FFT, moderate_sea,",
            "200 m; vertices on the nodes, and 256 vertices with FFT 256 typed), median",
            "`frame_set` over all rounds.",
            "",
            baseline.table(ctx["baseline"], rev),
            "",
        ]
    if ctx.get("horizon"):
        lines += [
            "",
            "## 8. The sea to the horizon: FFT Cascades on the horizon mesh (`bench/horizon.py`)",
            "",
            *horizon.table(ctx["horizon"]),
            "",
        ]
    if ctx.get("wake"):
        lines += ["", *wake_section(ctx["wake"]), ""]
    path.write_text("\n".join(lines) + "\n")


def wake_section(rows):
    """Section 9: what a boat and its wake add to a 256² frame (markdown lines)."""
    return [
        "## 9. Boat wake cost (`bench/floating.py`, issue 12)",
        "",
        "`scene.frame_set` of a 256² FFT ocean (256² vertices over 200 m, moderate_sea) with a",
        "box boat crossing it at 5 m/s on a 500-frame path (Wake History before the first frame",
        "included): the ocean alone, the boat floating on it (Float on Ocean), and floating and",
        "leaving its wake. Playback: each state plays its own consecutive frames, "
        f"{bench_floating.RUN} at a",
        "time, the states in turn, the wake built beforehand; medians over "
        f"{rows[0]['rounds']} rounds. “wake /",
        "frame” is what the wake adds over the floating boat, “boat / frame” what floating and",
        "wake add together, both as a fraction of the ocean alone; the steps are the floating",
        "handler and the wake's addition timed inside those frames (steadier under load than a",
        "difference of frame medians). Issue 12's target: ≤ 20 %.",
        "",
        *bench_floating.wake_table(rows),
    ]


def headline_section(r):
    """Section 6: the report's headline figure beside ours (markdown lines)."""
    return [
        "## 6. The report's headline figure beside ours",
        "",
        "`bench/report_headline.py`: the seed_report preset (the report's 900 vertices, 30 × 30,",
        "and its four waves at Froude scale 1, with its shading). **The hardware differs, and so",
        "does the work**: the report's 58.9 ms is its whole real-time application on a 2013",
        "laptop's integrated GPU (OpenGL rasterising, vertex shader waves, cube-map sky); ours is",
        "this machine's CPU only, with no GPU: the update is the numpy engine and the mesh write",
        "of one `frame_set` (no drawing), and the frames are offline renders, EEVEE on Mesa's",
        "software GL and Cycles path tracing, at the preset gallery's samples (Cycles 32, EEVEE",
        "16, denoised) and at one sample a pixel, as a rasteriser draws (the report's shading",
        "is emitted: one sample is converged but for anti-aliasing). Medians of three frames;",
        "the first frame of each setting (shader and kernel compilation) is listed apart.",
        "",
        report_headline.table(r),
    ]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="few repeats (smoke test)")
    parser.add_argument("--command", default="bash scripts/bench.sh")
    parser.add_argument(
        "--baseline", metavar="REV", help="also time the per-frame update of revision REV"
    )
    args = parser.parse_args(argv)
    start = time.time()
    load_start = machine()["load"]
    print("core speed-up (before/after)")
    core = core_speedup.run(quick=args.quick)
    print("ours vs Blender's Ocean modifier")
    blender = blender_side.run(quick=args.quick)
    print("the sea to the horizon (cascades) vs the single tile and the modifier")
    sea_to_horizon = horizon.run(quick=args.quick)
    acc = accuracy.run(quick=args.quick)
    print("per-frame update of each model at 256²")
    models = bench_models.run(quick=args.quick)
    print("bake against Blender's Ocean bake; baked playback")
    baked = bench_bake.run(log=lambda text: None, quick=args.quick)
    print("the report's headline scene")
    headline = report_headline.run(quick=args.quick)
    print("boat wake cost")
    wake = bench_floating.wake_cost(quick=args.quick, log=lambda text: None)
    if args.baseline:
        print(f"per-frame update against {args.baseline}")
    base = baseline.run(args.baseline, quick=args.quick) if args.baseline else None
    ctx = {
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC"),
        "command": args.command,
        "revision": git_revision(),
        "machine": machine(),
        "load_start": load_start,
        "versions": versions(),
        "core": core,
        "blender": blender,
        "accuracy": acc,
        "models": models,
        "bake": baked,
        "headline": headline,
        "wake": wake,
        "horizon": sea_to_horizon,
        "baseline": base,
        "baseline_revision": args.baseline,
        "elapsed": time.time() - start,
    }
    # A smoke run's numbers are not for the record: they go to out/, not over bench/'s files.
    dest = HERE.parent / "out" / "bench-quick" if args.quick else HERE
    dest.mkdir(parents=True, exist_ok=True)
    (dest / "results.json").write_text(
        json.dumps(
            {k: v for k, v in ctx.items() if k != "accuracy"} | {"accuracy": acc[1]},
            indent=1,
            default=str,
        )
    )
    _plot(acc[1], dest / "time_vs_error.png")
    write_results(ctx, dest / "results.md")
    print(f"wrote {dest / 'results.md'} and {dest / 'time_vs_error.png'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
