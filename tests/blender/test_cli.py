"""The command line refuses bad input clearly, before doing any work."""

import pytest
from bpy_session import run_python

pytestmark = pytest.mark.blender


def cli(*args):
    return run_python(["-m", "ocean_gerstner", *args])


@pytest.mark.parametrize(
    "args, message",
    [
        (["render", "--frames", "9-3"], "frames = '9-3'"),
        (["render", "--frames", "one"], "frames = 'one'"),
        (["render", "--size", "640"], "size = '640'"),
        (["render", "--size", "2x2"], "size = '2x2'"),
        (["render", "--samples", "0"], "samples = '0'"),
        (["render", "--engine", "LUXCORE"], "invalid choice: 'LUXCORE'"),
        (["render", "--model", "TROCHOID"], "invalid choice: 'TROCHOID'"),
        (["render", "--preset", "calm_lake", "--blend", "x.blend"], "not allowed with"),
        (["bake"], "one of the arguments --blend --preset is required"),
        (["bake", "--blend", "x.blend", "--chunk", "3/2"], "chunk = '3/2'"),
        (["bake", "--blend", "x.blend", "--jobs", "0"], "jobs = '0'"),
        ([], "required"),
    ],
)
def test_bad_arguments_exit_2_with_a_message(args, message):
    proc = cli(*args)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr


def test_unknown_preset_and_missing_blend_exit_1_naming_them(tmp_path):
    proc = cli("render", "--preset", "mill_pond", "--out", str(tmp_path))
    assert proc.returncode == 1
    assert "unknown preset 'mill_pond'" in proc.stderr and "moderate_sea" in proc.stderr
    proc = cli("render", "--blend", str(tmp_path / "none.blend"), "--out", str(tmp_path))
    assert proc.returncode == 1 and "none.blend" in proc.stderr and "is not a file" in proc.stderr
    assert list(tmp_path.iterdir()) == []
    assert "Traceback" not in proc.stderr


def test_presets_lists_the_shipped_presets():
    proc = cli("presets")
    assert proc.returncode == 0, proc.stderr
    names = [line.split()[0] for line in proc.stdout.splitlines() if line and line[0] != " "]
    for name in (
        "calm_lake",
        "moderate_sea",
        "north_atlantic_storm",
        "tropical_swell",
        "shallow_lagoon",
        "seed_report",
    ):
        assert name in names


def test_render_says_which_froude_scale_the_report_model_uses(tmp_path):
    proc = cli(
        "render",
        "--preset",
        "moderate_sea",
        "--model",
        "SEED_REPORT",
        "--frames",
        "1",
        "--size",
        "16x9",
        "--samples",
        "1",
        "--out",
        str(tmp_path),
    )
    assert proc.returncode == 0, proc.stderr[-3000:]
    # moderate_sea's plane is 256 m: 64 times the report's 4 units, so time runs sqrt(64) slower.
    assert "Ocean: SEED_REPORT, Froude scale s = 64: lengths × 64, time × 8\n" in proc.stdout


@pytest.mark.parametrize("software", [True, False])
def test_eevee_on_software_gl_renders_without_anisotropic_filtering(scene, monkeypatch, software):
    """Only EEVEE renders on software GL lose the anisotropic filter, and only while they run;
    Cycles and a GPU keep the user's preference."""
    import bpy

    from ocean_gerstner import cli

    monkeypatch.setattr(cli, "software_gl", lambda: software)
    system = bpy.context.preferences.system
    system.anisotropic_filter = "FILTER_4"
    for engine in ("EEVEE", "CYCLES"):
        cli.configure(scene, engine)
        said = []
        with cli.texture_filtering(scene, log=said.append):
            during = system.anisotropic_filter
        off = software and engine == "EEVEE"
        assert during == ("FILTER_0" if off else "FILTER_4") and bool(said) == off
        assert system.anisotropic_filter == "FILTER_4"
    system.anisotropic_filter = "FILTER_2"  # Blender's default, for the tests after this one
