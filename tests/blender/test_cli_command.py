"""`blender -b -c ocean_gerstner ...`: the add-on registers its CLI with
bpy.utils.register_cli_command, taking the arguments of `python -m ocean_gerstner`. The bpy
wheel has no Blender binary to pass -c to, so the registered callable is called as Blender
would call it, in a fresh process."""

import pytest
from bpy_session import run_python

pytestmark = pytest.mark.blender

SCRIPT = r"""
import sys, bpy
import ocean_gerstner
from ocean_gerstner import cli
calls = []
real = bpy.utils.register_cli_command
bpy.utils.register_cli_command = lambda name, fn: calls.append((name, fn)) or real(name, fn)
ocean_gerstner.register()
(name, fn), = calls
assert name == "ocean_gerstner" and cli._command_handle is not None
print("RC", fn(["bake", "--preset", "calm_lake", "--frames", "1-2", "--out", sys.argv[1]]))
print("RC", fn(["bake", "--chunk", "5/2", "--preset", "calm_lake"]))
ocean_gerstner.unregister()
assert cli._command_handle is None
"""


def test_the_registered_cli_command_bakes_with_the_same_arguments(tmp_path):
    proc = run_python(["-c", SCRIPT, str(tmp_path)], timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    codes = [line.split()[1] for line in proc.stdout.splitlines() if line.startswith("RC ")]
    assert codes == ["0", "2"]
    assert "chunk = '5/2'" in proc.stderr
    assert sorted(p.name for p in tmp_path.glob("*.exr")) == [
        f"{f}_c0_000{i}.exr" for f in ("displacement", "normal") for i in (1, 2)
    ]
