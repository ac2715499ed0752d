"""What the updater keeps between frames: one OceanRuntime per ocean mesh, and the add-on's
global flags. Everything here is a cache of pure functions of (settings, time), so clear()
(file load, undo, unregister) changes speed only, never a frame.
"""

import collections

import numpy as np

ENGINE_CAPACITY = 4  # viewport and render engines of an ocean, and the one before an edit


class OceanRuntime:
    """One ocean mesh's engines (by key), its prepared rest points and foam history, and the
    state of its last write (to skip a frame that would write the same)."""

    def __init__(self):
        self._engines = collections.OrderedDict()
        self.prepared_key = None
        self.prepared = None  # the model's per-mesh evaluation state (model.prepare)
        self.foam = None  # core.foam.FoamHistory, or None with foam off
        self.rest = None  # (M, 3) float32 rest positions
        self.no_foam = None  # (M,) float32 zeros, written when foam is off
        self.foam_zeroed = False  # the mesh's foam attribute holds no_foam already
        self.written = None  # state of the last write
        # (render, engine) the updater last evaluated: the sea the ocean shows, for floating
        # objects posed before the next frame's update (blender/surface.py, shown_surface)
        self.shown = None

    def engine(self, model, detail, steepness):
        """(key, engine) of `model` built from (detail, steepness); built on first use."""
        key = model.key(detail, steepness)
        engine = self._engines.get(key)
        if engine is None:
            engine = model(detail, steepness)
            self._engines[key] = engine
            while len(self._engines) > ENGINE_CAPACITY:
                self._engines.popitem(last=False)
        self._engines.move_to_end(key)
        return key, engine

    def prepare(self, key, engine, rest_xy, foam_settings):
        """Prepare `engine` for the mesh's (M, 2) rest points; `key` records for what."""
        self.prepared = engine.prepare(rest_xy)
        self.foam = (
            None if foam_settings is None else engine.foam_history(self.prepared, *foam_settings)
        )
        self.rest = np.zeros((len(rest_xy), 3), dtype=np.float32)
        self.rest[:, :2] = rest_xy
        self.no_foam = np.zeros(len(rest_xy), np.float32)
        self.foam_zeroed = False
        self.prepared_key = key


class _Flags:
    rendering = False  # between render_init and render_complete/cancel: render resolutions
    suspended = False  # settings edits do not trigger updates (batch edits)


flags = _Flags()
_runtimes = {}  # mesh session_uid -> OceanRuntime


def of(mesh):
    """The runtime of an ocean mesh, created on first use."""
    runtime = _runtimes.get(mesh.session_uid)
    if runtime is None:
        runtime = _runtimes[mesh.session_uid] = OceanRuntime()
    return runtime


def clear():
    """Forget every ocean's runtime: session_uids and mesh data are new after a file load, undo
    restores older meshes under the same ones, and unregister must leave nothing behind."""
    _runtimes.clear()


class suspended:
    """Context manager: settings edits inside do not trigger updates (batch edits)."""

    def __enter__(self):
        self._was = flags.suspended
        flags.suspended = True

    def __exit__(self, *exc):
        flags.suspended = self._was
