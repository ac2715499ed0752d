"""The package and its core import without Blender, and the core imports only numpy, the
standard library and itself (one direction of imports: glue → core)."""

import ast
import pathlib
import subprocess
import sys

import ocean_gerstner.core

CORE = pathlib.Path(ocean_gerstner.core.__file__).parent


def test_imports_without_bpy():
    # bpy = None in sys.modules makes any `import bpy` raise ImportError.
    code = (
        "import sys; sys.modules['bpy'] = None; import ocean_gerstner, ocean_gerstner.core; "
        "from ocean_gerstner.core import OceanParams, FFTOcean, WaveSet, spectra, dispersion; "
        "print(sorted(m for m, v in sys.modules.items() if m.startswith('bpy') and v))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    assert out.stdout.strip() == "[]"


def test_core_imports_only_numpy_stdlib_and_itself():
    allowed = {"numpy"} | set(sys.stdlib_module_names)
    for path in sorted(CORE.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                roots = {alias.name.split(".")[0] for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level > 0:
                    assert node.level == 1, f"{path.name} imports outside core: {ast.dump(node)}"
                    continue
                roots = {node.module.split(".")[0]}
            else:
                continue
            assert roots <= allowed, f"{path.name} imports {roots - allowed}"
