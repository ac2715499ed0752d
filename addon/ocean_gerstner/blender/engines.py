"""Wave engines keyed by parameter set, evaluated at mesh rest points (numpy only, no bpy).

The updater keeps one OceanEngine per distinct parameter set, so h̃0 (FFT) or the wave set
(Gerstner) is built once and every frame only evaluates it.
"""

import collections

import numpy as np

from ..core import FFTOcean, GridSampler, WaveSet, foam
from ..core.gerstner import point_table_bytes

FIELDS = ("displacement", "normal")
POINT_TABLE_BUDGET = 256 * 2**20  # bytes: 256² vertices × 512 waves


class OceanEngine:
    """The engine of one model + parameter set. `key` identifies it in the cache."""

    def __init__(self, model, params, wave_count=64, steepness=0.6, min_wavelength=0.0):
        self.model = model
        self.params = params
        if model == "FFT":
            self._source = FFTOcean(params)
        elif model == "GERSTNER":
            self._source = WaveSet.from_spectrum(
                params, count=wave_count, steepness=steepness, min_wavelength=min_wavelength
            )
        elif model == "SEED_REPORT":
            self._source = WaveSet.seed_report()
        else:
            raise ValueError(f"model = {model!r} is not one of FFT, GERSTNER, SEED_REPORT")

    def sampler(self, points_xy):
        """What evaluate() needs per mesh: the FFT tile's gather table; for wave sets the
        cos/sin table of the points (a matrix product per frame), or the points themselves
        when that table would exceed POINT_TABLE_BUDGET (direct sums, slower, no table)."""
        if self.model == "FFT":
            return GridSampler(points_xy, self.params.tile_size, self.params.resolution)
        if point_table_bytes(len(points_xy), len(self._source)) <= POINT_TABLE_BUDGET:
            return self._source.at(points_xy)
        return _DirectSums(self._source, points_xy)

    def foam_history(self, sampler, threshold, decay_time):
        """Persistent foam for the sampler's points; FFT foam lives on the tile grid."""
        if self.model == "FFT":

            def jacobian_at(s):
                return self._source.evaluate(s, fields=("jacobian",), dtype=np.float32)["jacobian"]
        else:

            def jacobian_at(s):
                return sampler.evaluate(s, fields=("jacobian",), dtype=np.float32)["jacobian"]

        return foam.FoamHistory(jacobian_at, threshold=threshold, decay_time=decay_time)

    def evaluate(self, sampler, t, foam_history=None, jacobian=False):
        """Fields at time t (s) on the sampler's points: "displacement" (M, 3), unit "normal"
        (M, 3), "foam" (M,) or None, and "tile": for FFT the tile-grid fields (with "jacobian"
        when asked, and "foam" (N, N)) the per-frame images are made from, else None and the
        per-point "jacobian" (M,) when asked. Only what the mesh shows is gathered onto it."""
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        if self.model == "FFT":
            grid = self._source.evaluate(t, fields=fields, dtype=np.float32)
            if foam_history is not None:
                grid["foam"] = foam_history(t, grid["jacobian"])
            out = {name: sampler(grid[name]) for name in FIELDS + ("foam",) if name in grid}
            if not sampler.on_grid:  # bilinear blends of unit vectors are a little short
                out["normal"] /= np.linalg.norm(out["normal"], axis=1, keepdims=True)
            out.setdefault("foam", None)
            out["tile"] = grid
            return out
        out = sampler.evaluate(t, fields=fields, dtype=np.float32)
        out["foam"] = None if foam_history is None else foam_history(t, out["jacobian"])
        out["tile"] = None
        return out


class _DirectSums:
    """A wave set at fixed points without a table: PointEvaluator's interface, direct sums."""

    def __init__(self, waves, points_xy):
        self._waves = waves
        self._points = np.ascontiguousarray(points_xy, dtype=np.float64)

    def evaluate(self, t, fields, dtype):
        return self._waves.evaluate(self._points, t, fields=fields, dtype=dtype)


class EngineCache:
    """A small LRU of OceanEngines by what they are built from."""

    def __init__(self, capacity=8):
        self._engines = collections.OrderedDict()
        self._capacity = capacity

    def get(self, model, detail, steepness):
        """(key, engine) for a model and a detail.Detail; built on first use."""
        params, wave_count, shortest = detail.params, detail.wave_count, detail.min_wavelength
        if model != "GERSTNER":  # the Gerstner-only settings must not split the cache
            wave_count, steepness, shortest = 0, 0.0, 0.0
        if model == "SEED_REPORT":
            params = None
        key = (model, params, wave_count, steepness, shortest)
        engine = self._engines.get(key)
        if engine is None:
            engine = OceanEngine(model, params, wave_count, steepness, shortest)
            self._engines[key] = engine
            while len(self._engines) > self._capacity:
                self._engines.popitem(last=False)
        self._engines.move_to_end(key)
        return key, engine

    def clear(self):
        self._engines.clear()
