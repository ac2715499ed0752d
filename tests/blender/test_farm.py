"""The Open Job Description template: valid, and run locally its chunked bake and chunked
render give the frames one process renders."""

import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from bpy_session import ROOT, read_png, run_python

pytestmark = pytest.mark.blender

TEMPLATE = ROOT / "farm" / "ocean_bake_render.yaml"
OPENJD = pathlib.Path(sys.executable).with_name("openjd")

MAKE = r"""
import sys, bpy, ocean_gerstner
from ocean_gerstner import cli
bpy.ops.wm.read_factory_settings(use_empty=True)
ocean_gerstner.register()
bpy.ops.ocean_gerstner.add(preset="moderate_sea", vertex_resolution=48, render_vertex_resolution=48)
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 4
cli.configure(scene, "CYCLES", (64, 36), 2, None, False)
bpy.ops.wm.save_as_mainfile(filepath=sys.argv[1])
"""


def _openjd(*args, timeout=300):
    if not OPENJD.exists():
        pytest.skip("openjd-cli is not installed (requirements.txt pins it)")
    env = dict(os.environ, PATH=f"{OPENJD.parent}{os.pathsep}{os.environ['PATH']}")
    return subprocess.run(
        [str(OPENJD), *args], capture_output=True, text=True, timeout=timeout, env=env, cwd=ROOT
    )


def test_the_template_is_valid():
    proc = _openjd("check", str(TEMPLATE))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "passes validation" in proc.stdout


def test_a_local_run_renders_what_one_process_renders(addon, tmp_path):
    blend = tmp_path / "scene.blend"
    proc = run_python(["-c", MAKE, str(blend)], timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    farm_out, single_out = tmp_path / "farm", tmp_path / "single"
    params = [f"BlendFile={blend}", "Frames=1-4", "ChunkSize=2", "BakeChunks=2"]
    params += [f"OutputDir={farm_out}", f"Command={sys.executable} -m ocean_gerstner"]
    proc = _openjd("run", str(TEMPLATE), *[a for p in params for a in ("-p", p)])
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "Chunks run: 4" in proc.stdout  # 2 bake chunks, 2 render chunks of 2 frames
    args = ["render", "--blend", str(blend), "--baked", "--frames", "1-4", "--out"]
    proc = run_python(["-m", "ocean_gerstner", *args, str(single_out)], timeout=180)
    assert proc.returncode == 0, proc.stderr[-2000:]
    names = sorted(p.name for p in single_out.iterdir())
    assert names == [f"frame_000{i}.png" for i in range(1, 5)]
    assert sorted(p.name for p in farm_out.iterdir()) == names
    diffs = [np.abs(read_png(farm_out / n) - read_png(single_out / n)).max() for n in names]
    print(f"chunked farm run vs one process: max pixel difference {max(diffs) * 255:.3g}/255")
    assert max(diffs) == 0
