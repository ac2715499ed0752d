"""An ocean's look in one call: its water material (node group, OSL surface when Cycles renders
with OSL) and its sea floor, made to match its settings. Called by the operators and by the
shading settings' update callbacks."""

import bpy

from . import floor, material, osl


def ensure(obj, scene=None, collection=None):
    """Build or update the water material and floor of the ocean `obj`; returns the material.
    The floor goes into `collection` (default: the ocean's first collection)."""
    settings = obj.ocean_gerstner
    mat = material.ensure_water_material(settings)
    osl.apply(mat, settings, scene if scene is not None else bpy.context.scene)
    if collection is None and obj.users_collection:
        collection = obj.users_collection[0]
    if collection is not None:
        floor.ensure_floor(obj, collection)
    return mat
