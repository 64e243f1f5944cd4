"""Compiled per-pixel loops of the renderer (numba, parallel over pixels).

numpy would need tens of passes over memory per source and pixel; these do one
(docs/decisions/0003-numba-for-pixel-loops.md). Compiled once per machine (``cache=True``);
the first call after an install takes seconds.
"""

from __future__ import annotations

from typing import Any, cast

import numba
import numpy as np

# OpenMP first: the two cameras render in two Python threads at once, which numba's
# fallback "workqueue" layer does not allow (the old TBB some wheels carry is skipped).
# numba.config sets its options at import time through globals(), unseen by mypy: hence Any.
cast(Any, numba.config).THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

MIN_COS_VIEW = 0.05
LOBE_CUTOFF = 25.0
"""The specular lobe is skipped where exp(-tan^2 / alpha^2) < exp(-25)."""


FACING_UNSEEN = 0
FACING_NEEDS_RAY = 1
FACING_SAFE = 2


@numba.njit(parallel=True, fastmath=True, cache=True)
def shade_source(
    points: np.ndarray,
    normals: np.ndarray,
    to_view: np.ndarray,
    channel: np.ndarray,
    weights: np.ndarray,
    finish: np.ndarray,
    diffuse_table: np.ndarray,
    f0_table: np.ndarray,
    white: np.ndarray,
    diffuse_scale: np.ndarray,
    glossy: np.ndarray,
    roughness: np.ndarray,
    safe: np.ndarray,
    plane_normal: np.ndarray,
    position: np.ndarray,
    axis: np.ndarray,
    emission_exponent: np.float32,
    scale: np.float32,
    out: np.ndarray,
    state: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Electrons per ms ``out`` (n,) from a point source at ``position``, before shadows.

    points, normals, to_view (n, 3) float32; channel (n,) int8 Bayer channel; weights (n, k)
    pigment weights; finish (n,) uint8; diffuse_table (3, k) and f0_table (3, f) responses
    of pigments and finishes under this source, white (3,) of a perfect mirror; per point
    diffuse_scale, roughness (n,) float32, glossy (n,) bool. ``state`` (n,) uint8 becomes
    FACING_UNSEEN, FACING_NEEDS_RAY or FACING_SAFE: a point marked ``safe`` needs no shadow
    ray when the source is more than 30 degrees above ``plane_normal``.
    """
    for i in numba.prange(points.shape[0]):
        ox = position[0] - points[i, 0]
        oy = position[1] - points[i, 1]
        oz = position[2] - points[i, 2]
        inv = 1.0 / np.sqrt(ox * ox + oy * oy + oz * oz)
        lx, ly, lz = ox * inv, oy * inv, oz * inv
        nx, ny, nz = normals[i, 0], normals[i, 1], normals[i, 2]
        cos_i = nx * lx + ny * ly + nz * lz
        emission = -(lx * axis[0] + ly * axis[1] + lz * axis[2])
        if cos_i <= 0.0 or emission <= 0.0:
            out[i] = 0.0
            state[i] = FACING_UNSEEN
            continue
        elevation = lx * plane_normal[0] + ly * plane_normal[1] + lz * plane_normal[2]
        state[i] = FACING_SAFE if (safe[i] and elevation > 0.5) else FACING_NEEDS_RAY
        if emission_exponent != 1.0:
            emission = emission**emission_exponent
        c = channel[i]
        diffuse = 0.0
        for k in range(weights.shape[1]):
            diffuse += weights[i, k] * diffuse_table[c, k]
        reflected = diffuse_scale[i] * diffuse
        if glossy[i]:
            reflected += _specular(
                lx,
                ly,
                lz,
                nx,
                ny,
                nz,
                to_view[i, 0],
                to_view[i, 1],
                to_view[i, 2],
                cos_i,
                roughness[i],
                f0_table[c, finish[i]],
                white[c],
            )
        out[i] = scale * inv * inv * cos_i * emission * reflected


@numba.njit(parallel=True, fastmath=True, cache=True)
def shadow_rays(
    points: np.ndarray,
    normals: np.ndarray,
    rows: np.ndarray,
    target: np.ndarray,
    offset: np.float32,
    rays: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Fill ``rays`` (m, 6) float32 from points ``rows`` (lifted by ``offset`` along their
    normals) towards ``target`` (3,), direction unnormalised (t = 1 at the target)."""
    for j in numba.prange(rows.shape[0]):
        i = rows[j]
        for a in range(3):
            start = points[i, a] + offset * normals[i, a]
            rays[j, a] = start
            rays[j, 3 + a] = target[a] - start


@numba.njit(fastmath=True, cache=True, inline="always")
def _specular(
    lx: float,
    ly: float,
    lz: float,
    nx: float,
    ny: float,
    nz: float,
    vx: float,
    vy: float,
    vz: float,
    cos_i: float,
    roughness: float,
    f0: float,
    white: float,
) -> float:  # pragma: no cover - compiled
    """pi * D_beckmann / (4 cos_i cos_o) * Fresnel-Schlick response."""
    hx, hy, hz = lx + vx, ly + vy, lz + vz
    hn = 1.0 / np.sqrt(hx * hx + hy * hy + hz * hz)
    hx, hy, hz = hx * hn, hy * hn, hz * hn
    cos_h = max(nx * hx + ny * hy + nz * hz, 1e-6)
    cos_o = max(nx * vx + ny * vy + nz * vz, MIN_COS_VIEW)
    alpha2 = roughness * roughness
    exponent = (1.0 - cos_h * cos_h) / (cos_h * cos_h) / alpha2
    if exponent >= LOBE_CUTOFF:
        return 0.0
    lobe = np.exp(-exponent) / (np.pi * alpha2 * cos_h**4)
    cos_d = max(lx * hx + ly * hy + lz * hz, 0.0)
    schlick = (1.0 - cos_d) ** 5
    return np.pi * lobe / (4.0 * cos_i * cos_o) * (f0 + schlick * (white - f0))


@numba.njit(cache=True, inline="always")
def _mix64(z: np.uint64) -> np.uint64:  # pragma: no cover - compiled
    """splitmix64's finaliser: a well-mixed 64-bit hash of z."""
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return z ^ (z >> np.uint64(31))


@numba.njit(cache=True, inline="always")
def _inverse_normal_cdf(p: float) -> float:  # pragma: no cover - compiled
    """Standard normal quantile of p in (0, 1): P. J. Acklam's rational approximation
    (relative error < 1.2e-9); no transcendental function in the central 95 %."""
    if p < 0.02425 or p > 0.97575:
        q = np.sqrt(-2.0 * np.log(min(p, 1.0 - p)))
        x = (
            (
                (
                    (
                        (-7.784894002430293e-03 * q - 3.223964580411365e-01) * q
                        - 2.400758277161838e00
                    )
                    * q
                    - 2.549732539343734e00
                )
                * q
                + 4.374664141464968e00
            )
            * q
            + 2.938163982698783e00
        ) / (
            (
                ((7.784695709041462e-03 * q + 3.224671290700398e-01) * q + 2.445134137142996e00) * q
                + 3.754408661907416e00
            )
            * q
            + 1.0
        )
        return x if p < 0.5 else -x
    q = p - 0.5
    r = q * q
    return (
        (
            (
                (
                    ((-3.969683028665376e01 * r + 2.209460984245205e02) * r - 2.759285104469687e02)
                    * r
                    + 1.383577518672690e02
                )
                * r
                - 3.066479806614716e01
            )
            * r
            + 2.506628277459239e00
        )
        * q
        / (
            (
                (
                    ((-5.447609879822406e01 * r + 1.615858368580409e02) * r - 1.556989798598866e02)
                    * r
                    + 6.680131188771972e01
                )
                * r
                - 1.328068155288572e01
            )
            * r
            + 1.0
        )
    )


@numba.njit(cache=True, inline="always")
def _normal_pair(key: np.uint64, index: int) -> tuple[float, float]:  # pragma: no cover - compiled
    """Two independent standard normals for counter ``index`` of stream ``key``."""
    bits = _mix64(key + np.uint64(index) * np.uint64(0x9E3779B97F4A7C15))
    u1 = ((bits >> np.uint64(32)) + 0.5) * (1.0 / 4294967296.0)
    u2 = ((bits & np.uint64(0xFFFFFFFF)) + 0.5) * (1.0 / 4294967296.0)
    return _inverse_normal_cdf(u1), _inverse_normal_cdf(u2)


@numba.njit(cache=True, inline="always")
def _stripe_radiance(
    table: np.ndarray, fine: float, level: float
) -> float:  # pragma: no cover - compiled
    """Bilinear lookup of a blurred stripe table (levels, n) at (level, fine); 0 outside."""
    n = table.shape[1]
    if not (0.0 <= fine <= n - 1.0):
        return 0.0
    i = min(int(fine), n - 2)
    j = min(int(level), table.shape[0] - 2)
    a, b = fine - i, level - j
    low = table[j, i] * (1.0 - a) + table[j, i + 1] * a
    high = table[j + 1, i] * (1.0 - a) + table[j + 1, i + 1] * a
    return low * (1.0 - b) + high * b


@numba.njit(fastmath=True, cache=True, inline="always")
def _digitise(
    signal_e: float,
    gain: float,
    offset_e: float,
    dark_e: np.float32,
    read_noise_e: np.float32,
    full_well_e: np.float32,
    dn_per_e: np.float32,
    black_dn: np.float32,
    max_dn: np.float32,
    normal: float,
) -> np.uint16:  # pragma: no cover - compiled
    """One pixel through the sensor: PRNU, DSNU, dark signal, noise, clipping, ADC."""
    e: float | np.floating = signal_e * gain + offset_e + dark_e
    if e < 0.0:
        e = 0.0
    e += np.sqrt(e + read_noise_e * read_noise_e) * normal
    if e > full_well_e:
        e = full_well_e
    dn = e * dn_per_e + black_dn + 0.5
    return np.uint16(min(max(dn, 0.0), max_dn))


@numba.njit(parallel=True, fastmath=True, cache=True)
def expose_view(
    mode: int,
    table: np.ndarray,
    fine: np.ndarray,
    level: np.ndarray,
    radiance: np.ndarray,
    projector_e: np.ndarray,
    ambient_e: np.ndarray,
    light_e: np.ndarray,
    light_on: bool,
    exposure_ms: np.float32,
    gain: np.ndarray,
    offset_e: np.ndarray,
    dark_e: np.float32,
    read_noise_e: np.float32,
    full_well_e: np.float32,
    dn_per_e: np.float32,
    black_dn: np.float32,
    max_dn: np.float32,
    key: np.uint64,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """One raw frame ``out`` (h, w) uint16 of one camera view, in a single pass.

    Mean electrons: ``exposure_ms * (projector_e * R + ambient_e + light_on * light_e)`` where
    R is the projector's radiance: 0 (mode 0), the stripe ``table`` at (``level``, ``fine``)
    (mode 1), or ``radiance`` (mode 2). Then the sensor: PRNU ``gain``, DSNU ``offset_e``,
    dark signal, shot and read noise (Gaussian, from a counter-based stream ``key`` so the
    result does not depend on threads), well and ADC clipping, black level.
    """
    h, w = out.shape
    for y in numba.prange(h):
        normals = np.empty(w + 1)
        for x in range(0, w, 2):
            normals[x], normals[x + 1] = _normal_pair(key, y * w + x)
        for x in range(w):
            r = 0.0
            if mode == 1:
                r = _stripe_radiance(table, fine[y, x], level[y, x])
            elif mode == 2:
                r = radiance[y, x]
            signal = projector_e[y, x] * r + ambient_e[y, x]
            if light_on:
                signal += light_e[y, x]
            out[y, x] = _digitise(
                exposure_ms * signal,
                gain[y, x],
                offset_e[y, x],
                dark_e,
                read_noise_e,
                full_well_e,
                dn_per_e,
                black_dn,
                max_dn,
                normals[x],
            )


@numba.njit(fastmath=True, cache=True, inline="always")
def _keys(x: float) -> tuple[float, float]:  # pragma: no cover - compiled
    """Keys' cubic convolution kernel (a = -0.5) and its derivative at x."""
    ax = abs(x)
    s = 1.0 if x >= 0 else -1.0
    if ax < 1.0:
        return 1.5 * ax**3 - 2.5 * ax**2 + 1.0, s * (4.5 * ax**2 - 5.0 * ax)
    if ax < 2.0:
        return -0.5 * ax**3 + 2.5 * ax**2 - 4.0 * ax + 2.0, s * (-1.5 * ax**2 + 5.0 * ax - 4.0)
    return 0.0, 0.0


@numba.njit(fastmath=True, cache=True)
def bicubic(
    raster: np.ndarray, x: float, y: float
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """Value and derivatives (d/dx, d/dy, per raster cell) of ``raster`` (h, w) at (x, y)."""
    h, w = raster.shape
    ix, iy = int(np.floor(x)), int(np.floor(y))
    value, dx, dy = 0.0, 0.0, 0.0
    for j in range(-1, 3):
        wy, dwy = _keys(y - (iy + j))
        row = min(max(iy + j, 0), h - 1)
        for i in range(-1, 3):
            wx, dwx = _keys(x - (ix + i))
            sample = raster[row, min(max(ix + i, 0), w - 1)]
            value += wx * wy * sample
            dx += dwx * wy * sample
            dy += wx * dwy * sample
    return value, dx, dy


@numba.njit(parallel=True, fastmath=True, cache=True)
def relief_newton(
    origin: np.ndarray,
    directions: np.ndarray,
    t: np.ndarray,
    raster: np.ndarray,
    u0: float,
    v0: float,
    step: float,
    tolerance: float,
    iterations: int,
    gradient: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Move ray parameters ``t`` (n,) onto the bicubic relief ``raster`` by Newton's method.

    ``origin`` (3,) and ``directions`` (n, 3) are in the section frame (u, v, w), float64.
    Writes the relief gradient (dh/du, dh/dv) at the result into ``gradient`` (n, 2);
    ``t`` becomes NaN where Newton does not converge.
    """
    for i in numba.prange(t.shape[0]):
        ti = t[i]
        if not np.isfinite(ti):
            continue
        du, dv, dw = directions[i, 0], directions[i, 1], directions[i, 2]
        done = False
        hu, hv = 0.0, 0.0
        for _ in range(iterations):
            u, v, w = origin[0] + ti * du, origin[1] + ti * dv, origin[2] + ti * dw
            h, hx, hy = bicubic(raster, (u - u0) / step, (v - v0) / step)
            hu, hv = hx / step, hy / step
            gap = w - h
            if abs(gap) < tolerance:
                done = True
                break
            slope = dw - hu * du - hv * dv
            if slope > -1e-6:
                slope = -1e-6
            ti -= max(min(gap / slope, 2.0), -2.0)
        t[i] = ti if done else np.nan
        gradient[i, 0], gradient[i, 1] = hu, hv


@numba.njit(parallel=True, fastmath=False, cache=True)
def project_points(
    points: np.ndarray,
    R: np.ndarray,
    t: np.ndarray,
    fx: float,
    fy: float,
    cx: float,
    cy: float,
    k1: float,
    k2: float,
    p1: float,
    p2: float,
    k3: float,
    pixels: np.ndarray,
    depth: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Pixels (n, 2) and depth (n,) of room points (n, 3) float64 in a camera ``x = R p + t``
    with OpenCV's Brown-Conrady distortion (the same model as CameraModel.project)."""
    for i in numba.prange(points.shape[0]):
        x = R[0, 0] * points[i, 0] + R[0, 1] * points[i, 1] + R[0, 2] * points[i, 2] + t[0]
        y = R[1, 0] * points[i, 0] + R[1, 1] * points[i, 1] + R[1, 2] * points[i, 2] + t[1]
        z = R[2, 0] * points[i, 0] + R[2, 1] * points[i, 1] + R[2, 2] * points[i, 2] + t[2]
        depth[i] = z
        if z <= 0.0:
            pixels[i, 0], pixels[i, 1] = -1e9, -1e9
            continue
        xn, yn = x / z, y / z
        r2 = xn * xn + yn * yn
        radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = xn * radial + 2.0 * p1 * xn * yn + p2 * (r2 + 2.0 * xn * xn)
        yd = yn * radial + p1 * (r2 + 2.0 * yn * yn) + 2.0 * p2 * xn * yn
        pixels[i, 0] = fx * xd + cx
        pixels[i, 1] = fy * yd + cy
