"""The add-on's public Python API for scripts and other add-ons; importing it needs no bpy (the
Blender glue loads on the first call)."""


def sample(ocean_obj, points, frame=None, velocity=True, scene=None, render=None):
    """The sea of ocean object `ocean_obj` above world points `points` (M, 2) or (M, 3) (z is
    ignored: the surface is a height field over world xy) at scene frame `frame` (float,
    default the scene's current (sub)frame). Returns a blender.surface.OceanSample with `height`
    (M,) world z of the surface, `position` (M, 3), `displacement`, unit `normal` and `velocity`
    (M, 3, world units per scene second; None with velocity=False), `jacobian` and `converged`.

    It answers from the ocean's own engine, the one its frame handler writes to the mesh (FFT,
    Gerstner or the report's set at the mesh's level of detail; the render engine while
    rendering unless `render` is given), exactly (core.query: the choppy surface's inverse, not
    the mesh's interpolation), through the object's evaluated world transform (`matrix_world`:
    after moving it from a script, `view_layer.update()` first; upright: rotated about Z only)
    and its time offset and speed. The sea continues beyond the mesh's edges. Raises
    ValueError for a non-ocean, bad points or settings the engine refuses."""
    from .blender import surface

    return surface.sample(ocean_obj, points, frame, velocity, scene, render)
