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

from . import cascades, foam, lattice, lod, loop, ranges, report_waves
from .fft_ocean import FFTOcean, unit_vectors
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
    loop_period: float = 0.0  # s: the sea repeats after this (core.loop); 0 = no loop
    scale: float = 1.0  # Froude scale of fixed-constant waves (the report's): lengths × s


class WaveModel:
    """One wave model. Subclasses set the class attributes and implement the methods below."""

    name = ""  # registry key, stored in .blend files and presets: never rename
    label = ""
    description = ""
    settings = frozenset()  # the settings it reads besides mesh, time and foam
    tiled = False  # evaluates a periodic tile, returned as evaluate()["tile"]
    textured = False  # drawn on the horizon mesh from per-frame images (blender/horizon_mesh.py)
    finer_render = True  # renders use the render resolution (False: the viewport's detail)
    options = ()  # settings beyond OceanParams that choose_detail takes as keywords

    def __init__(self, detail, steepness):
        self.detail = detail

    @classmethod
    def choose_detail(cls, params, vertex_spacing, wave_count, tolerance=None, plane_size=None):
        """The Detail for a mesh with this vertex spacing (m); `tolerance` (a fraction of Hs,
        or None for the user's values) lets the error budget of core.lod choose instead.
        `plane_size` (m, the plane's side) is read by models whose scale follows the plane."""
        detail = _choose_detail(cls, params, float(vertex_spacing), int(wave_count), tolerance)
        return dataclasses.replace(detail, loop_period=params.loop_period)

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

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True, reuse=False):
        """Fields at time t (s) on the prepared points, float32: "displacement" (M, 3), or
        "position" (M, 3) (rest point plus displacement) where the model adds the rest points
        itself, unit "normal" (M, 3), "foam" (M,) or None, "jacobian" (M,) when asked, and
        "tile": for a tiled model asked for it (tile=True), the fields on a grid over one tile
        (with "jacobian" when asked, and "foam"), else None. With reuse=True the arrays may be
        the prepared state's own buffers, valid until its next evaluation (the frame handler,
        which writes them out at once); by default they are the caller's to keep."""
        raise NotImplementedError

    def tile_foam_history(self, threshold, decay_time):
        """A tiled model's persistent foam on its tile's node grid, for tile()."""
        raise NotImplementedError(f"the {self.label} model has no tile")

    def tile(self, t, foam_history=None, jacobian=False):
        """A tiled model's fields on its tile's node grid alone ([a, b] at (a, b)·L/R, float32),
        no points evaluated: what a bake of the tile stores. "foam" with a `foam_history` (from
        tile_foam_history()); "jacobian" when asked or needed for the foam."""
        raise NotImplementedError(f"the {self.label} model has no tile")

    def surface(self):
        """The core model this engine evaluates, for core.query (a query.Surface, or a model
        with an adapter there): surface queries at world points answer from the same waves."""
        raise NotImplementedError(f"the {self.label} model answers no surface queries")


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
        return foam.FoamHistory(
            prepared.jacobian,
            threshold=threshold,
            decay_time=decay_time,
            period=self.detail.loop_period,
        )

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True, reuse=False):
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        if prepared.exact is not None:
            out = prepared.exact.evaluate(t, fields, positions=True, reuse=reuse)
        else:
            grid = self.ocean.evaluate(t, fields=fields, dtype=np.float32)
            out = {name: prepared.sampler(value) for name, value in grid.items()}
            if not prepared.sampler.on_grid:  # bilinear blends of unit vectors are a little short
                n = out["normal"]  # component by component (over the (M, 3) axis: 8× slower)
                unit_vectors(n[:, 0], n[:, 1], n[:, 2], np.float32, out=n)  # a fresh array
            into = prepared.rest_out if reuse else None
            out["position"] = np.add(out.pop("displacement"), prepared.rest, out=into)
        if foam_history is None:
            out["foam"] = None
        else:
            into = prepared.foam_out if reuse else None
            out["foam"] = foam_history(t, out["jacobian"], out=into)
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
        tile_foam = None if foam_history is None else prepared.tile_foam(self.ocean, foam_history)
        return self.tile(t, tile_foam, jacobian)

    def tile_foam_history(self, threshold, decay_time):
        return _tile_foam_history(
            self.ocean, threshold, foam.SOFTNESS, decay_time, self.detail.loop_period
        )

    def tile(self, t, foam_history=None, jacobian=False):
        fields = FIELDS + (("jacobian",) if jacobian or foam_history is not None else ())
        grid = self.ocean.evaluate(t, fields=fields, dtype=np.float32)
        if foam_history is not None:
            grid["foam"] = foam_history(t, grid["jacobian"])
        return grid

    def surface(self):
        return self.ocean


def _tile_foam_history(ocean, threshold, softness, decay_time, period):
    def jacobian_at(s):
        return ocean.evaluate(s, fields=("jacobian",), dtype=np.float32)["jacobian"]

    return foam.FoamHistory(jacobian_at, threshold, softness, decay_time, period=period)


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
            self._tile_foam = _tile_foam_history(
                ocean, like.threshold, like.softness, like.decay_time, like.period
            )
        return self._tile_foam

    def surface(self):
        return self.ocean


class _WaveSetModel(WaveModel):
    """A fixed set of Gerstner waves evaluated at the mesh's own points (no tile)."""

    def __init__(self, detail, steepness):
        super().__init__(detail, steepness)
        self.waves = loop.looped(self._waves(detail, steepness), detail.loop_period)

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

        return foam.FoamHistory(
            jacobian_at, threshold=threshold, decay_time=decay_time, period=self.detail.loop_period
        )

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True, reuse=False):
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        out = prepared.evaluate(t, fields=fields, dtype=np.float32)
        out["foam"] = None if foam_history is None else foam_history(t, out["jacobian"])
        out["tile"] = None
        return out

    def surface(self):
        return self.waves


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
    def choose_detail(cls, params, vertex_spacing, wave_count, tolerance=None, plane_size=None):
        # Fixed constants: only the Froude scale is chosen, from the plane (none given: s = 1).
        scale = 1.0 if plane_size is None else report_waves.froude_scale(plane_size)
        loop_period = params.loop_period if params is not None else 0.0
        return Detail(
            None, 0, 0.0, float(vertex_spacing), False, loop_period=loop_period, scale=scale
        )

    @classmethod
    def key(cls, detail, steepness):
        return (cls.name, detail.scale, detail.loop_period)

    @classmethod
    def describe(cls, detail):
        s = detail.scale
        text = (
            "Froude scale s = 1: as printed"
            if s == 1.0
            else f"Froude scale s = {s:.3g}: lengths × {s:.3g}, time × {s**0.5:.3g}"
        )
        waves = WaveSet.seed_report(s)
        wavelength = 2.0 * np.pi / np.hypot(*waves.wavevector.T)
        aliased = int(np.sum(wavelength < 2.0 * detail.vertex_spacing))
        if aliased:
            text += f"; {aliased} of {len(waves)} waves alias (shorter than 2 vertex spacings)"
        return text

    def _waves(self, detail, steepness):
        return WaveSet.seed_report(detail.scale)


@functools.lru_cache(maxsize=8)  # validation, the panel and the engines share one per sea
def _cascade_ocean(params, count, largest):
    return cascades.CascadeOcean(params, count=count, sizes=largest if largest > 0 else None)


class _DirectSums:
    """A wave set at fixed points without a table: PointEvaluator's interface, direct sums."""

    def __init__(self, waves, points_xy):
        self._waves = waves
        self._points = np.ascontiguousarray(points_xy, dtype=np.float64)

    def evaluate(self, t, fields, dtype):
        return self._waves.evaluate(self._points, t, fields=fields, dtype=dtype)


@dataclasses.dataclass(frozen=True)
class CascadeDetail(Detail):
    count: int = cascades.DEFAULT_COUNT
    largest: float = 0.0  # m, the largest tile; 0: sizes from the spectrum


class CascadeModel(WaveModel):
    """core.cascades.CascadeOcean behind the model interface. Blender draws it on the horizon
    mesh from per-frame images (`textured`); prepare/evaluate are the CPU path (a
    CascadeSampler at the points), the second method the tests hold the images to."""

    name = "CASCADES"
    label = "FFT Cascades"
    description = "Up to four incommensurate FFT tiles summed: no repetition, waves to the horizon"
    settings = SPECTRUM_SETTINGS | {"choppiness", "resolution", "cascade_count", "cascade_size"}
    options = ("cascade_count", "cascade_size")
    textured = True
    # The render grid of the last cascade would only move close-range slope from the roughness
    # into its textures (moderate sea, 128² → 256²: Hs +0.06 %, resolved mss 17 → 21 % of
    # Cox–Munk's; the mesh keeps the 128² spacing) for 1.6–1.8× the frame cost (bench/horizon.py).
    finer_render = False

    def __init__(self, detail, steepness):
        super().__init__(detail, steepness)
        self.ocean = _cascade_ocean(detail.params, detail.count, detail.largest)

    @classmethod
    def check_options(cls, cascade_count=cascades.DEFAULT_COUNT, cascade_size=0.0):
        """(count, largest tile) validated against core.ranges; a size in (0, 0.01) m is
        refused like any other out-of-range value (0 alone means "from the spectrum")."""
        count = ranges.check("cascade_count", cascade_count)
        size = ranges.check("cascade_size", cascade_size)
        low = ranges.RANGES["tile_size"].low
        if 0.0 < size < low:
            raise ValueError(
                f"cascade_size = {cascade_size!r} is outside the allowed range 0 (from the "
                f"spectrum) or [{low:g}, {ranges.RANGES['cascade_size'].high:g}] m"
            )
        return count, size

    @classmethod
    def choose_detail(
        cls, params, vertex_spacing, wave_count, tolerance=None, plane_size=None, **options
    ):
        count, size = cls.check_options(**options)
        try:  # the sizes and grids this makes must hold: refuse them now, naming the settings
            _cascade_ocean(params, count, size)
        except ValueError as exc:
            raise ValueError(f"cascade_count = {count}, cascade_size = {size:g}: {exc}") from None
        return CascadeDetail(
            params, 0, 0.0, float(vertex_spacing), False, count=count, largest=size
        )

    @classmethod
    def key(cls, detail, steepness):
        return (cls.name, detail.params, detail.count, detail.largest)

    @classmethod
    def describe(cls, detail):
        ocean = _cascade_ocean(detail.params, detail.count, detail.largest)
        tiles = ", ".join(f"{s:.4g} m" for s in ocean.sizes)
        levels = ", ".join(f"{lv.size:.4g} m" for lv in ocean.detail.levels)
        return f"{detail.count} cascades: {tiles}" + (f"; normal detail {levels}" if levels else "")

    def prepare(self, points_xy):
        spacing = self.detail.vertex_spacing
        return self.ocean.sampler(points_xy, footprint=spacing if spacing > 0 else None)

    def foam_history(self, prepared, threshold, decay_time):
        return self.ocean.foam_history(prepared, threshold=threshold, decay_time=decay_time)

    def evaluate(self, prepared, t, foam_history=None, jacobian=False, tile=True, reuse=False):
        want_jacobian = jacobian or foam_history is not None
        fields = FIELDS + (("jacobian",) if want_jacobian else ())
        out = prepared.evaluate(t, fields, dtype=np.float32)
        out["foam"] = None if foam_history is None else foam_history(t, out["jacobian"])
        out["tile"] = None
        return out


REGISTRY = {cls.name: cls for cls in (FFTModel, GerstnerModel, ReportModel, CascadeModel)}
DEFAULT = FFTModel.name


def get(name):
    """The model class registered as `name`, or ValueError naming the known ones."""
    try:
        return REGISTRY[name]
    except KeyError:
        raise ValueError(f"model = {name!r} is not one of {', '.join(REGISTRY)}") from None


def names():
    return tuple(REGISTRY)
