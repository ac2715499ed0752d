"""Cost and accuracy of the "things on the water" (issue 12): `python -m bench.floating`.

Prints, on this machine: the exact FFT query against the tile's bilinear sample, the Newton
solver's evaluations, a floating pose's cost, a Kelvin wake's build and frame cost for a
500-sample path on 256² points (best of a few runs), and (with the bpy wheel) the same through
Blender: `frame_set` of a 256² FFT ocean side by side with the same scene plus a boat floating
on it and leaving a wake over a 500-frame path, interleaved medians (`wake_cost`, also in
`bench/run.py`'s results)."""

import time

import numpy as np

from ocean_gerstner.core import FFTOcean, OceanParams, WaveSet, buoyancy, query, wake


def _best_ms(f, repeats=5):
    """Best time of f(i) over repeats i = 1..repeats, after a warm-up f(0); f may use i to
    vary its time (a new frame)."""
    f(0)
    best = np.inf
    for i in range(1, repeats + 1):
        start = time.perf_counter()
        f(i)
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def _choppy(resolution):
    return OceanParams(
        spectrum="jonswap", wind_speed=10.0, choppiness=1.5, resolution=resolution, seed=4
    )


def queries():
    rng = np.random.default_rng(0)
    for n in (128, 256, 512):
        ocean = FFTOcean(_choppy(n))
        surface = query.as_surface(ocean)
        rest = rng.uniform(0, ocean.tile_size, (2000, 2))
        d, jac = surface.displacement_and_jacobian(rest, 5.0)
        tx = np.stack([1 + jac[:, 0, 0], jac[:, 1, 0], jac[:, 2, 0]], axis=1)
        ty = np.stack([jac[:, 0, 1], 1 + jac[:, 1, 1], jac[:, 2, 1]], axis=1)
        normal = np.cross(tx, ty)
        normal /= np.linalg.norm(normal, axis=1)[:, None]
        bilinear = ocean.sample(rest, 5.0)
        dz = np.abs(bilinear["displacement"][:, 2] - d[:, 2])
        angle = np.degrees(np.arccos(np.clip((bilinear["normal"] * normal).sum(1), -1, 1)))
        world = rng.uniform(0, ocean.tile_size, (5, 2))
        exact = _best_ms(lambda i, w=world, s=surface: query.query(s, w, 0.01 * i))
        frame = _best_ms(lambda i, o=ocean: o.evaluate(0.01 * i))
        print(
            f"FFT {n}²: bilinear sample vs exact: height max {dz.max() * 1e3:.1f} mm, "
            f"RMS {np.sqrt(np.mean(dz**2)) * 1e3:.1f} mm; normal max {angle.max():.1f}°, "
            f"RMS {np.sqrt(np.mean(angle**2)):.2f}°. Exact query of 5 points {exact:.1f} ms "
            f"(one FFT frame of all fields: {frame:.1f} ms)"
        )
    for name, model in (
        ("FFT 256², choppiness 1.5", FFTOcean(_choppy(256))),
        ("Gerstner 32 waves, ΣQkA = 0.97", WaveSet.from_spectrum(_choppy(256), 32, 0.97)),
    ):
        q = query.query(model, rng.uniform(-500, 500, (2000, 2)), 8.0)
        counts = np.bincount(q.iterations)
        print(
            f"{name}: points per number of model evaluations "
            + ", ".join(f"{i}: {c}" for i, c in enumerate(counts) if c)
            + f"; max residual {q.residual.max():.1e} m, all converged: {bool(q.converged.all())}"
        )


def floating():
    hull = buoyancy.Hull.box(8.0, 3.0, draft=0.4)
    for name, model in (
        ("FFT 256²", FFTOcean(_choppy(256))),
        ("Gerstner 64", WaveSet.from_spectrum(_choppy(256), 64, 0.8)),
    ):
        for tau in (0.0, 1.0):
            ms = _best_ms(
                lambda i, m=model, r=tau: buoyancy.float_pose(
                    m, hull, i / 24, [10.0, 20.0], 0.5, response_time=r
                )
            )
            print(f"float_pose on {name}, response_time {tau} s: {ms:.1f} ms")


def wakes():
    times = np.arange(500) / 24.0
    for speed, radius in ((5.0, 1.0), (5.0, 0.5), (10.0, 1.0)):
        s = speed * times
        path = np.stack([s, 15.0 * np.sin(s / 40.0)], axis=1)
        start = time.perf_counter()
        w = wake.KelvinWake(times, path, radius=radius, history=20.0)
        build = time.perf_counter() - start
        t = times[-1] - 1.0
        lo, hi = path.min(axis=0) - 30.0, path.max(axis=0) + 30.0
        x, y = (np.linspace(lo[i], hi[i], 256) for i in (0, 1))
        pts = np.stack(np.meshgrid(x, y, indexing="ij"), axis=-1).reshape(-1, 2)
        live = w.emission_count(t)
        cost = {
            fields: _best_ms(lambda i, w=w, p=pts, f=fields, t=t: w.evaluate(p, t - i / 24, f), 2)
            for fields in (wake.FIELDS, ("displacement",), ("foam",))
        }
        print(
            f"wake, 500-sample path at {speed:g} m/s, radius {radius:g} m, history 20 s: "
            f"{live} live emissions, build {build:.2f} s, {w.table_bytes / 2**20:.0f} MiB; "
            f"256² points over {hi[0] - lo[0]:.0f} × {hi[1] - lo[1]:.0f} m: "
            + ", ".join(f"{'+'.join(k)} {v:.0f} ms" for k, v in cost.items())
        )


def _boat_scene(history, radius):
    """A 256² FFT ocean (256² vertices over 200 m) and a boat crossing it at 5 m/s with a
    500-frame path (its history before the first frame included), floating and leaving a wake."""
    import bpy

    import ocean_gerstner

    bpy.ops.wm.read_factory_settings(use_empty=True)
    if not hasattr(bpy.types.Object, "ocean_float"):
        ocean_gerstner.register()
    bpy.ops.ocean_gerstner.add(
        size=200.0, tile_size=200.0, vertex_resolution=256, resolution="256",
        add_camera=False, add_sun=False, add_sky=False, add_horizon=False,
    )  # fmt: skip
    ocean = bpy.context.object
    scene = bpy.context.scene
    fps = 24
    scene.render.fps = fps
    scene.frame_start = 1
    # The path: history + the range, and the wake's fade time at both ends (blender/wakes.py).
    scene.frame_end = 500 - round(history * fps)
    bpy.ops.mesh.primitive_cube_add(size=1.0)
    boat = bpy.context.object
    boat.scale = (8.0, 2 * radius, 1.0)
    for frame in (1, 2):
        boat.location = (-60.0 + 5.0 * (frame - 1) / fps, 10.0, 0.0)
        boat.keyframe_insert("location", frame=frame)
    from ocean_gerstner.blender import animation

    for fc in animation._fcurves(boat):
        fc.extrapolation = "LINEAR"
    for o in scene.objects:
        o.select_set(o in (boat, ocean))
    bpy.context.view_layer.objects.active = ocean
    bpy.ops.ocean_gerstner.float(wake=True)
    boat.ocean_float.wake_history = history
    boat.ocean_float.wake_radius = radius
    return scene, ocean, boat


SETTINGS = ((8.0, 1.2), (15.0, 1.2), (8.0, 2.0))  # (wake history s, radius m); 8 s: default
STATES = (
    ("ocean alone", False, False),
    ("+ floating boat", True, False),
    ("+ its wake", True, True),
)


RUN = 5  # timed consecutive frames per state and round
STATE_FRAMES = 2000  # frames between the states' own sequences (their past planes never shared)


def wake_cost(quick=False, log=print):
    """`frame_set` medians (ms) of the 256² FFT ocean alone, with the boat floating on it, and
    with its wake too, per SETTINGS, as a user sees them: playback of consecutive frames. Each
    state plays its own sequence of consecutive frames (the wake's inside the path's range, the
    others STATE_FRAMES apart, so no state finds planes another state fitted), RUN frames at a
    time, the states taking turns (their order rotated each round) so that the load of other
    processes falls on all three alike. The first frame after each switch is played but not
    timed (the switch itself tags the depsgraph, which playback never does). Stepping one
    frame per state in turn, as this bench did before, measured no playback: each floating
    frame then met the response's past planes of frames never played and fitted 1.5–2 new
    ones, where playback fits one. Also, paired by round, the median over rounds of each
    round's boat-frame median against the same round's ocean-alone one (the three states play
    within a second of each other, so the machine's drift between rounds cancels; a difference
    of whole-run medians keeps it). Also the medians of the floating handler's step
    (`blender.floating.update_scene`) and of the wake's (`blender.wakes.add`), timed inside
    those frames: on a loaded machine the difference of frame medians is noisier than they
    are. Needs the bpy wheel (None without it)."""
    try:
        import bpy  # noqa: F401  (the bench's Blender part needs the wheel)
    except ImportError:
        return None
    from ocean_gerstner.blender import floating as blender_floating
    from ocean_gerstner.blender import wakes as blender_wakes

    rounds = 4 if quick else 20
    rows = []
    timing = [None]  # (floats, wakes) of the state whose frame is being timed
    # The handlers look these up at each call: timed in place, in the states they work in.
    steps = {"float step": (blender_floating, "update_scene"), "wake step": (blender_wakes, "add")}
    originals = {name: getattr(module, attr) for name, (module, attr) in steps.items()}
    step_ms = {name: [] for name in steps}

    def timed(name):
        def step(*args):
            start = time.perf_counter()
            out = originals[name](*args)
            if timing[0] is not None and timing[0][name == "wake step"]:
                step_ms[name].append(1e3 * (time.perf_counter() - start))
            return out

        return step

    for name, (module, attr) in steps.items():
        setattr(module, attr, timed(name))
    try:
        for history, radius in SETTINGS:
            scene, _, boat = _boat_scene(history, radius)
            # From frame 2 the wake's (rounds + 1)·(RUN + 1) frames stay in its path's range.
            cursors = [2 + (len(STATES) - 1 - s) * STATE_FRAMES for s in range(len(STATES))]
            samples = {name: [] for name, _, _ in STATES}
            by_round = {name: [] for name, _, _ in STATES}  # each round's frame median, per state
            for i in range(rounds + 1):  # round 0: builds the wake and the floating planes
                for s in (np.arange(len(STATES)) + i) % len(STATES):
                    name, floats, wakes_on = STATES[s]
                    boat.ocean_float.enabled, boat.ocean_float.wake = floats, wakes_on
                    this_round = []
                    for j in range(RUN + 1):
                        timing[0] = (floats, wakes_on) if i > 0 and j > 0 else None
                        start = time.perf_counter()
                        scene.frame_set(cursors[s])
                        if timing[0] is not None:
                            this_round.append(time.perf_counter() - start)
                        cursors[s] += 1
                    samples[name] += this_round
                    if this_round:
                        by_round[name].append(float(np.median(this_round)))
                timing[0] = None
            ms = {name: 1e3 * float(np.median(v)) for name, v in samples.items()}
            for step, v in step_ms.items():
                ms[step] = float(np.median(v))
                v.clear()
            # Each round's boat frames against the same round's ocean frames (played within a
            # second of each other): the machine's drift between rounds cancels.
            alone, boat_frames = (np.array(by_round[STATES[k][0]]) for k in (0, -1))
            row = {"history": history, "radius": radius, "rounds": rounds, "ms": ms}
            row["paired"] = float(np.median(boat_frames / alone - 1.0))
            rows.append(row)
            log(" ".join(wake_table([row])[-1:]))
    finally:
        for name, (module, attr) in steps.items():
            setattr(module, attr, originals[name])
    return rows


def wake_table(rows):
    """Markdown table of wake_cost's rows."""
    lines = [
        "| wake history, radius | ocean alone | + floating boat | + its wake | wake / frame "
        "| boat (float + wake) / frame | wake step | wake step / frame | float step "
        "| (float + wake step) / frame | boat / frame, paired by round |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        alone, floats, wake_ms = (r["ms"][name] for name, _, _ in STATES)
        lines.append(
            f"| {r['history']:g} s, {r['radius']:g} m | {alone:.1f} ms | {floats:.1f} ms | "
            f"{wake_ms:.1f} ms | {(wake_ms - floats) / alone:+.0%} "
            f"| {(wake_ms - alone) / alone:+.0%} |"
        )
        step = r["ms"].get("wake step")  # absent from rows measured before it was timed
        lines[-1] += f" {step:.1f} ms | {step / alone:.0%} |" if step is not None else " | |"
        afloat = r["ms"].get("float step")  # the same
        if afloat is None:
            lines[-1] += " | |"
        else:
            lines[-1] += f" {afloat:.1f} ms | {(afloat + step) / alone:.0%} |"
        paired = r.get("paired")  # absent from rows measured before it was
        lines[-1] += f" {paired:+.0%} |" if paired is not None else " |"
    return lines


if __name__ == "__main__":
    queries()
    floating()
    wakes()
    if wake_cost() is None:
        print("no bpy: Blender side skipped")
