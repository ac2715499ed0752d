"""Tessendorf's FFT ocean on a periodic tile, normalised so the tile's height variance is m0.

h̃0(k) = (ξr + iξi)/2 · sqrt(S(k)·Δk²), drawn independently for k and −k, and
h̃(k, t) = h̃0(k)·e^{−iωt} + conj(h̃0(−k))·e^{iωt}: the energy drawn at k travels along +k.
Height h = Σ h̃ e^{ik·x}; choppy displacement x → x + λD, D = Σ i(k/|k|) h̃ e^{ik·x} (the sign that
sharpens crests). Normals and the Jacobian come from spectral derivatives of the same sums.
"""

import concurrent.futures
import os
import threading

import numpy as np

from . import checks, dispersion, loop, modes, phase, spectra
from .sampling import GridSampler

FIELDS = ("displacement", "normal", "jacobian")
DEFAULT_MEMORY_BUDGET = 4 * 2**30  # bytes

# Spectral multipliers m(k) of each real field f = Σ m(k)·h̃(k)·e^{ik·x} (λ applied afterwards).
_SPECTRAL = ("h", "dx", "dy", "h_x", "h_y", "dx_x", "dy_y", "dx_y")

# numpy's FFT releases the GIL: from this many grid cells on, the complex transforms are split
# over two threads (below it, thread hand-off costs more than it saves; measured in bench/).
_THREADED_CELLS = 128 * 128
_split = (os.cpu_count() or 1) > 1
_pool = None
_pool_lock = threading.Lock()
# numpy 1.x irfft pads its input to a full complex row (an N×N complex copy per field), so there
# one complex ifft2 per PAIR of real fields is cheaper; numpy 2's pocketfft does not pad.
_PACK_PAIRS = np.lib.NumpyVersion(np.__version__) < "2.0.0"
_BLOCK_BYTES = 64 * 2**10  # write_fields' transform blocks: below glibc's mmap threshold


def split_transforms(enabled):
    """Whether evaluators built from now on split their transforms over two threads. A process
    that shares the cores with siblings doing the same work (a bake worker) turns it off: its
    second thread would only wait for a core a sibling holds (bench/results.md, bake section)."""
    global _split
    _split = bool(enabled)


def threaded(cells):
    """Whether transforms over `cells` grid cells are split over two threads."""
    return _split and cells >= _THREADED_CELLS


def _executor():
    global _pool
    with _pool_lock:
        if _pool is None:
            _pool = concurrent.futures.ThreadPoolExecutor(
                max_workers=2, thread_name_prefix="ocean_gerstner_fft"
            )
        return _pool


def _spectral_needs(fields, chop):
    """Which spectral fields a set of output fields needs; chop = 0 drops every D term."""
    need = set()
    if "displacement" in fields:
        need |= {"h", "dx", "dy"} if chop else {"h"}
    if "normal" in fields:
        need |= {"h_x", "h_y"}
    if chop and ("normal" in fields or "jacobian" in fields):
        need |= {"dx_x", "dy_y", "dx_y"}
    return [name for name in _SPECTRAL if name in need]


def estimate_memory(resolution, fields=FIELDS, chop=True):
    """Peak bytes FFTOcean needs for an N×N tile and these fields: the per-tile tables (~40 B per
    half-spectrum cell), each transformed field's spectrum and result (~48 B per cell), and the
    output arrays with their temporaries (float64)."""
    n2 = float(resolution) ** 2
    spectral = len(_spectral_needs(fields, chop))
    outputs = 3 * ("displacement" in fields) + 3 * ("normal" in fields) + ("jacobian" in fields)
    return int(n2 * (48 + 48 * spectral + 16 * outputs))


class FFTOcean:
    """An FFT ocean for one OceanParams. Everything that depends only on the parameters (wave
    numbers, ω(k), h̃0) is built here once; evaluate(t) only does phases and inverse FFTs."""

    def __init__(self, params, memory_budget=DEFAULT_MEMORY_BUDGET, band=None):
        """`band` = (k_min, k_max) rad/m keeps only the modes with k_min ≤ |k| < k_max (one
        cascade of a larger sea, see cascades.py); None keeps every mode the grid holds."""
        n, size = params.resolution, params.tile_size
        need = estimate_memory(n, FIELDS, params.choppiness > 0)
        if need > memory_budget:
            raise ValueError(
                f"resolution = {n} needs about {need / 2**30:.2f} GiB, over the memory budget of "
                f"{memory_budget / 2**30:.2f} GiB; use a resolution of at most "
                f"{max_resolution(memory_budget, params.choppiness > 0)}"
            )
        self.params = params
        self.resolution = n
        self.tile_size = size
        dk = 2.0 * np.pi / size
        mx = np.fft.fftfreq(n, 1.0 / n).astype(np.int64)[:, None]  # 0..N/2−1, −N/2..−1
        my = np.arange(n // 2 + 1, dtype=np.int64)[None, :]  # half spectrum, ky ≥ 0
        kx, ky = mx * dk, my * dk
        k = np.hypot(kx, ky)
        # The Nyquist modes are their own mirror image on the grid: they cannot travel, and their
        # derivatives are not representable. Drop them with k = 0.
        keep = (k > 0) & (mx != -n // 2) & (my != n // 2)
        if band is not None:
            keep &= (k >= band[0]) & (k < band[1])

        amp = np.sqrt(spectra.wavevector_spectrum(params, kx, ky)) * dk * 0.5 * keep
        amp_mirror = np.sqrt(spectra.wavevector_spectrum(params, -kx, -ky)) * dk * 0.5 * keep
        xr, xi = modes.gaussian_pairs(params.seed, mx, my)
        self._h0 = amp * (xr + 1j * xi)
        xr, xi = modes.gaussian_pairs(params.seed, -mx, -my)
        self._h0_mirror_conj = amp_mirror * (xr - 1j * xi)
        omega = dispersion.angular_frequency(k, params.depth)
        self._omega = loop.quantise(omega, params.loop_period) * keep

        safe_k = np.where(k > 0, k, 1.0)
        ikx, iky = 1j * kx * keep, 1j * ky * keep
        ux, uy = 1j * kx / safe_k * keep, 1j * ky / safe_k * keep
        self._multipliers = {
            "h": None,
            "dx": ux,
            "dy": uy,
            "h_x": ikx,
            "h_y": iky,
            "dx_x": (ikx * ux),
            "dy_y": (iky * uy),
            "dx_y": (iky * ux),
        }
        # h̃(k, t) = h̃0·(c − i s) + conj(h̃0(−k))·(c + i s) = A·c + B·s with c, s = cos, sin(ωt):
        # two real-by-complex products per frame instead of complex exponentials and conj().
        # Per-frame tables are stored transposed, [ky, kx]: see _transform for why.
        self._cos_coef_t = np.ascontiguousarray((self._h0 + self._h0_mirror_conj).T)
        self._sin_coef_t = np.ascontiguousarray((-1j * (self._h0 - self._h0_mirror_conj)).T)
        # ω depends on |k| alone, so a grid holds ~6× fewer distinct ω than modes: wrap and take
        # cos/sin of those only (bit-identical results, a fifth of the float64 trig).
        self._omega_unique, index = np.unique(self._omega, return_inverse=True)
        self._omega_index_t = np.ascontiguousarray(index.reshape(self._omega.shape).T)
        self._multiplier_stacks = {}  # names or pairs -> their multiplier stack, on first use
        self._pair_work = {}  # pair -> write_fields' kept (N, N) buffer
        self._threaded = threaded(n * n)

    @property
    def modes(self):
        """(kx, ky, h0, h0_mirror_conj, omega) on the half spectrum, read-only views: the waves
        this tile sums, for references that evaluate them another way."""
        n, dk = self.resolution, 2.0 * np.pi / self.tile_size
        kx = np.fft.fftfreq(n, 1.0 / n)[:, None] * dk + 0.0 * self._omega
        ky = np.arange(n // 2 + 1)[None, :] * dk + 0.0 * self._omega
        arrays = (kx, ky, self._h0, self._h0_mirror_conj, self._omega)
        views = tuple(a.view() for a in arrays)
        for v in views:
            v.flags.writeable = False
        return views

    def spectrum(self, t):
        """h̃(k, t) on the half spectrum (N, N/2+1), phases wrapped in float64."""
        return self._spectrum_t(t).T

    def _spectrum_t(self, t):
        """h̃(k, t) transposed: (N/2+1, N), [ky, kx]."""
        theta = phase.wrapped(self._omega_unique * t)
        ht = self._cos_coef_t * np.take(np.cos(theta), self._omega_index_t)
        ht += self._sin_coef_t * np.take(np.sin(theta), self._omega_index_t)
        return ht

    def _full_t(self, half_t):
        """The full spectrum [ky, kx] (N, N) of a real field from its half [ky ≥ 0, kx]: row j > N/2
        (ky < 0) holds conj(half_t[N − j, (N − i) mod N]). Slices only, no gather."""
        n = self.resolution
        h = n // 2 + 1
        rows = slice(n // 2 - 1, 0, -1)
        out = np.empty((n, n), dtype=np.complex128)
        out[:h] = half_t
        np.conjugate(half_t[rows, :1], out=out[h:, :1])
        np.conjugate(half_t[rows, :0:-1], out=out[h:, 1:])
        return out

    def _pair_multipliers(self, pairs):
        """(P, N, N) stack of m_a + i·m_b on the full grid, [ky, kx], one per pair (a, b): one
        complex transform of (m_a + i·m_b)·h̃ gives the two real fields a and b as its real and
        imaginary parts."""
        m = self._multiplier_stacks.get(pairs)
        if m is None:
            n = self.resolution
            ones = np.ones((n // 2 + 1, n), dtype=np.complex128)
            m = np.empty((len(pairs), n, n), dtype=np.complex128)
            for i, (a, b) in enumerate(pairs):
                full_a, full_b = (
                    self._full_t(ones if self._multipliers[x] is None else self._multipliers[x].T)
                    for x in (a, b)
                )
                m[i] = full_a + 1j * full_b
            self._multiplier_stacks[pairs] = m
        return m

    def _half_multipliers(self, names):
        """(F, N, N/2+1) stack of the named half-spectrum multipliers (1 for h)."""
        m = self._multiplier_stacks.get(names)
        if m is None:
            m = np.ones((len(names),) + self._omega.shape, dtype=np.complex128)
            for i, name in enumerate(names):
                if self._multipliers[name] is not None:
                    m[i] = self._multipliers[name]
            self._multiplier_stacks[names] = m
        return m

    def spectral_fields(self, t, names):
        """Real N×N fields Σ m(k)·h̃(k,t)·e^{ik·x} for the named multipliers. On numpy 1.x,
        fields go two at a time through one complex transform (its irfft pads every input to a
        full complex row, so a complex ifft2 of the same size costs no more and yields two
        fields); an odd one out, and every field on numpy ≥ 2 (whose irfft does not pad), takes
        an irfft2. With two cores, the transforms run on two threads."""
        names = list(names)
        if not names:
            return {}
        ht_t = self._spectrum_t(t)
        groups = []
        if _PACK_PAIRS and len(names) > 1:
            pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)]
            full_t = self._full_t(ht_t)
            if self._threaded and len(pairs) > 1 + len(names) % 2:
                half = (len(pairs) + 1) // 2
                groups += [
                    ("pairs", tuple(pairs[:half]), full_t),
                    ("pairs", tuple(pairs[half:]), full_t),
                ]
            else:
                groups.append(("pairs", tuple(pairs), full_t))
            singles = names[len(pairs) * 2 :]
        else:
            singles = names
        if singles:
            ht = np.ascontiguousarray(ht_t.T)
            if self._threaded and not groups and len(singles) > 1:
                half = (len(singles) + 1) // 2
                groups += [("half", tuple(singles[:half]), ht), ("half", tuple(singles[half:]), ht)]
            else:
                groups.append(("half", tuple(singles), ht))
        if self._threaded and len(groups) > 1:
            results = _executor().map(self._transform, groups)
        else:
            results = map(self._transform, groups)
        out = {}
        for part in results:
            out.update(part)
        return {name: out[name] for name in names}

    def _transform(self, work):
        kind, what, spectrum = work
        n = self.resolution
        if kind == "half":
            real = np.fft.irfft2(
                self._half_multipliers(what) * spectrum, s=(n, n), axes=(-2, -1), norm="forward"
            )
            return dict(zip(what, real, strict=True))
        # kx (contiguous) first, then ky: numpy transposes into a C-ordered buffer for that last
        # pass, so the result's transpose is C-ordered [x, y] and everything downstream streams.
        z = np.fft.ifft(self._pair_multipliers(what) * spectrum, axis=-1, norm="forward")
        z = np.fft.ifft(z, axis=-2, norm="forward").transpose(0, 2, 1)
        out = {}
        for (a, b), zi in zip(what, z, strict=True):
            out[a], out[b] = zi.real, zi.imag
        return out

    def write_fields(self, t, targets):
        """Write the real fields Σ m(k)·h̃(k,t)·e^{ik·x} named by `targets` {name: (out, scale)}
        at time t: out[y, x] = scale·field, `out` any (N, N) float array or view (an image's
        channel: Blender's pixel order). As spectral_fields, two fields per complex transform on
        numpy 1.x, on two threads with two cores; but each pair is transformed in blocks of
        rows (kx pass) into a kept buffer, then in blocks of columns (ky pass) straight into
        the targets. numpy 1.x's FFT has no `out`: whole-grid results are fresh allocations
        of a size glibc maps anew every time (256²: ~3 k page faults, about half the frame);
        blocks of ≤ _BLOCK_BYTES come from the heap. Bit-identical to the whole-grid
        transform."""
        t = checks.time(t)
        names = list(targets)
        n = self.resolution
        ht_t = self._spectrum_t(t)
        pairs = []
        if _PACK_PAIRS and len(names) > 1:
            pairs = [(names[i], names[i + 1]) for i in range(0, len(names) - 1, 2)]
            full_t = self._full_t(ht_t)
        singles = names[2 * len(pairs) :]
        ht = np.ascontiguousarray(ht_t.T) if singles else None
        rows = max(1, _BLOCK_BYTES // (16 * n))

        def put(name, field, cols=slice(None)):
            out, scale = targets[name]
            np.multiply(field, scale, out=out[:, cols], casting="same_kind")

        def pair(names_ab):
            m = self._pair_multipliers((names_ab,))[0]
            work = self._pair_work.get(names_ab)
            if work is None:
                # Rows (ky) without a kept mode transform to zero: zeroed once, then skipped
                # (a cascade's band ends on ring 31 of its 128 grid: half its rows).
                half = np.any((self._cos_coef_t != 0) | (self._sin_coef_t != 0), axis=1)
                live = np.flatnonzero(np.concatenate([half, half[n // 2 - 1 : 0 : -1]]))
                starts = np.unique(live // rows) * rows
                work = self._pair_work[names_ab] = (np.zeros((n, n), np.complex128), starts)
            work, starts = work
            for r in starts:
                b = slice(r, r + rows)
                work[b] = np.fft.ifft(m[b] * full_t[b], axis=1, norm="forward")
            for c in range(0, n, rows):
                b = slice(c, c + rows)
                z = np.fft.ifft(work[:, b], axis=0, norm="forward")
                put(names_ab[0], z.real, b)
                put(names_ab[1], z.imag, b)

        def single(name):
            m = self._half_multipliers((name,))[0]
            put(name, np.fft.irfft2(m * ht, s=(n, n), norm="forward").T)

        jobs = [(pair, p) for p in pairs] + [(single, s) for s in singles]

        def run(batch):
            for fn, arg in batch:
                fn(arg)

        if self._threaded and len(jobs) > 1:
            half = (len(jobs) + 1) // 2
            list(_executor().map(run, (jobs[:half], jobs[half:])))
        else:
            run(jobs)

    def evaluate(self, t, fields=FIELDS, dtype=np.float64):
        """Fields on the tile's grid at time t (seconds): "displacement" (N, N, 3) metres,
        "normal" (N, N, 3) unit normals of the displaced surface, "jacobian" (N, N)."""
        fields = checks.fields(fields, FIELDS)
        t = checks.time(t)
        chop = self.params.choppiness
        f = self.spectral_fields(t, _spectral_needs(fields, chop))
        n = self.resolution
        out = {}
        # float32 outputs are assembled in float32 (half the memory traffic; the fields' own
        # rounding is far below the 1e-4 Hs the phases are kept to), float64 ones in float64.
        work = np.float32 if np.dtype(dtype) == np.float32 else np.float64
        if "displacement" in fields:
            disp = np.empty((n, n, 3), dtype=dtype)
            if chop:
                np.multiply(f["dx"], chop, out=disp[..., 0])
                np.multiply(f["dy"], chop, out=disp[..., 1])
            else:
                disp[..., :2] = 0.0
            disp[..., 2] = f["h"]
            out["displacement"] = disp
        if "normal" in fields or "jacobian" in fields:
            if chop:
                jxx = np.multiply(f["dx_x"], chop, dtype=work)
                jxx += 1.0
                jyy = np.multiply(f["dy_y"], chop, dtype=work)
                jyy += 1.0
                jxy = np.multiply(f["dx_y"], chop, dtype=work)
                jac = jxx * jyy
                jac -= jxy * jxy
            else:
                jac = np.ones((n, n), dtype=work)
            if "jacobian" in fields:
                out["jacobian"] = jac.astype(dtype, copy=False)
            if "normal" in fields:
                # n = ∂r/∂x × ∂r/∂y with r = (x + λDx, y + λDy, h); its z component is J.
                hx, hy = f["h_x"], f["h_y"]
                if chop:
                    nx = np.multiply(jxy, hy, dtype=work)
                    nx -= np.multiply(hx, jyy, dtype=work)
                    ny = np.multiply(hx, jxy, dtype=work)
                    ny -= np.multiply(jxx, hy, dtype=work)
                else:
                    nx, ny = np.negative(hx, dtype=work), np.negative(hy, dtype=work)
                out["normal"] = unit_vectors(nx, ny, jac, dtype)
        return out

    def sample(self, points_xy, t, fields=FIELDS, dtype=np.float64):
        """The same fields at arbitrary (M, 2) rest points, periodic, bilinear between nodes."""
        sampler = GridSampler(points_xy, self.tile_size, self.resolution)
        grid = self.evaluate(t, fields, dtype)
        out = {name: sampler(value) for name, value in grid.items()}
        if "normal" in out and not sampler.on_grid:
            n = out["normal"]
            out["normal"] = unit_vectors(n[:, 0], n[:, 1], n[:, 2], dtype)
        return out

    def grid_points(self):
        """(N, N, 2) rest positions of the grid nodes."""
        x = np.arange(self.resolution) * (self.tile_size / self.resolution)
        return np.stack(np.meshgrid(x, x, indexing="ij"), axis=-1)


def unit_vectors(x, y, z, dtype=np.float64, out=None):
    """Stack components into (..., 3) unit vectors; a zero vector becomes +z. The length is
    computed in the inputs' precision (float32 inputs stay float32, anything else is float64);
    each component is scaled and cast straight into the output: `out`, a (..., 3) array of
    `dtype` if given (x, y and z may be its own components: normalised in place)."""
    x, y, z = (np.asarray(c) for c in (x, y, z))
    work = np.float32 if all(c.dtype == np.float32 for c in (x, y, z)) else np.float64
    if not (x.shape == y.shape == z.shape and x.dtype == y.dtype == z.dtype == work):
        x, y, z = np.broadcast_arrays(*(c.astype(work, copy=False) for c in (x, y, z)))
    length = np.square(x, out=np.empty(x.shape, dtype=work))  # an array even for 0-d input
    square = np.square(y)
    length += square
    length += np.square(z, out=square)
    np.sqrt(length, out=length)
    # A float literal would be cast to float32 first under numpy 2's rules (1e-300 → 0).
    tiny = 1e-300 if work == np.float64 else np.finfo(np.float32).tiny
    any_degenerate = length.size > 0 and float(length.min()) < tiny  # one pass, no mask
    if any_degenerate:
        degenerate = length < tiny
        length[degenerate] = 1.0
    inverse = np.divide(1.0, length, out=length)
    v = np.empty(x.shape + (3,), dtype=dtype) if out is None else out
    for i, c in enumerate((x, y, z)):
        np.multiply(c, inverse, out=v[..., i])
    if any_degenerate:
        v[degenerate] = (0.0, 0.0, 1.0)
    return v


def max_resolution(memory_budget, chop=True):
    """Largest even resolution whose all-field estimate fits the budget."""
    n = int(np.sqrt(memory_budget / (estimate_memory(1, FIELDS, chop) or 1)))
    return max(0, n - n % 2)
