"""Baking to OpenEXR: the files hold the core's fields, 1 and 4 chunks give the same bytes,
re-runs resume, a killed bake leaves no half-written frame, bad input changes nothing."""

import atexit
import errno
import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from bpy_session import ROOT, attribute, read_png, run_python

from ocean_gerstner import bake_files

pytestmark = pytest.mark.blender

FRAMES = (1, 12)


def _ocean_blend(tmp_path, name="scene", model="FFT", **settings):
    """A saved .blend with one small ocean (64² vertices) over frames 1-12."""
    import bpy

    kwargs = dict(preset="moderate_sea", model=model, vertex_resolution=64)
    assert bpy.ops.ocean_gerstner.add(**kwargs, render_vertex_resolution=64) == {"FINISHED"}
    obj = bpy.context.view_layer.objects.active
    for key, value in settings.items():
        setattr(obj.ocean_gerstner, key, value)
    scene = bpy.context.scene
    scene.frame_start, scene.frame_end = FRAMES
    (tmp_path / name).mkdir(exist_ok=True)
    path = tmp_path / name / "ocean.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    return path, obj, scene


def _exrs(folder):
    return sorted(p.name for p in folder.iterdir() if p.suffix == ".exr")


def _unit_from_octahedral(uv):
    """The inverse of the octahedral map as Meyer et al. (2010) print it, written here apart
    from the code: inside the diamond n ∝ (u, v, 1 − |u| − |v|); in a corner the point folds
    back, (x, y) = (1 − |v|, 1 − |u|)·sign(u, v) with the same z; then normalised."""
    u, v = uv[..., 0].astype(np.float64), uv[..., 1].astype(np.float64)
    z = 1.0 - np.abs(u) - np.abs(v)
    corner = z < 0
    sx, sy = np.where(u >= 0, 1.0, -1.0), np.where(v >= 0, 1.0, -1.0)
    x = np.where(corner, (1.0 - np.abs(v)) * sx, u)
    y = np.where(corner, (1.0 - np.abs(u)) * sy, v)
    n = np.stack([x, y, z], axis=-1)
    return n / np.linalg.norm(n, axis=-1, keepdims=True)


def test_octahedral_normals_round_trip_over_the_whole_sphere():
    """bake_frames.normal_file's R, G against the independent inverse above, for unit vectors
    of both hemispheres, the poles and the equator; the coordinates stay in [-1, 1]² and the
    upper hemisphere inside the diamond."""
    from ocean_gerstner import bake_frames

    rng = np.random.default_rng(7)
    n = rng.standard_normal((20000, 3))
    n = np.concatenate([n, [[0, 0, 1], [0, 0, -1], [1, 0, 0], [0, -1, 0], [0.6, 0.8, 0]]])
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    uv = bake_frames.normal_file(n)[:, :2]
    assert uv.shape == (len(n), 2) and np.abs(uv).max() <= 1.0
    up = n[:, 2] > 0
    assert np.all(np.abs(uv[up]).sum(axis=1) <= 1.0 + 1e-6)
    err = np.linalg.norm(_unit_from_octahedral(uv) - n, axis=1).max()
    print(f"octahedral round trip: max |Δn| = {err:.2g}")
    assert err < 1e-6
    # in half float (the default bake) the normal stays within 0.1°
    half = _unit_from_octahedral(uv.astype(np.float16))
    angle = np.degrees(np.arccos(np.clip(np.sum(half * n, axis=1), -1, 1))).max()
    assert angle < 0.1, angle


@pytest.mark.parametrize("model", ["FFT", "GERSTNER"])
def test_baked_files_hold_the_cores_fields(scene, tmp_path, model):
    from ocean_gerstner import translate
    from ocean_gerstner.blender import bake
    from ocean_gerstner.blender import mesh as ocean_mesh

    path, obj, scene = _ocean_blend(tmp_path, model=model)
    s = obj.ocean_gerstner
    manifest = bake.bake(obj, scene, precision="float")
    folder = path.parent / "ocean_bake" / obj.name
    assert manifest["frames"] == list(FRAMES) and manifest["fps"] == 24
    assert manifest["fields"] == ["displacement", "normal"]  # the normal file holds the foam
    assert json.loads((folder / "bake.json").read_text()) == manifest
    assert _exrs(folder) == sorted(
        f"{f}_c0_{i:04d}.exr" for f in manifest["fields"] for i in range(1, 13)
    )
    # The independent reference: the core evaluated at the frame's ocean time, float64.
    detail = translate.engine_detail(s, render=True)
    model_cls = translate.model_of(s)
    engine = model_cls(detail, s.steepness)
    n = manifest["cascades"][0]["resolution"]
    t = translate.ocean_time(7, 24.0, s)
    if model == "FFT" and manifest["cascades"][0]["tiled"]:
        want = engine.ocean.evaluate(t, ("displacement", "normal", "jacobian"))
        # the foam: coverage of J, held and faded over the lattice times before t (core.foam)
        want["foam"] = engine.tile_foam_history(s.foam_threshold, s.foam_decay_time)(
            t, want["jacobian"].astype(np.float32)
        )
    elif model == "FFT":  # 64 vertices between the tile's nodes: the Fourier sum at each vertex
        from ocean_gerstner.core import query

        rest = ocean_mesh.rest_xy(s.size, 64)
        d, g = query.FFTSurface(engine.ocean).displacement_and_jacobian(rest, t)
        eye = np.eye(3)[:, :2]  # ∂(x, y, 0)/∂(x, y)
        tx, ty = (eye[:, i] + g[:, :, i] for i in (0, 1))
        normal = np.cross(tx, ty)
        normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        want = {"displacement": d.reshape(64, 64, 3), "normal": normal.reshape(64, 64, 3)}
    else:
        rest = ocean_mesh.rest_xy(s.size, 64)
        f = engine.waves.evaluate(rest, t, ("displacement", "normal"))
        want = {k: v.reshape(64, 64, 3) for k, v in f.items()}
    for field in ("displacement", "normal"):
        px = read_png(folder / bake_files.field_file(field, 7))  # [y, x]
        got = px.transpose(1, 0, 2)
        assert got.shape == (n, n, 3)
        if field == "normal":
            if "foam" in want:
                assert np.abs(got[..., 2] - want["foam"]).max() < 1e-6
                assert want["foam"].max() > 0.5  # the frame has foam to compare
            got = _unit_from_octahedral(got[..., :2])
        err = np.abs(got - want[field]).max()
        print(f"{model} {field}: max |EXR − core| = {err:.2g}")
        assert err < 1e-5 * max(1.0, np.abs(want[field]).max())


def test_baked_playback_decodes_every_normal_folded_crests_included(scene, tmp_path):
    """The Ocean Bake modifier's normals (Geometry Nodes decoding the octahedral file) and foam
    equal the live updater's at every vertex of a sea chopped until its crests fold, where the
    normal points down (z < 0) and a normal file of x and y alone would lose it."""
    import bpy

    from ocean_gerstner.blender import bake, playback

    path, obj, scene = _ocean_blend(tmp_path, choppiness=10.0)
    scene.frame_set(7)
    live_normal = attribute(obj, "ocean_normal", 3).astype(np.float64)
    live_foam = attribute(obj, "ocean_foam", 1)
    folded = live_normal[:, 2] < 0
    assert folded.sum() >= 10, folded.sum()  # the test needs folded crests
    bake.bake(obj, scene, frames=(7, 7), precision="float")
    playback.use_baked(obj, scene)
    scene.frame_set(7)
    data = obj.evaluated_get(bpy.context.evaluated_depsgraph_get()).data
    got = np.empty(len(data.vertices) * 3, np.float32)
    data.attributes["ocean_normal"].data.foreach_get("vector", got)
    got = got.reshape(-1, 3)
    foam = np.empty(len(data.vertices), np.float32)
    data.attributes["ocean_foam"].data.foreach_get("value", foam)
    err = np.linalg.norm(got - live_normal, axis=1)
    print(f"{folded.sum()} of {len(err)} folded: max |Δn| {err.max():.2g}, {err[folded].max():.2g}")
    assert err.max() < 1e-5 and np.all(got[folded, 2] < 0)
    assert np.abs(foam - live_foam).max() < 1e-6 and live_foam.max() > 0.5


def test_half_float_is_default_and_within_half_precision(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    bake.bake(obj, scene, frames=(3, 3), folder=str(tmp_path / "h"))
    bake.bake(obj, scene, frames=(3, 3), folder=str(tmp_path / "f"), precision="float")
    name = bake_files.field_file("displacement", 3)
    half, full = read_png(tmp_path / "h" / name), read_png(tmp_path / "f" / name)
    rel = np.abs(half - full) / np.maximum(np.abs(full), 2.0**-14)
    size_h, size_f = ((tmp_path / d / name).stat().st_size for d in "hf")
    print(f"half vs float: max relative {rel.max():.2g}; {size_h} vs {size_f} bytes")
    assert rel.max() <= 2.0**-11 * 1.01 and size_h < 0.7 * size_f
    assert json.loads((tmp_path / "h" / "bake.json").read_text())["precision"] == "half"


def test_one_or_four_chunks_give_identical_bytes(scene, tmp_path, monkeypatch):
    """In this process (4 chunks one after another; 3 worker processes forked from it, 2
    spawned), the CLI's --jobs 4 (four worker processes) and its default --jobs (12 frames: in
    its own process)."""
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path, foam_decay_time=1.0)
    one, four, three = tmp_path / "one", tmp_path / "four", tmp_path / "three"
    bake.bake(obj, scene, folder=str(one))
    for i in range(4, 0, -1):  # any order
        bake.bake(obj, scene, folder=str(four), chunk=(i, 4))
    assert bake._fork_workers() == (sys.platform == "linux")  # bpy runs without a UI here
    bake.bake(obj, scene, folder=str(three), jobs=3)
    spawned = tmp_path / "spawned"  # as from Blender's UI, or on macOS and Windows
    monkeypatch.setattr(bake, "_fork_workers", lambda: False)
    bake.bake(obj, scene, folder=str(spawned), jobs=2)
    proc = run_python(
        ["-m", "ocean_gerstner", "bake", "--blend", str(path), "--jobs", "4"], timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    # one progress over the whole range, counting every worker's frames
    assert "frame 12/12" in proc.stdout and "frames/s" in proc.stdout
    jobs = path.parent / "ocean_bake" / obj.name
    # the manifest this process makes for the same (default) folder
    written = json.loads((jobs / "bake.json").read_text())
    assert written == bake.prepare(obj, scene)[2]
    default = tmp_path / "default"
    proc = run_python(
        ["-m", "ocean_gerstner", "bake", "--blend", str(path), "--out", str(default)], timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    names = _exrs(one)
    folders = (one, four, three, spawned, jobs, default)
    assert len(names) == 24 and all(_exrs(d) == names for d in folders)
    same = all(len({(d / n).read_bytes() for d in folders}) == 1 for n in names)
    print(
        f"{len(names)} files byte-identical in 1 chunk, 4 chunks, 3 forked and 2 spawned worker "
        f"processes, 4 workers of the CLI and the default --jobs: {same}"
    )
    assert same


def test_a_rerun_skips_complete_frames(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    folder = tmp_path / "b"
    bake.bake(obj, scene, folder=str(folder))
    (folder / bake_files.field_file("normal", 5)).unlink()
    before = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    done = []
    bake.bake(obj, scene, folder=str(folder), progress=lambda d, t, f: done.append(f))
    assert done == [5]
    after = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    changed = {n for n in after if after[n] != before.get(n)}
    assert changed <= {f"{f}_c0_0005.exr" for f in ("displacement", "normal")} | {"bake.json"}


def test_a_killed_bake_leaves_only_complete_frames_and_resumes(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    scene.frame_end = 400
    import bpy

    bpy.ops.wm.save_mainfile()
    args = [sys.executable, "-m", "ocean_gerstner", "bake", "--blend", str(path)]
    proc = subprocess.Popen(args, cwd=ROOT, stdout=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if "frame 20/" in line:
            break
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    folder = path.parent / "ocean_bake" / obj.name
    names = _exrs(folder)
    assert 0 < len(names) < 2 * 400
    n = json.loads((folder / "bake.json").read_text())["cascades"][0]["resolution"]
    for name in names:  # every file a whole image of the bake's size
        px = read_png(folder / name)
        assert px.shape[:2] == (n, n), name
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    print(f"killed after {len(names)} files; temporary files left: {leftovers}")
    pids = {int(name.rpartition("-")[2]) for name in leftovers}
    deadline = time.monotonic() + 20  # the workers die with the bake (at their next frame)
    while any(bake_files.alive(pid) for pid in pids) and time.monotonic() < deadline:
        time.sleep(0.05)
    scene.frame_end = 40
    fields, frames = ("displacement", "normal"), range(1, 41)
    kept = set(frames) - set(bake_files.missing_frames(folder, [(f, 0) for f in fields], frames))
    assert len(kept) >= 15  # about 20 frames were reported complete
    done = []
    bake.bake(obj, scene, frames=(1, 40), progress=lambda d, t, f: done.append(f))
    assert sorted(done) == sorted(set(frames) - kept)  # the complete frames are kept
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # orphans removed


def test_bad_input_is_refused_and_leaves_nothing(scene, tmp_path, monkeypatch):
    from ocean_gerstner import exr_writer
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    with pytest.raises(bake.BakeError, match="is not writable"):
        bake.bake(obj, scene, folder=str(blocker / "sub"))
    with pytest.raises(
        bake.BakeError, match=r"frames = 5-30 is outside the scene's frame range 1-12"
    ):
        bake.bake(obj, scene, frames=(5, 30), folder=str(tmp_path / "r"))
    assert not (tmp_path / "r").exists()

    def full_disk(filepath):
        filepath.write_bytes(b"\x76\x2f\x31\x01 half")  # a partial EXR header, then ENOSPC
        raise OSError(errno.ENOSPC, "No space left on device")

    # both writers (exr_writer.py's, and Blender's where the OpenEXR package is missing)
    monkeypatch.setattr(exr_writer, "save_file", lambda data, path: full_disk(path))
    monkeypatch.setattr(bake, "save_image", lambda image, path, scene: full_disk(path))
    for writer in ("OpenEXR", "Blender"):
        if writer == "Blender":
            monkeypatch.setattr(exr_writer, "OpenEXR", None)
        folder = tmp_path / f"full-{writer}"
        with pytest.raises(
            bake.BakeError, match=r"could not write .*displacement_c0_0001\.exr.*No space"
        ):
            bake.bake(obj, scene, folder=str(folder))
        assert [p.name for p in folder.iterdir()] == ["bake.json"], writer


@pytest.mark.parametrize("fork", [True, False], ids=["forked", "spawned"])
def test_a_failing_worker_is_named_and_leaves_whole_files(scene, tmp_path, monkeypatch, fork):
    """A worker process that cannot write a file (a folder in its way): the bake fails naming
    that file, every EXR left is whole, and a re-run once the way is clear completes it."""
    from ocean_gerstner.blender import bake, exr_layout

    if fork and sys.platform != "linux":
        pytest.skip("workers are forked on Linux only (bake._fork_workers)")
    monkeypatch.setattr(bake, "_fork_workers", lambda: fork)
    path, obj, scene = _ocean_blend(tmp_path)
    folder = tmp_path / "b"
    folder.mkdir()
    (folder / bake_files.field_file("normal", 7)).mkdir()
    with pytest.raises(bake.BakeError, match=r"could not write .*normal_c0_0007\.exr"):
        bake.bake(obj, scene, folder=str(folder), jobs=2)
    exrs = [p for p in folder.iterdir() if p.suffix == ".exr" and p.is_file()]
    assert all(exr_layout.problem(p) is None for p in exrs)
    (folder / bake_files.field_file("normal", 7)).rmdir()
    done = []
    bake.bake(obj, scene, folder=str(folder), jobs=2, progress=lambda d, t, f: done.append(f))
    print(f"{len(exrs)} whole files kept after the failure; the re-run wrote frames {done}")
    assert 7 in done and len(_exrs(folder)) == 24
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]


@pytest.mark.skipif(sys.platform != "linux", reason="workers are forked on Linux only")
def test_a_forked_worker_that_breaks_ends_the_bake_and_leaves_this_process_working(
    scene, tmp_path, monkeypatch
):
    """A forked worker is a copy of this process: an unexpected error in it (here its frame
    evaluator raising) ends the bake with the worker's reason, the copy leaves without running
    anything of this one (its atexit handlers, Blender's among them), and this process bakes
    on afterwards."""
    from ocean_gerstner import bake_frames
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)

    def broken(job):
        raise RuntimeError("evaluator broke")

    marker = tmp_path / "atexit ran"
    atexit.register(marker.write_text, "")  # this process's: a copy that exits normally runs it
    try:
        with monkeypatch.context() as patch:
            patch.setattr(bake_frames, "_evaluator", broken)
            with pytest.raises(bake.BakeError, match="a bake worker failed: RuntimeError: eval"):
                bake.bake(obj, scene, folder=str(tmp_path / "broken"), jobs=2)
    finally:
        atexit.unregister(marker.write_text)
    assert not marker.exists()
    done = []
    bake.bake(obj, scene, folder=str(tmp_path / "ok"), jobs=2, progress=lambda *a: done.append(a))
    assert len(done) == 12 and len(_exrs(tmp_path / "ok")) == 24


@pytest.mark.skipif(sys.platform != "linux", reason="workers are forked on Linux only")
def test_a_refused_fork_spawns_the_worker_instead(scene, tmp_path, monkeypatch):
    """Where the system refuses to fork (strict memory overcommit under a large Blender, a
    process limit), the bake spawns its workers and writes the same files."""
    from ocean_gerstner import bake_pool
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    bake.bake(obj, scene, folder=str(tmp_path / "forked"), jobs=2)

    def refused():
        raise OSError(errno.ENOMEM, "Cannot allocate memory")

    spawned, spawn = [], bake_pool._spawn

    def counted(*args):
        spawned.append(args)
        return spawn(*args)

    monkeypatch.setattr(bake_pool.os, "fork", refused)
    monkeypatch.setattr(bake_pool, "_spawn", counted)
    bake.bake(obj, scene, folder=str(tmp_path / "refused"), jobs=2)
    assert len(spawned) == 2
    names = _exrs(tmp_path / "forked")
    assert len(names) == 24 and _exrs(tmp_path / "refused") == names
    for n in names:
        assert (tmp_path / "refused" / n).read_bytes() == (tmp_path / "forked" / n).read_bytes()


def test_both_writers_give_blender_the_same_pixels(scene, tmp_path, monkeypatch):
    """Blender's own EXR writer (the fallback without the OpenEXR package) is the reference for
    the package's files: Blender decodes equal pixels, of every field, half and float."""
    from ocean_gerstner import exr_writer
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    for precision in ("half", "float"):
        ours = tmp_path / f"openexr-{precision}"
        bake.bake(obj, scene, frames=(4, 5), folder=str(ours), precision=precision)
        with monkeypatch.context() as m:
            m.setattr(exr_writer, "OpenEXR", None)
            blender = tmp_path / f"blender-{precision}"
            bake.bake(obj, scene, frames=(4, 5), folder=str(blender), precision=precision)
        names = _exrs(ours)
        assert names == _exrs(blender) and len(names) == 4
        for name in names:
            a, b = read_png(ours / name), read_png(blender / name)
            assert np.array_equal(a, b), (precision, name, np.abs(a - b).max())
            size_a, size_b = ((d / name).stat().st_size for d in (ours, blender))
            assert size_a <= size_b * 1.01, (name, size_a, size_b)
        print(f"{precision}: {len(names)} files decode identically from both writers")


def test_a_bake_of_other_settings_is_not_mixed_in(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    folder = str(tmp_path / "b")
    bake.bake(obj, scene, frames=(1, 2), folder=folder)
    obj.ocean_gerstner.wind_speed = 12.0
    with pytest.raises(bake.BakeError, match="holds a bake of other settings"):
        bake.bake(obj, scene, frames=(1, 2), folder=folder)
    bake.bake(obj, scene, frames=(1, 3), folder=folder, overwrite=True)
    assert len(_exrs(tmp_path / "b")) == 6


def test_the_operator_bakes_and_reports_failures(scene, tmp_path):
    import bpy

    path, obj, scene = _ocean_blend(tmp_path)
    assert bpy.ops.ocean_gerstner.bake() == {"FINISHED"}
    assert len(_exrs(path.parent / "ocean_bake" / obj.name)) == 24
    bpy.ops.wm.read_factory_settings(use_empty=True)
    assert bpy.ops.ocean_gerstner.add(preset="calm_lake") == {"FINISHED"}
    with pytest.raises(RuntimeError, match="save the file first"):  # an unsaved .blend
        bpy.ops.ocean_gerstner.bake()


def test_cli_bake_prints_progress_and_refuses_bad_input(tmp_path):
    out = tmp_path / "o"
    proc = run_python(
        [
            "-m",
            "ocean_gerstner",
            "bake",
            "--preset",
            "calm_lake",
            "--frames",
            "1-3",
            "--out",
            str(out),
        ],
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    assert "frame 3/3" in proc.stdout and "frames/s" in proc.stdout
    assert len(_exrs(out)) == 6  # displacement and normal (with the foam, none on calm_lake)
    proc = run_python(
        [
            "-m",
            "ocean_gerstner",
            "bake",
            "--preset",
            "calm_lake",
            "--frames",
            "1-300",
            "--out",
            str(tmp_path / "x"),
        ],
        timeout=120,
    )
    assert proc.returncode == 1 and "outside the scene's frame range 1-250" in proc.stderr
    assert not (tmp_path / "x").exists() and "Traceback" not in proc.stderr


def test_workers_together_stay_within_one_engines_memory_budget(scene, tmp_path, monkeypatch):
    """Each worker builds its own engine: --jobs is lowered until their estimated memory
    (fft_ocean.estimate_memory of the tile) fits the budget one engine may use."""
    from ocean_gerstner import bake_pool
    from ocean_gerstner.blender import bake
    from ocean_gerstner.core import fft_ocean

    path, obj, scene = _ocean_blend(tmp_path)
    plan = bake.Plan(obj, scene)
    one = fft_ocean.estimate_memory(max(plan.detail.params.resolution, 128))
    assert bake._worker_bytes(plan) == one
    used = []
    monkeypatch.setattr(bake_pool, "run", lambda job, p, jobs, progress, fork: used.append(jobs))
    for budget, want in ((int(2.5 * one), [2]), (int(1.5 * one), [])):  # [] = in this process
        monkeypatch.setattr(fft_ocean, "DEFAULT_MEMORY_BUDGET", budget)
        used.clear()
        bake.bake(obj, scene, folder=str(tmp_path / f"b{budget}"), jobs=4, overwrite=True)
        assert used == want, (budget, used)
