"""The wave models behind one interface, and the registry that lists them.

A consumer (the Blender updater, the panel, the CLI, the benchmarks) asks the registry for a
model class by name and then only talks to the interface: choose the detail a mesh can show,
build an engine, prepare it for the mesh's fixed rest points, evaluate fields at time t, keep
persistent foam. Nothing outside this module branches on a model's name; a new model is one
subclass of WaveModel and one entry in REGISTRY.
"""

import dataclasses
import functools

import numpy as np

from . import foam, lattice, lod
from .fft_ocean import FFTOcean
from .gerstner import WaveSet, point_table_bytes
from .params import OceanParams
from .sampling import GridSampler

FIELDS = ("displacement", "normal")  # what every frame writes to the mesh
POINT_TABLE_BUDGET = 256 * 2**20  # bytes: 256² vertices × 512 waves of cos/sin(k·x) tables

# Names of the settings a model may read (the Blender properties of the same names).
SPECTRUM_SETTINGS = frozenset(
    {"spectrum", "wind_speed", "wind_direction", "fetch", "depth", "spreading", "swell", "seed"}
)


@dataclasses.dataclass(frozen=True)
class Detail:
    """What a model evaluates for one mesh after level of detail."""

    params: OceanParams | None  # with the FFT resolution the tile uses; None: no spectrum read
    wave_count: int  # Gerstner waves drawn from the spectrum
    min_wavelength: float  # m: shorter waves are not drawn (they would alias on the mesh)
    vertex_spacing: float  # m
    limited_by_mesh: bool  # the resolution was lowered to what the mesh can show


class WaveModel:
    """One wave model. Subclasses set the class attributes and implement the methods below."""

    name = ""  # registry key, stored in .blend files and presets: never rename
    label = ""
    description = ""
    settings = frozenset()  # the settings it reads besides mesh, time and foam
    tiled = False  # evaluates a periodic tile, returned as evaluate()["tile"]

    def __init__(self, detail, steepness):
        self.detail = detail

    @classmethod
    def choose_detail(cls, params, vertex_spacing, wave_count, tolerance=None):
        """The Detail for a mesh with this vertex spacing (m); `tolerance` (a fraction of Hs,
        or None for the user's values) lets the error budget of core.lod choose instead."""
        return _choose_detail(cls, params, float(vertex_spacing), int(wave_count), tolerance)

    @classmethod
    def _detail(cls, params, spacing, wave_count, tolerance):
        return Detail(params, wave_count, lod.min_wavelength(spacing), spacing, False)

    @classmethod
    def key(cls, detail, steepness):
        """What identifies an engine built from (detail, steepness): equal keys, equal engines."""
        return (cls.name, detail.params)

    @classmethod
    def describe(cls, detail):
        """One line for the panel: what the engine evaluates."""
        return ""

    def prepare(self, points_xy):
        """What evaluate() needs for fixed (M, 2) rest points (a mesh), built once per mesh."""
        raise NotImplementedError

    def foam_history(self, prepared, threshold, decay_time):
        """Persistent foam (core.foam.FoamHistory) for the prepared points."""
        raise NotImplementedError

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True):
        """Fields at time t (s) on the prepared points, float32: "displacement" (M, 3), or
        "position" (M, 3) (rest point plus displacement) where the model adds the rest points
        itself, unit "normal" (M, 3), "foam" (M,) or None, "jacobian" (M,) when asked, and
        "tile": for a tiled model asked for it (tile=True), the fields on a grid over one tile
        (with "jacobian" when asked, and "foam"), else None. The arrays may be the prepared
        state's own buffers, valid until its next evaluation."""
        raise NotImplementedError


@functools.lru_cache(maxsize=64)  # the lod integrals take tenths of a second; frames need none
def _choose_detail(cls, params, spacing, wave_count, tolerance):
    return cls._detail(params, spacing, wave_count, tolerance)


class FFTModel(WaveModel):
    name = "FFT"
    label = "FFT"
    description = "Tessendorf FFT tile, summed exactly at the vertices, tiling across large planes"
    settings = SPECTRUM_SETTINGS | {"choppiness", "tile_size", "resolution", "tolerance"}
    tiled = True

    def __init__(self, detail, steepness):
        super().__init__(detail, steepness)
        self.ocean = FFTOcean(detail.params)

    @classmethod
    def _detail(cls, params, spacing, wave_count, tolerance):
        # The tile never exceeds the resolution the mesh can show (at an FFT-friendly size).
        mesh_n = lod.fast_size(lod.mesh_resolution(params.tile_size, spacing, power_of_two=False))
        wanted = params.resolution
        if tolerance is not None:
            wanted = lod.fft_resolution(params, tolerance, spacing)
        resolution = min(wanted, mesh_n)
        return Detail(
            dataclasses.replace(params, resolution=resolution),
            wave_count,
            lod.min_wavelength(spacing),
            spacing,
            limited_by_mesh=resolution < wanted,
        )

    @classmethod
    def describe(cls, detail):
        n = detail.params.resolution
        note = " (mesh limit)" if detail.limited_by_mesh else ""
        return f"FFT {n}², {detail.params.tile_size / n:.3g} m cells{note}"

    def prepare(self, points_xy):
        return _FFTPoints(self.ocean, points_xy)

    def foam_history(self, prepared, threshold, decay_time):
        # Foam is a function of J at the points themselves: the history keeps J there.
        return foam.FoamHistory(prepared.jacobian, threshold=threshold, decay_time=decay_time)

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True):
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        if prepared.exact is not None:
            out = prepared.exact.evaluate(t, fields, positions=True)
        else:
            grid = self.ocean.evaluate(t, fields=fields, dtype=np.float32)
            out = {name: prepared.sampler(value) for name, value in grid.items()}
            if not prepared.sampler.on_grid:  # bilinear blends of unit vectors are a little short
                out["normal"] /= np.linalg.norm(out["normal"], axis=1, keepdims=True)
            out["position"] = np.add(out.pop("displacement"), prepared.rest, out=prepared.rest_out)
        if foam_history is None:
            out["foam"] = None
        else:
            out["foam"] = foam_history(t, out["jacobian"], out=prepared.foam_out)
        out["tile"] = self._tile(prepared, t, out, jacobian, foam_history) if tile else None
        return out

    def _tile(self, prepared, t, out, jacobian, foam_history):
        """The fields on the tile's node grid ([a, b] at (a, b)·L/R): the mesh's own values
        where its vertices cover the tile's nodes, else the tile evaluated (and its own foam)."""
        exact = prepared.exact
        if exact is not None:
            n = self.ocean.resolution

            def order(a):
                return exact.tile_order(a, n)

            pos = order(out["position"])
            if pos is not None:
                disp = order(exact.last_displacement())
                grid = {"displacement": disp, "normal": order(out["normal"])}
                if jacobian:
                    grid["jacobian"] = order(out["jacobian"])
                if out["foam"] is not None:
                    grid["foam"] = order(out["foam"])
                return grid
        fields = FIELDS + (("jacobian",) if jacobian or foam_history is not None else ())
        grid = self.ocean.evaluate(t, fields=fields, dtype=np.float32)
        if foam_history is not None:
            grid["foam"] = prepared.tile_foam(self.ocean, foam_history)(t, grid["jacobian"])
        return grid


class _FFTPoints:
    """FFTModel's state for fixed rest points: the tile's Fourier sum evaluated exactly at the
    vertices of a regular grid (core.lattice), or for other points the tile sampled bilinearly."""

    def __init__(self, ocean, points_xy):
        pts = np.asarray(points_xy, dtype=np.float64)
        self.rest = np.zeros((len(pts), 3), dtype=np.float32)
        self.rest[:, :2] = pts
        self.foam_out = np.empty(len(pts), dtype=np.float32)  # this frame's foam, reused
        self.exact = None
        grid = lattice.regular_grid(pts)
        if grid is not None:
            try:
                self.exact = lattice.GridEvaluator(ocean, grid)
            except ValueError:  # no lattice holds this grid: sample the tile
                pass
        self.sampler = None
        if self.exact is None:
            self.sampler = GridSampler(pts, ocean.tile_size, ocean.resolution)
            self._ocean = ocean
            self.rest_out = np.empty_like(self.rest)
        self._tile_foam = None

    def jacobian(self, t):
        """J at the points at time t: a fresh float32 (M,) array."""
        if self.exact is not None:
            return self.exact.evaluate(t, ("jacobian",), reuse=False)["jacobian"]
        j = self._ocean.evaluate(t, fields=("jacobian",), dtype=np.float32)["jacobian"]
        return self.sampler(j)

    def tile_foam(self, ocean, like):
        """Persistent foam on the tile's own grid, with the settings of the history `like`."""
        if self._tile_foam is None:

            def jacobian_at(s):
                return ocean.evaluate(s, fields=("jacobian",), dtype=np.float32)["jacobian"]

            self._tile_foam = foam.FoamHistory(
                jacobian_at, like.threshold, like.softness, like.decay_time
            )
        return self._tile_foam


class _WaveSetModel(WaveModel):
    """A fixed set of Gerstner waves evaluated at the mesh's own points (no tile)."""

    def __init__(self, detail, steepness):
        super().__init__(detail, steepness)
        self.waves = self._waves(detail, steepness)

    def _waves(self, detail, steepness):
        raise NotImplementedError

    def prepare(self, points_xy):
        """The cos/sin table of the points (a matrix product per frame), or the points
        themselves when that table would exceed POINT_TABLE_BUDGET (direct sums, no table)."""
        if point_table_bytes(len(points_xy), len(self.waves)) <= POINT_TABLE_BUDGET:
            return self.waves.at(points_xy)
        return _DirectSums(self.waves, points_xy)

    def foam_history(self, prepared, threshold, decay_time):
        def jacobian_at(s):
            return prepared.evaluate(s, fields=("jacobian",), dtype=np.float32)["jacobian"]

        return foam.FoamHistory(jacobian_at, threshold=threshold, decay_time=decay_time)

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True):
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        out = prepared.evaluate(t, fields=fields, dtype=np.float32)
        out["foam"] = None if foam_history is None else foam_history(t, out["jacobian"])
        out["tile"] = None
        return out


class GerstnerModel(_WaveSetModel):
    name = "GERSTNER"
    label = "Gerstner"
    description = "A sum of Gerstner waves drawn from the spectrum"
    settings = SPECTRUM_SETTINGS | {"wave_count", "steepness", "tolerance"}

    @classmethod
    def _detail(cls, params, spacing, wave_count, tolerance):
        if tolerance is not None:
            wave_count = lod.gerstner_count(params, tolerance, spacing)
        return Detail(params, wave_count, lod.min_wavelength(spacing), spacing, False)

    @classmethod
    def key(cls, detail, steepness):
        return (cls.name, detail.params, detail.wave_count, steepness, detail.min_wavelength)

    @classmethod
    def describe(cls, detail):
        return f"{detail.wave_count} waves ≥ {detail.min_wavelength:.3g} m"

    def _waves(self, detail, steepness):
        return WaveSet.from_spectrum(
            detail.params,
            count=detail.wave_count,
            steepness=steepness,
            min_wavelength=detail.min_wavelength,
        )


class ReportModel(_WaveSetModel):
    name = "SEED_REPORT"
    label = "Seed report"
    description = "The report's four-wave Gerstner set with its printed formulas (eq. 2.2.2-2.2.5)"

    @classmethod
    def _detail(cls, params, spacing, wave_count, tolerance):
        return Detail(None, 0, 0.0, spacing, False)  # fixed constants: nothing to choose

    @classmethod
    def key(cls, detail, steepness):
        return (cls.name,)

    def _waves(self, detail, steepness):
        return WaveSet.seed_report()


class _DirectSums:
    """A wave set at fixed points without a table: PointEvaluator's interface, direct sums."""

    def __init__(self, waves, points_xy):
        self._waves = waves
        self._points = np.ascontiguousarray(points_xy, dtype=np.float64)

    def evaluate(self, t, fields, dtype):
        return self._waves.evaluate(self._points, t, fields=fields, dtype=dtype)


REGISTRY = {cls.name: cls for cls in (FFTModel, GerstnerModel, ReportModel)}
DEFAULT = FFTModel.name


def get(name):
    """The model class registered as `name`, or ValueError naming the known ones."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"model = {name!r} is not one of {', '.join(REGISTRY)}") from None


def names():
    return tuple(REGISTRY)
