"""Baking to OpenEXR: the files hold the core's fields, 1 and 4 chunks give the same bytes,
re-runs resume, a killed bake leaves no half-written frame, bad input changes nothing."""

import errno
import json
import signal
import subprocess
import sys

import numpy as np
import pytest
from bpy_session import ROOT, read_png, run_python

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
    assert manifest["fields"] == ["displacement", "normal", "foam"]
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
        want = engine.ocean.evaluate(t, ("displacement", "normal"))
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
        px = read_png(folder / bake.field_file(field, 7))  # [y, x]
        got = px.transpose(1, 0, 2)
        assert got.shape == (n, n, 3)
        err = np.abs(got - want[field]).max()
        print(f"{model} {field}: max |EXR − core| = {err:.2g}")
        assert err < 1e-5 * max(1.0, np.abs(want[field]).max())


def test_half_float_is_default_and_within_half_precision(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    bake.bake(obj, scene, frames=(3, 3), folder=str(tmp_path / "h"))
    bake.bake(obj, scene, frames=(3, 3), folder=str(tmp_path / "f"), precision="float")
    name = bake.field_file("displacement", 3)
    half, full = read_png(tmp_path / "h" / name), read_png(tmp_path / "f" / name)
    rel = np.abs(half - full) / np.maximum(np.abs(full), 2.0**-14)
    size_h, size_f = ((tmp_path / d / name).stat().st_size for d in "hf")
    print(f"half vs float: max relative {rel.max():.2g}; {size_h} vs {size_f} bytes")
    assert rel.max() <= 2.0**-11 * 1.01 and size_h < 0.7 * size_f
    assert json.loads((tmp_path / "h" / "bake.json").read_text())["precision"] == "half"


def test_one_or_four_chunks_give_identical_bytes(scene, tmp_path):
    """In-process (4 chunks one after another), the CLI's --jobs 4 (four processes) and its
    default --jobs (one process per core)."""
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path, foam_decay_time=1.0)
    one, four = tmp_path / "one", tmp_path / "four"
    bake.bake(obj, scene, folder=str(one))
    for i in range(4, 0, -1):  # any order
        bake.bake(obj, scene, folder=str(four), chunk=(i, 4))
    proc = run_python(
        ["-m", "ocean_gerstner", "bake", "--blend", str(path), "--jobs", "4"], timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    # one progress over the whole range, counting every process's frames on disk
    assert "frame 12/12" in proc.stdout and "frames/s" in proc.stdout
    jobs = path.parent / "ocean_bake" / obj.name
    # every process wrote the manifest this process makes for the same (default) folder
    written = json.loads((jobs / "bake.json").read_text())
    assert written == bake.prepare(obj, scene)[2]
    default = tmp_path / "default"
    proc = run_python(
        ["-m", "ocean_gerstner", "bake", "--blend", str(path), "--out", str(default)], timeout=120
    )
    assert proc.returncode == 0, proc.stderr
    names = _exrs(one)
    assert len(names) == 36 and all(_exrs(d) == names for d in (four, jobs, default))
    same = all(len({(d / n).read_bytes() for d in (one, four, jobs, default)}) == 1 for n in names)
    print(
        f"{len(names)} files byte-identical in 1 chunk, 4 chunks, 4 processes and the default "
        f"--jobs: {same}"
    )
    assert same


def test_a_rerun_skips_complete_frames(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    folder = tmp_path / "b"
    bake.bake(obj, scene, folder=str(folder))
    (folder / bake.field_file("normal", 5)).unlink()
    before = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    done = []
    bake.bake(obj, scene, folder=str(folder), progress=lambda d, t, f: done.append(f))
    assert done == [5]
    after = {p.name: p.stat().st_mtime_ns for p in folder.iterdir()}
    changed = {n for n in after if after[n] != before.get(n)}
    assert changed <= {f"{f}_c0_0005.exr" for f in ("displacement", "normal", "foam")} | {
        "bake.json"
    }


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
    assert 0 < len(names) < 3 * 400
    n = json.loads((folder / "bake.json").read_text())["cascades"][0]["resolution"]
    for name in names:  # every file a whole image of the bake's size
        px = read_png(folder / name)
        assert px.shape[:2] == (n, n), name
    leftovers = [p.name for p in folder.iterdir() if p.name.startswith(".")]
    print(f"killed after {len(names)} files; temporary files left: {leftovers}")
    scene.frame_end = 40
    done = []
    bake.bake(obj, scene, frames=(1, 40), progress=lambda d, t, f: done.append(f))
    assert done and min(done) >= 19  # the first frames were complete and are kept
    assert not [p for p in folder.iterdir() if p.name.startswith(".")]  # orphans removed


def test_bad_input_is_refused_and_leaves_nothing(scene, tmp_path, monkeypatch):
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

    def full_disk(image, filepath, scene):
        filepath.write_bytes(b"\x76\x2f\x31\x01 half")  # a partial EXR header, then ENOSPC
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(bake, "save_image", full_disk)
    folder = tmp_path / "full"
    with pytest.raises(
        bake.BakeError, match=r"could not write .*displacement_c0_0001\.exr.*No space"
    ):
        bake.bake(obj, scene, folder=str(folder))
    assert [p.name for p in folder.iterdir()] == ["bake.json"]


def test_a_bake_of_other_settings_is_not_mixed_in(scene, tmp_path):
    from ocean_gerstner.blender import bake

    path, obj, scene = _ocean_blend(tmp_path)
    folder = str(tmp_path / "b")
    bake.bake(obj, scene, frames=(1, 2), folder=folder)
    obj.ocean_gerstner.wind_speed = 12.0
    with pytest.raises(bake.BakeError, match="holds a bake of other settings"):
        bake.bake(obj, scene, frames=(1, 2), folder=folder)
    bake.bake(obj, scene, frames=(1, 3), folder=folder, overwrite=True)
    assert len(_exrs(tmp_path / "b")) == 9


def test_the_operator_bakes_and_reports_failures(scene, tmp_path):
    import bpy

    path, obj, scene = _ocean_blend(tmp_path)
    assert bpy.ops.ocean_gerstner.bake() == {"FINISHED"}
    assert len(_exrs(path.parent / "ocean_bake" / obj.name)) == 36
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
    assert len(_exrs(out)) == 6  # calm_lake: displacement and normal (no foam)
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
