"""The cascades' slope budget against Cox & Munk (1954): the mss the material carries at every
distance, and the sun glitter a tiny Cycles render shows."""

import math

import numpy as np
import pytest
from bpy_session import read_png

pytestmark = [pytest.mark.blender, pytest.mark.render]


def _cox_munk(u10):
    """Cox & Munk's clean-sea mss, written out here: 0.003 + 5.12e-3·U12.5, U12.5 = 1.02·U10."""
    return 0.003 + 5.12e-3 * 1.02 * u10


@pytest.mark.parametrize("u10", [3.0, 5.0, 10.0, 15.0, 20.0])
def test_shown_plus_roughness_mss_is_cox_munk_at_every_distance(addon, u10):
    """mss(cascades the material shows at distance d) + α² of its roughness, 1 m to 10 km,
    for the default three cascades of a 100 km-fetch JONSWAP sea."""
    from ocean_gerstner.blender import cascade_textures
    from ocean_gerstner.core import OceanParams, cascades

    ocean = cascades.CascadeOcean(OceanParams(wind_speed=u10, fetch=100e3))
    mask_d = cascade_textures.pixel_mask_distances(ocean)
    rows = []
    for d in np.geomspace(1.0, 1e4, 13):
        r, shown, _ = cascade_textures.roughness_at(ocean, d, mask_d)
        total = shown + r**4  # Blender's α = r², isotropic α² = mss
        rows.append((d, shown, r**4, total / _cox_munk(u10)))
        assert 0.75 < total / _cox_munk(u10) < 1.25, (d, shown, r)
    print(f"U10 {u10}: " + ", ".join(f"{d:.3g} m {q:.2f}" for d, _, _, q in rows))


def _glitter(scene_u10, tmp_path):
    import bpy

    from ocean_gerstner import cli

    bpy.ops.wm.read_factory_settings(use_empty=True)
    from ocean_gerstner.blender import runtime

    runtime.clear()
    kwargs = {"preset": "moderate_sea", "model": "CASCADES", "add_sky": False}
    assert bpy.ops.ocean_gerstner.add(wind_speed=scene_u10, foam_enabled=False, **kwargs) == {
        "FINISHED"
    }
    scene = bpy.context.scene
    obj = bpy.context.view_layer.objects.active
    obj.ocean_gerstner.water_color = (0.0, 0.0, 0.0)  # no body light: only the reflection
    scene.world = None  # black: the sun's glitter is all there is
    sun = next(o for o in scene.objects if o.type == "LIGHT")
    sun.rotation_euler = (math.radians(1.0), 0.0, 0.0)  # near the zenith
    sun.data.energy = 1.0
    cam = scene.camera
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 200.0
    cam.location = (0.0, 0.0, 60.0)
    cam.rotation_euler = (0.0, 0.0, 0.0)  # straight down
    cli.configure(scene, "CYCLES", (48, 48), 16, (1, 1), False)
    scene.view_settings.view_transform = "Standard"
    scene.render.image_settings.file_format = "OPEN_EXR"
    scene.render.image_settings.color_mode = "RGB"
    scene.frame_set(1)
    path = tmp_path / f"glitter_{scene_u10:g}.exr"
    scene.render.filepath = str(path)
    bpy.ops.render.render(write_still=True)
    return read_png(path).mean()


def test_glitter_radiance_scales_as_the_inverse_mss(addon, tmp_path):
    """Seen straight down with the sun at the zenith, a surface with isotropic Gaussian slopes
    of variance mss reflects L ∝ p(0) = 1/(π·mss): L(5)/L(15) ≈ mss(15)/mss(5) (Cox–Munk)."""
    low, high = _glitter(5.0, tmp_path), _glitter(15.0, tmp_path)
    expected = _cox_munk(15.0) / _cox_munk(5.0)
    ratio = low / high
    print(
        f"glitter mean radiance U10=5 {low:.4g}, U10=15 {high:.4g}: ratio {ratio:.3f} "
        f"(Cox–Munk inverse mss ratio {expected:.3f})"
    )
    assert abs(ratio / expected - 1.0) < 0.30
