"""Mean square slope (mss) budget: what the render shows must carry the sea's slope variance.

Cox & Munk (1954, clean sea): mss = 0.003 + 5.12·10⁻³·U12.5, upwind 3.16·10⁻³·U12.5, crosswind
0.003 + 1.92·10⁻³·U12.5, with U12.5 = 1.02·U10. The render shows
    mss = mss(geometry at that distance) + mss(normal-map detail) + mss(GGX roughness).
The first two come from the model's own directional spectrum over the bands the cascades hold
and the mesh or pixel resolves (band_mss); the roughness carries the rest.

Why not the model's spectrum's tail: PM/JONSWAP's ω⁻⁵ tail has a constant curvature
B = k³S(k) = α/2, so its mss grows like α·ln(ω_max/ω_p), logarithmically in U10: Pierson–
Moskowitz up to k = 370 rad/m carries 0.027, 0.033, 0.036 at U10 = 5, 10, 15 where Cox–Munk
has 0.029, 0.055, 0.081. The unresolved tail comes from the unified spectrum of Elfouhaily, Chapron,
Katsaros & Vandemark (1997, JGR 102 C7, 15781), built to reproduce Cox–Munk: curvature
B(k) = B_l + B_h,
    B_l = ½ α_p (c_p/c) F_p,   F_p = L_PM · J_p · exp(−(Ω/√10)(√(k/k_p) − 1)),
    B_h = ½ α_m (c_m/c) F_m,   F_m = L_PM · exp(−¼ (k/k_m − 1)²),
    L_PM = exp(−5/4 (k_p/k)²), J_p = γ^exp(−(√(k/k_p) − 1)²/(2σ²)), σ = 0.08 (1 + 4 Ω⁻³),
    γ = 1.7 (Ω ≤ 1), 1.7 + 6 log10 Ω (1 < Ω ≤ 5), α_p = 6·10⁻³ √Ω,
    α_m = 10⁻² (1 + ln(u*/c_m)) for u* ≤ c_m, 10⁻² (1 + 3 ln(u*/c_m)) above (≥ 0),
    c = sqrt(g/k (1 + (k/k_m)²)), c_m = 0.23 m/s, k_m = 370 rad/m, k_p = g Ω²/U10²,
with Ω = U10/c_p the inverse wave age (0.84 fully developed; here from the model's own peak,
inverse_wave_age); the angular spreading
(1 + Δ cos 2φ)/2π, Δ = tanh(ln2/4 + 4 (c/c_p)^2.5 + 0.13 (u*/c_m)(c_m/c)^2.5), splits it
into upwind (½ + Δ/4) and crosswind (½ − Δ/4) parts. F_m carries L_PM as in McDaniel (2001) (the
paper's F_m without it lets the short-wave branch diverge in height variance at small k; it
changes the mss by < 1 %). u* from U10 by Wu's (1982) drag law C_D = (0.8 + 0.065 U10)·10⁻³.
Its total mss vs Cox–Munk (Ω = 0.84): +21 % at U10 = 3, +9 % at 5 and 10, +4 % at 15, −5 % at
20; its slope d(mss)/dU10 between 5 and 15 m/s is 5.3·10⁻³ against Cox–Munk's 5.2·10⁻³.

The budget. The target is the Elfouhaily spectrum's whole mss per component; the roughness
carries target − shown (≥ 0), shown = the model's band mss of what geometry and normal maps
resolve. That folds in the model's own deficit or excess over the resolved band, so the total is
the target at every distance (within 25 % of Cox–Munk for U10 = 3–20), whichever spectrum or
normalisation the geometry uses; the part above the cascades' top is Elfouhaily's tail, not a
constant. (Carrying only that tail, model(< k_top) + Elfouhaily(> k_top), gives 0.90–1.17 of
Cox–Munk with today's JONSWAP and PM, but 0.76–0.89 if the model's energy is halved, as a
normalisation change could do: the budget should not hang on it.)

Roughness. For a Beckmann lobe the slope variance per axis is σ² = α²/2; GGX has the same core
width at the same α (Walter et al. 2007), so α² = 2σ² per axis (Bruneton, Neyret & Holzschuch
2010 map unresolved slope variance to the lobe the same way): α_x = sqrt(2·σ²_upwind),
α_y = sqrt(2·σ²_crosswind); isotropic α² = mss. Blender's Principled BSDF (Cycles svm
closure.h) uses α = r², α_x = α/a, α_y = α·a with a = sqrt(1 − 0.9·anisotropic): so
r = (α_x α_y)^¼, anisotropic = (1 − α_y/α_x)/0.9, tangent along the wind.
"""

import functools
import math

import numpy as np

from . import dispersion, spectra, spreading
from .dispersion import GRAVITY

U12_5_PER_U10 = 1.02
C_M = 0.23  # m/s, minimum phase speed of gravity-capillary waves
K_M = 370.0  # rad/m, where it occurs
OMEGA_FULLY_DEVELOPED = 0.84
_OMEGA_RANGE = (0.84, 5.0)  # Elfouhaily's inverse wave ages
_K_MAX = 20.0 * K_M  # F_m < e⁻⁹⁰ beyond: the spectrum ends
DEFAULT_FOV = math.radians(39.6)  # Blender's default camera: 50 mm lens, 36 mm sensor
_N_LOG_K = 4000  # samples per integral in ln k (converged to < 1e-5)
_N_THETA = 96
_N_OMEGA = 600  # with _N_THETA: within 1e-5 of 4× finer grids


def _trapezoid(f, x):
    """∫ f dx by the trapezoidal rule (numpy 1.26 has no np.trapezoid, numpy 2 no np.trapz)."""
    return float(0.5 * np.sum((f[1:] + f[:-1]) * np.diff(x)))


def _float(name, value, allowed):
    """value as a float, or ValueError naming it and the allowed range."""
    if isinstance(value, bool):
        raise ValueError(f"{name} = {value!r} must be a number in {allowed}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} must be a number in {allowed}") from None


def _check_wind(wind_speed):
    u = _float("wind_speed", wind_speed, "(0, 60] m/s")
    if not (math.isfinite(u) and 0.0 < u <= 60.0):
        raise ValueError(f"wind_speed = {wind_speed!r} is outside the allowed range (0, 60] m/s")
    return u


def _check_band(k_min, k_max):
    a, b = _float("k_min", k_min, "[0, k_max)"), _float("k_max", k_max, "(k_min, inf]")
    if not (a >= 0.0 and b > a and not math.isnan(b)):
        raise ValueError(
            f"k_min, k_max = {k_min!r}, {k_max!r} must satisfy 0 ≤ k_min < k_max (rad/m)"
        )
    return a, b


def cox_munk(wind_speed):
    """(total, upwind, crosswind) mss of Cox & Munk's clean sea at U10 (m/s)."""
    u = U12_5_PER_U10 * _check_wind(wind_speed)
    return 0.003 + 5.12e-3 * u, 3.16e-3 * u, 0.003 + 1.92e-3 * u


def friction_velocity(wind_speed):
    """u* (m/s) from U10 by Wu (1982): C_D = (0.8 + 0.065·U10)·10⁻³, u* = sqrt(C_D)·U10."""
    u = _check_wind(wind_speed)
    return math.sqrt((0.8 + 0.065 * u) * 1e-3) * u


def inverse_wave_age(params):
    """Ω = U10/c_p of `params`' spectrum peak (deep water c_p = g/ω_p), clipped to
    Elfouhaily's range [0.84, 5]."""
    wp = spectra.peak_frequency(params)
    omega = params.wind_speed * wp / GRAVITY if wp > 0 else _OMEGA_RANGE[0]
    return float(np.clip(omega, *_OMEGA_RANGE))


def _phase_speed(k):
    return np.sqrt(GRAVITY / k * (1.0 + (k / K_M) ** 2))


def elfouhaily_curvature(k, wind_speed, omega=OMEGA_FULLY_DEVELOPED):
    """(B_l, B_h): the long- and short-wave curvature spectra k³S(k) of Elfouhaily et al.
    (1997) at wavenumbers k (rad/m, > 0), for U10 and inverse wave age Ω."""
    u = _check_wind(wind_speed)
    om = _float("omega", omega, "[0.84, 5]")
    if not _OMEGA_RANGE[0] <= om <= _OMEGA_RANGE[1]:
        raise ValueError(f"omega = {omega!r} is outside the allowed range [0.84, 5]")
    k = np.asarray(k, dtype=np.float64)
    kp = GRAVITY * om**2 / u**2
    c, cp = _phase_speed(k), _phase_speed(kp)
    gamma = 1.7 if om <= 1.0 else 1.7 + 6.0 * math.log10(om)
    sigma = 0.08 * (1.0 + 4.0 * om**-3)
    root = np.sqrt(k / kp)
    lpm = np.exp(-1.25 * (kp / k) ** 2)
    jp = gamma ** np.exp(-((root - 1.0) ** 2) / (2.0 * sigma**2))
    b_l = (
        0.5 * 6e-3 * math.sqrt(om) * (cp / c) * lpm * jp * np.exp(-om / math.sqrt(10) * (root - 1))
    )
    ustar = friction_velocity(u)
    log = math.log(ustar / C_M)
    alpha_m = max(0.0, 1e-2 * (1.0 + (log if ustar <= C_M else 3.0 * log)))
    b_h = 0.5 * alpha_m * (C_M / c) * lpm * np.exp(-0.25 * (k / K_M - 1.0) ** 2)
    return b_l, b_h


def elfouhaily_spreading(k, wind_speed, omega=OMEGA_FULLY_DEVELOPED):
    """Δ(k) of the spreading (1 + Δ cos 2φ)/2π (φ from the wind)."""
    u = _check_wind(wind_speed)
    k = np.asarray(k, dtype=np.float64)
    c, cp = _phase_speed(k), _phase_speed(GRAVITY * float(omega) ** 2 / u**2)
    a_m = 0.13 * friction_velocity(u) / C_M
    return np.tanh(math.log(2.0) / 4.0 + 4.0 * (c / cp) ** 2.5 + a_m * (C_M / c) ** 2.5)


@functools.lru_cache(maxsize=512)
def elfouhaily_mss(wind_speed, omega=OMEGA_FULLY_DEVELOPED, k_min=0.0, k_max=math.inf):
    """(total, upwind, crosswind) mss = ∫ B(k) d(ln k) over k_min ≤ k < k_max (rad/m)."""
    u = _check_wind(wind_speed)
    a, b = _check_band(k_min, k_max)
    kp = GRAVITY * float(omega) ** 2 / u**2
    lo, hi = max(a, kp / 50.0), min(b, _K_MAX)  # below k_p/50, L_PM < e⁻³⁰⁰⁰
    if hi <= lo:
        return 0.0, 0.0, 0.0
    x = np.linspace(math.log(lo), math.log(hi), _N_LOG_K)
    k = np.exp(x)
    b_l, b_h = elfouhaily_curvature(k, u, omega)
    curv = b_l + b_h
    delta = elfouhaily_spreading(k, u, omega)
    parts = [curv, curv * (0.5 + delta / 4.0), curv * (0.5 - delta / 4.0)]
    return tuple(_trapezoid(f, x) for f in parts)


@functools.lru_cache(maxsize=1024)
def band_mss(params, k_min, k_max):
    """(total, upwind, crosswind) mss of `params`' directional spectrum over the wave vectors
    with k_min ≤ |k| < k_max: ∫∫ k² S(k) d²k = ∫ S(ω) k(ω)² dω, upwind with the weight
    ∫ D(θ; ω) cos²θ dθ (θ from the wind), crosswind with sin²θ."""
    a, b = _check_band(k_min, k_max)
    wp = spectra.peak_frequency(params)
    if wp <= 0:
        return 0.0, 0.0, 0.0
    # The spectrum is < 1e-9 of its peak below ω_p/20; above, ∫ S k² dω needs no cut (α/ω).
    w_lo = max(float(dispersion.angular_frequency(a, params.depth)), wp / 20.0)
    w_hi = float(dispersion.angular_frequency(min(b, _K_MAX), params.depth))
    if w_hi <= w_lo:
        return 0.0, 0.0, 0.0
    x = np.linspace(math.log(w_lo), math.log(w_hi), _N_OMEGA)
    omega = np.exp(x)
    k = dispersion.wavenumber(omega, params.depth)
    f = spectra.frequency_spectrum(params, omega) * k**2 * omega  # integrand in ln ω
    theta = (np.arange(_N_THETA) + 0.5) * (2.0 * math.pi / _N_THETA) - math.pi
    d = spreading.directional_spreading(
        theta[None, :], omega[:, None], wp, params.spreading, params.swell, params.wind_speed
    )
    cos2 = np.sum(d * np.cos(theta) ** 2, axis=1) * (2.0 * math.pi / _N_THETA)
    norm = np.sum(d, axis=1) * (2.0 * math.pi / _N_THETA)  # 1 up to the midpoint rule
    up = cos2 / norm
    parts = [f, f * up, f * (1.0 - up)]
    return tuple(_trapezoid(g, x) for g in parts)


def pixel_footprint(distance, fov=DEFAULT_FOV, width=1920):
    """Side (m) of one pixel at `distance` (m) for a camera of horizontal field of view `fov`
    (rad; Blender's default 50 mm lens on a 36 mm sensor) and `width` pixels, seen face-on
    (a grazing view stretches it by 1/sin(elevation) along the view)."""
    d = _float("distance", distance, "(0, inf) m")
    if not (math.isfinite(d) and d > 0):
        raise ValueError(f"distance = {distance!r} is outside the allowed range (0, inf) m")
    if not (0 < fov < math.pi):
        raise ValueError(f"fov = {fov!r} is outside the allowed range (0, π) rad")
    if not (isinstance(width, (int, np.integer)) and width >= 1):
        raise ValueError(f"width = {width!r} must be an integer ≥ 1 (pixels)")
    return 2.0 * d * math.tan(fov / 2.0) / width


def ggx_alpha(mss_upwind, mss_crosswind):
    """(α_x, α_y) of a GGX lobe carrying these per-axis slope variances: α² = 2σ² per axis;
    x along the wind."""
    up = _float("mss_upwind", mss_upwind, "[0, inf)")
    cross = _float("mss_crosswind", mss_crosswind, "[0, inf)")
    if not (up >= 0 and cross >= 0 and math.isfinite(up + cross)):
        raise ValueError(f"mss_upwind, mss_crosswind = {up!r}, {cross!r} must be finite and ≥ 0")
    return math.sqrt(2.0 * up), math.sqrt(2.0 * cross)


def blender_roughness(alpha_x, alpha_y):
    """(roughness, anisotropic, rotation) for Blender's Principled BSDF with its tangent along
    the wind: α = r², α_x = α/a, α_y = α·a, a = sqrt(1 − 0.9·anisotropic); rotation (in turns,
    Blender's unit) is 0.25 when the crosswind lobe is the wider one. Anisotropy saturates at 1
    (α_y/α_x = 0.1)."""
    ax, ay = float(alpha_x), float(alpha_y)
    rotation = 0.0
    if ay > ax:
        ax, ay, rotation = ay, ax, 0.25
    if ax <= 0:
        return 0.0, 0.0, 0.0
    ratio = ay / ax
    if ratio < 0.1:  # beyond Blender's range: keep the major axis, the minor one comes out wider
        ratio = 0.1
    alpha = ax * math.sqrt(ratio)  # = sqrt(α_x·α_y) in range
    return min(math.sqrt(alpha), 1.0), (1.0 - ratio) / 0.9, rotation


def slope_budget(params, bands, footprint, vertex_spacing=None, detail_top=None):
    """The mss budget at one distance. `bands`: the cascades' (k_min, k_max) (rad/m, e.g.
    CascadeOcean.bands); `footprint`: the pixel's side (m, pixel_footprint); `vertex_spacing`:
    the mesh's (m; None: as fine as the pixel). Returns {"geometry", "normal_map",
    "roughness", "total", "target", "cox_munk"}, each (total, upwind, crosswind), and
    "alpha" (α_x, α_y) and "blender" (roughness, anisotropic, rotation) for the roughness part.
    Geometry shows the cascades' waves up to min(π/vertex_spacing, π/footprint), normal maps up
    to π/footprint (texture filtering averages finer slopes away), both capped at the last
    cascade's top, or for the normal maps at `detail_top` (rad/m) when a normal-only detail
    tile of the same spectrum continues the last band; the roughness carries the rest of the
    target (module docstring)."""
    fp = _float("footprint", footprint, "(0, inf) m")
    if not (math.isfinite(fp) and fp > 0):
        raise ValueError(f"footprint = {footprint!r} is outside the allowed range (0, inf) m")
    vs = fp if vertex_spacing is None else _float("vertex_spacing", vertex_spacing, "(0, inf) m")
    if not (math.isfinite(vs) and vs > 0):
        raise ValueError(
            f"vertex_spacing = {vertex_spacing!r} is outside the allowed range (0, inf) m"
        )
    bands = [tuple(map(float, b)) for b in bands]
    if not bands or any(b[1] <= b[0] for b in bands) or bands[0][0] != 0.0:
        raise ValueError(f"bands = {bands!r} must be (k_min, k_max) pairs from k_min = 0 up")
    for (_, hi), (lo, _) in zip(bands, bands[1:], strict=False):
        if lo != hi:
            raise ValueError(f"bands = {bands!r} must share their bounds (no gap, no overlap)")
    top = bands[-1][1]
    if detail_top is not None:
        detail = _float("detail_top", detail_top, f"[{top:g}, inf) rad/m")
        if not detail >= top:
            raise ValueError(
                f"detail_top = {detail_top!r} is outside the allowed range [{top:g}, inf) rad/m "
                f"(it continues the last cascade's band)"
            )
    k_geo = min(top, math.pi / fp, math.pi / vs)
    k_pix = min(top if detail_top is None else detail, math.pi / fp)
    geometry = band_mss(params, 0.0, k_geo)
    normal_map = band_mss(params, k_geo, k_pix) if k_pix > k_geo else (0.0, 0.0, 0.0)
    target = elfouhaily_mss(params.wind_speed, inverse_wave_age(params))
    shown = [g + n for g, n in zip(geometry, normal_map, strict=True)]
    # Each axis's deficit, scaled so the two carry the total's deficit: when the geometry
    # over-fills one axis the other still brings the total to the target.
    rest = max(target[0] - shown[0], 0.0)
    up, cross = max(target[1] - shown[1], 0.0), max(target[2] - shown[2], 0.0)
    scale = rest / (up + cross) if up + cross > 0 else 0.0
    up, cross = up * scale, cross * scale
    roughness = (up + cross, up, cross)
    total = tuple(s + r for s, r in zip(shown, roughness, strict=True))
    alpha = ggx_alpha(up, cross)
    return {
        "geometry": geometry,
        "normal_map": normal_map,
        "roughness": roughness,
        "total": total,
        "target": target,
        "cox_munk": cox_munk(params.wind_speed),
        "alpha": alpha,
        "blender": blender_roughness(*alpha),
    }
