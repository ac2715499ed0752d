"""register()/unregister() leave nothing behind; the extension builds, validates, installs."""

import json
import os
import pathlib
import subprocess
import sys
import sysconfig

import pytest
from bpy_session import ROOT, SUBPROCESS_TIMEOUT, run_python

pytestmark = pytest.mark.blender

CYCLES = r"""
import json, bpy
import ocean_gerstner
from ocean_gerstner.blender import _CLASSES, operators

def state():
    handlers = {name: len(getattr(bpy.app.handlers, name)) for name in dir(bpy.app.handlers)
                if isinstance(getattr(bpy.app.handlers, name), list)}
    menu = bpy.types.VIEW3D_MT_mesh_add._dyn_ui_initialize()
    return {
        "classes": sorted(c.__name__ for c in _CLASSES if hasattr(bpy.types, c.__name__)),
        "ops": hasattr(bpy.ops.ocean_gerstner, "add") and "add" in dir(bpy.ops.ocean_gerstner),
        "property": hasattr(bpy.types.Object, "ocean_gerstner"),
        "menu": operators.menu_add in menu,
        "handlers": handlers,
    }

bpy.ops.wm.read_factory_settings(use_empty=True)
before = state()
registered = []
for _ in range(10):
    ocean_gerstner.register()
    registered.append(state())
    ocean_gerstner.unregister()
print("RESULT" + json.dumps({"before": before, "registered": registered[-1], "after": state(),
                            "count": len(_CLASSES)}))
"""


def test_ten_register_cycles_leave_nothing_behind():
    proc = run_python(CYCLES)
    assert proc.returncode == 0, proc.stderr
    result = json.loads(proc.stdout.split("RESULT", 1)[1])
    before, during, after = result["before"], result["registered"], result["after"]
    assert during["property"] and during["menu"] and len(during["classes"]) == result["count"]
    # add, presets, panels, the bake and playback ones, and the floating ones
    assert result["count"] >= 18
    assert sum(during["handlers"].values()) > sum(before["handlers"].values())
    assert after == before
    assert not after["property"] and not after["menu"] and after["classes"] == []


INSTALL = r"""
import os, sys
import bpy
zip_path = sys.argv[1]
assert os.environ["BLENDER_USER_RESOURCES"]
bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default",
                                         enable_on_install=True)
name = "bl_ext.user_default.ocean_gerstner"
assert name in bpy.context.preferences.addons, list(bpy.context.preferences.addons.keys())
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
assert bpy.ops.ocean_gerstner.add(vertex_resolution=16) == {"FINISHED"}
obj = bpy.context.view_layer.objects.active
mod = sys.modules[name + ".blender.presets_io"]
user = str(mod.user_dir())
assert user.startswith(os.environ["BLENDER_USER_RESOURCES"]), user
bpy.context.scene.frame_set(5)
assert obj.ocean_gerstner.last_error == "", obj.ocean_gerstner.last_error
# a bake over two worker processes, which import the package under its extension name
scene = bpy.context.scene
scene.frame_start, scene.frame_end = 1, 4
out = os.path.join(os.environ["BLENDER_USER_RESOURCES"], "bake")
manifest = sys.modules[name + ".blender.bake"].bake(obj, scene, folder=out, jobs=2)
exrs = [f for f in os.listdir(out) if f.endswith(".exr")]
assert len(exrs) == 4 * len(manifest["fields"]), exrs
print("INSTALLED", user)
"""


def test_extension_builds_validates_installs_and_enables(tmp_path):
    """Built and validated by the Blender under test: this interpreter's bpy wheel, its own
    blender_ext.py and tags, then installed into it."""
    build = subprocess.run(
        ["bash", str(ROOT / "scripts" / "build_extension.sh"), str(tmp_path / "dist")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=dict(os.environ, OCEAN_BUILD_PYTHON=sys.executable),
        timeout=SUBPROCESS_TIMEOUT,
    )
    assert build.returncode == 0, build.stderr
    zip_path = pathlib.Path(build.stdout.strip().splitlines()[-1])
    assert zip_path.is_file() and zip_path.suffix == ".zip"
    assert "Success parsing TOML" in build.stderr  # the validate step ran and passed
    # ...by the extension CLI of this interpreter's wheel:
    assert f"extension CLI: {sysconfig.get_paths()['platlib']}/bpy/" in build.stderr
    script = tmp_path / "install.py"
    script.write_text(INSTALL)
    proc = run_python(
        [str(script), str(zip_path)], env={"BLENDER_USER_RESOURCES": str(tmp_path / "user")}
    )
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    assert "INSTALLED" in proc.stdout
    installed = tmp_path / "user" / "extensions" / "user_default" / "ocean_gerstner"
    assert (installed / "blender_manifest.toml").is_file()
    assert (installed / "presets" / "moderate_sea.json").is_file()
    # the bundled wheel of this platform, installed where Blender puts extensions' wheels
    site = tmp_path / "user" / "extensions" / ".local" / "lib" / "python3.11" / "site-packages"
    assert list(site.glob("OpenEXR*.so")) or list(site.glob("OpenEXR*.pyd"))


def test_a_failing_script_exits_1_with_its_traceback_on_every_blender():
    """run_python's scripts leave safely even when they fail with the add-on registered (4.2
    would segfault at exit, 4.5 deadlock): status 1 and the traceback, within the timeout."""
    proc = run_python(
        "import bpy, ocean_gerstner\nocean_gerstner.register()\nraise ValueError('boom')\n"
    )
    assert proc.returncode == 1, proc.stderr
    assert "raise ValueError('boom')" in proc.stderr and "ValueError: boom" in proc.stderr
