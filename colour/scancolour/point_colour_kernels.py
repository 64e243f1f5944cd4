"""Compiled per-point colour (numba; docs/decisions/0003-numba-for-pixel-loops.md): lighting,
usable images, colour models, CIELab and the combination of k lights' images, in blocks of
points. :mod:`scancolour.point_colour` packs the arguments;
:func:`scancolour.point_colour_reference.point_colour` is the numpy reference.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

if TYPE_CHECKING:
    from numba.core.base import BaseContext
    from numba.core.typing.context import BaseContext as TypingContext
    from numba.core.typing.templates import Signature

    _Codegen = Callable[[BaseContext, Any, Signature, Sequence[Any]], Any]
    """An intrinsic's code generation: (target context, llvmlite IR builder, signature,
    argument values) -> the result's IR value."""

numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]  # type: ignore[attr-defined]  # numba.config defines its options at run time

FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}  # never nnan / ninf: NaN tests must hold
BLOCK = 256
"""Points a block's arrays hold."""
BLOCKS_PER_TASK = 32
"""Blocks one parallel task colours in turn (it allocates its arrays once)."""
POOLED_NONE, POOLED, POOLED_COVERING = 0, 1, 2
"""Chromaticity at the pixel; from the window; from a window of at least 3 x 3 Bayer cells,
which covers the pixel's 3 x 3 neighbourhood (a finite window mean: the pixel is unsaturated)."""
OUT_XYZ, OUT_LAB, OUT_LAB_OTHER_WHITE = 0, 1, 2
"""What a model predicts: XYZ; CIELab of the target white; CIELab of its own white."""
_RCBRT_MAGIC = np.uint64(0x553EF0FF)
"""High bits of a first guess of x ** (-1/3) from the high bits of x (within 4 %)."""
_CBRT_LOW, _CBRT_HIGH = 2.3e-308, 1e300
"""Where :func:`_refined_cbrt` holds (positive normal doubles); np.cbrt elsewhere."""
_EPSILON, _KAPPA_116, _F_EPSILON = 216.0 / 24389.0, 841.0 / 108.0, 24.0 / 116.0
"""CIE 1976: (6/29)^3, kappa / 116 (as colour-science writes them) and 6/29."""


@intrinsic
def _bits(typingctx: TypingContext, value: types.Type) -> tuple[Signature, _Codegen]:
    """The bits of a float64 as a uint64 (compiled code only)."""

    def codegen(
        context: BaseContext, builder: ir.IRBuilder, signature: Signature, args: Sequence[Any]
    ) -> Any:
        return builder.bitcast(args[0], ir.IntType(64))

    return types.uint64(types.float64), codegen


@intrinsic
def _double(typingctx: TypingContext, value: types.Type) -> tuple[Signature, _Codegen]:
    """The float64 of a uint64's bits (compiled code only)."""

    def codegen(
        context: BaseContext, builder: ir.IRBuilder, signature: Signature, args: Sequence[Any]
    ) -> Any:
        return builder.bitcast(args[0], ir.DoubleType())

    return types.float64(types.uint64), codegen


@numba.njit(cache=True, inline="always", error_model="numpy")
def _refined_cbrt(x: float) -> float:  # pragma: no cover - compiled
    """Cube root of a positive normal x within 0.7 ulp, by multiplications only (SIMD):
    y = x ** (-1/3) guessed from the bits, two fourth-order steps, x y^2 and a Newton step."""
    third = (
        (_bits(x) >> np.uint64(32))  # type: ignore[call-arg, arg-type]  # numba stub counts typingctx as an argument
        * np.uint64(0xAAAAAAAB)
        >> np.uint64(33)
    )  # high word // 3, as SIMD does it
    y = _double((_RCBRT_MAGIC - third) << np.uint64(32))
    for _ in range(2):
        e = 1.0 - x * (y * y) * y
        y = y + y * e * (1.0 / 3.0 + e * (2.0 / 9.0 + e * (14.0 / 81.0 + e * (35.0 / 243.0))))
    y2 = y * y
    c = x * y2
    return c - (c * c * c - x) * y2 * (1.0 / 3.0)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _cube_roots(
    source: np.ndarray, m: int, target: np.ndarray
) -> None:  # pragma: no cover - compiled
    """target[:m] = cbrt(source[:m]) (distinct arrays); np.cbrt where x is not positive normal."""
    rare = 0
    for i in range(m):
        target[i] = _refined_cbrt(source[i])
        rare += ~((_CBRT_LOW < source[i]) & (source[i] < _CBRT_HIGH))
    if rare:
        for i in range(m):
            if not (_CBRT_LOW < source[i] < _CBRT_HIGH):
                target[i] = np.cbrt(source[i])


@numba.njit(cache=True, inline="always", error_model="numpy")
def _f(t: float) -> float:  # pragma: no cover - compiled
    """CIE 1976 intermediate function of a ratio to the white (colour-science's form), for
    t below _CBRT_HIGH (other t: :func:`_xyz_to_lab` redoes them with np.cbrt)."""
    return _refined_cbrt(t) if t > _EPSILON else _KAPPA_116 * t + 16.0 / 116.0


@numba.njit(cache=True, inline="always", error_model="numpy")
def _finv(f: float, white: float) -> float:  # pragma: no cover - compiled
    return white * f * f * f if f > _F_EPSILON else white * (f - 16.0 / 116.0) * (1.0 / _KAPPA_116)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _lab_to_xyz(
    lightness: float, a: float, b: float, white: np.ndarray
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    fy = (lightness + 16.0) / 116.0
    return _finv(a / 500.0 + fy, white[0]), _finv(fy, white[1]), _finv(fy - b / 200.0, white[2])


@numba.njit(cache=True, inline="always", error_model="numpy")
def _xyz_to_lab(
    xyz: np.ndarray, m: int, inverse_white: np.ndarray, lab: np.ndarray
) -> None:  # pragma: no cover - compiled
    """lab (3, B) from xyz (3, B) for the first m points (colour-science's XYZ_to_Lab)."""
    rare = 0
    for i in range(m):
        t0, t1, t2 = (
            xyz[0, i] * inverse_white[0],
            xyz[1, i] * inverse_white[1],
            xyz[2, i] * inverse_white[2],
        )
        f0, f1, f2 = _f(t0), _f(t1), _f(t2)
        lab[0, i], lab[1, i], lab[2, i] = 116.0 * f1 - 16.0, 500.0 * (f0 - f1), 200.0 * (f1 - f2)
        rare += ~((t0 < _CBRT_HIGH) & (t1 < _CBRT_HIGH) & (t2 < _CBRT_HIGH))
    for i in range(m if rare else 0):  # huge or non-finite XYZ: np.cbrt
        t = xyz[:, i] * inverse_white
        if not (t[0] < _CBRT_HIGH and t[1] < _CBRT_HIGH and t[2] < _CBRT_HIGH):
            f = np.where(t > _EPSILON, np.cbrt(t), _KAPPA_116 * t + 16.0 / 116.0)
            lab[0, i], lab[1, i], lab[2, i] = (
                116.0 * f[1] - 16.0,
                500.0 * (f[0] - f[1]),
                200.0 * (f[1] - f[2]),
            )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _model_lab(
    rgb: np.ndarray,
    m: int,
    exponents: np.ndarray,
    model: np.ndarray,
    matrix: np.ndarray,
    model_white: np.ndarray,
    inverse_white: np.ndarray,
    powers: np.ndarray,
    xyz: np.ndarray,
    ratio: np.ndarray,
    lab: np.ndarray,
) -> None:  # pragma: no cover
    """lab (3, B) of one model at the first m of corrected rgb (3, B) > 0: each term a product
    of integer powers of the channels' roots. model: (terms, top power, square roots, cube
    roots, other root, output); powers (3, top + 1, B) with powers[:, 0] = 1; xyz, ratio (3, B)."""
    terms, top, squares, cubes, other, output = (
        model[0],
        model[1],
        model[2],
        model[3],
        model[4],
        model[5],
    )
    for c in range(3):
        first = powers[c, 1]
        first[:m] = rgb[c, :m]
        for _ in range(squares):
            for i in range(m):
                first[i] = np.sqrt(first[i])
        for _ in range(cubes):
            _cube_roots(first, m, ratio[c])
            first[:m] = ratio[c, :m]
        for i in range(m if other != 1 else 0):
            first[i] = first[i] ** (1.0 / other)
        for e in range(2, top + 1):
            for i in range(m):
                powers[c, e, i] = powers[c, e - 1, i] * first[i]
    predicted = lab if output == OUT_LAB else xyz
    predicted[:, :m] = 0.0
    for t in range(terms):
        r, g, b = powers[0, exponents[t, 0]], powers[1, exponents[t, 1]], powers[2, exponents[t, 2]]
        for i in range(m):
            term = r[i] * g[i] * b[i]
            predicted[0, i] += term * matrix[t, 0]
            predicted[1, i] += term * matrix[t, 1]
            predicted[2, i] += term * matrix[t, 2]
    for i in range(m if output == OUT_LAB_OTHER_WHITE else 0):
        xyz[0, i], xyz[1, i], xyz[2, i] = _lab_to_xyz(xyz[0, i], xyz[1, i], xyz[2, i], model_white)
    if output != OUT_LAB:
        _xyz_to_lab(xyz, m, inverse_white, lab)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _load_points(
    points: np.ndarray,
    normals: np.ndarray,
    pixels: np.ndarray,
    camera_centre: np.ndarray,
    start: int,
    m: int,
    geometry: np.ndarray,
    where: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """geometry (9, B): points, normals (towards the head origin where unknown) and unit
    directions to the camera of points start..start + m, float64; where (2, B): x, y."""
    for i in range(m):
        p0, p1, p2 = (
            np.float64(points[start + i, 0]),
            np.float64(points[start + i, 1]),
            np.float64(points[start + i, 2]),
        )
        n0, n1, n2 = (
            np.float64(normals[start + i, 0]),
            np.float64(normals[start + i, 1]),
            np.float64(normals[start + i, 2]),
        )
        if not (np.isfinite(n0) and np.isfinite(n1) and np.isfinite(n2)):
            length = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
            n0, n1, n2 = -p0 / length, -p1 / length, -p2 / length
        c0, c1, c2 = camera_centre[0] - p0, camera_centre[1] - p1, camera_centre[2] - p2
        inverse = 1.0 / np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        (
            geometry[0, i],
            geometry[1, i],
            geometry[2, i],
            geometry[3, i],
            geometry[4, i],
            geometry[5, i],
        ) = p0, p1, p2, n0, n1, n2
        geometry[6, i], geometry[7, i], geometry[8, i] = c0 * inverse, c1 * inverse, c2 * inverse
        where[0, i], where[1, i] = pixels[start + i, 0], pixels[start + i, 1]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _light_at_points(
    geometry: np.ndarray,
    m: int,
    position: np.ndarray,
    axis: np.ndarray,
    exponent: float,
    reference: float,
    irradiance: np.ndarray,
    cosine2: np.ndarray,
    factor: np.ndarray,
) -> None:  # pragma: no cover
    """irradiance (B,): scancolour.lighting.relative_irradiance of one light; cosine2 (B,):
    the squared cosine of scancolour.lighting.mirror_angle_deg (at most 1); factor scratch."""
    for i in range(m):
        d0, d1, d2 = (
            position[0] - geometry[0, i],
            position[1] - geometry[1, i],
            position[2] - geometry[2, i],
        )
        inverse = 1.0 / np.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        d0, d1, d2 = d0 * inverse, d1 * inverse, d2 * inverse
        incidence = geometry[3, i] * d0 + geometry[4, i] * d1 + geometry[5, i] * d2
        off_axis = -(d0 * axis[0] + d1 * axis[1] + d2 * axis[2])
        scale = reference * inverse
        irradiance[i] = 0.0 if off_axis < 0.0 else off_axis
        factor[i] = (0.0 if incidence < 0.0 else incidence) * (scale * scale)
        h0, h1, h2 = d0 + geometry[6, i], d1 + geometry[7, i], d2 + geometry[8, i]
        along = geometry[3, i] * h0 + geometry[4, i] * h1 + geometry[5, i] * h2
        mirror = along * along / (h0 * h0 + h1 * h1 + h2 * h2)
        cosine2[i] = 1.0 if mirror > 1.0 else mirror
    for i in range(m if exponent != 1.0 else 0):
        irradiance[i] = irradiance[i] ** exponent
    for i in range(m):
        irradiance[i] *= factor[i]


@numba.njit(cache=True, inline="always", error_model="numpy")
def _mirrored(index: int, size: int) -> int:  # pragma: no cover - compiled
    return -index if index < 0 else (2 * (size - 1) - index if index >= size else index)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _neighbours(
    y: int, x: int, h: int, w: int
) -> tuple[int, int, int, int]:  # pragma: no cover - compiled
    """The rows above and below and the columns left and right of (y, x) in an h x w frame,
    mirrored at its edges without repeating the edge pixel."""
    if 0 < y < h - 1 and 0 < x < w - 1:
        return y - 1, y + 1, x - 1, x + 1
    return _mirrored(y - 1, h), _mirrored(y + 1, h), _mirrored(x - 1, w), _mirrored(x + 1, w)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _pixel_rgb(
    raw: np.ndarray, e: int, y: int, x: int, channels: np.ndarray, saturated_dn: int
) -> tuple[float, float, float, bool]:  # pragma: no cover - compiled
    """headdriver.colour_images.pixel_rgb at one pixel of raw[e] (e, h, w): (r, g, b, whether
    a value of the 3 x 3 neighbourhood saturated)."""
    up, down, left, right = _neighbours(y, x, raw.shape[1], raw.shape[2])
    v00, v01, v02 = raw[e, up, left], raw[e, up, x], raw[e, up, right]
    v10, v11, v12 = raw[e, y, left], raw[e, y, x], raw[e, y, right]
    v20, v21, v22 = raw[e, down, left], raw[e, down, x], raw[e, down, right]
    saturated = (
        (v00 == saturated_dn)
        | (v01 == saturated_dn)
        | (v02 == saturated_dn)
        | (v10 == saturated_dn)
        | (v11 == saturated_dn)
        | (v12 == saturated_dn)
        | (v20 == saturated_dn)
        | (v21 == saturated_dn)
        | (v22 == saturated_dn)
    )
    own, beside = channels[y & 1, x & 1], channels[y & 1, 1 - (x & 1)]
    centre = np.float64(v11)
    if own == 1:
        across, along = (
            (np.float64(v10) + np.float64(v12)) / 2.0,
            (np.float64(v01) + np.float64(v21)) / 2.0,
        )
        return (
            (across, centre, along, saturated)
            if beside == 0
            else (along, centre, across, saturated)
        )
    orthogonal = (np.float64(v01) + np.float64(v21) + np.float64(v10) + np.float64(v12)) / 4.0
    diagonal = (np.float64(v00) + np.float64(v02) + np.float64(v20) + np.float64(v22)) / 4.0
    return (
        (centre, orthogonal, diagonal, saturated)
        if own == 0
        else (diagonal, orthogonal, centre, saturated)
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _pixel_green(
    raw: np.ndarray, e: int, y: int, x: int, channels: np.ndarray
) -> float:  # pragma: no cover - compiled
    """Green of :func:`_pixel_rgb` (the same sum) at one pixel of raw[e] (e, h, w)."""
    if channels[y & 1, x & 1] == 1:
        return np.float64(raw[e, y, x])
    up, down, left, right = _neighbours(y, x, raw.shape[1], raw.shape[2])
    return (
        np.float64(raw[e, up, x])
        + np.float64(raw[e, down, x])
        + np.float64(raw[e, y, left])
        + np.float64(raw[e, y, right])
    ) / 4.0


@numba.njit(cache=True)
def _reach(channels: np.ndarray) -> np.ndarray:  # pragma: no cover - compiled
    """(2, 2, 3, 2) float64: for a pixel of each parity (y, x) and each colour c, how much
    of the neighbouring cells' mean of c it takes along y and along x: how far the pixel lies
    from where c is seen in its cell (green: the cell's centre), in cells."""
    reach = np.empty((2, 2, 3, 2))
    for c in range(3):
        site_y, site_x = 0.5, 0.5
        for sy in range(2):
            for sx in range(2):
                if c != 1 and channels[sy, sx] == c:
                    site_y, site_x = np.float64(sy), np.float64(sx)
        for py in range(2):
            for px in range(2):
                reach[py, px, c, 0], reach[py, px, c, 1] = (
                    abs(py - site_y) / 2.0,
                    abs(px - site_x) / 2.0,
                )
    return reach


@numba.njit(cache=True, inline="always")
def _between(
    own: np.ndarray,
    along: np.ndarray,
    across: np.ndarray,
    corner: np.ndarray,
    c: int,
    wy: float,
    wx: float,
) -> float:  # pragma: no cover - compiled
    """Colour c of four cells' means (3,), bilinear: the neighbour along x weighs wx, along y wy."""
    return (1.0 - wy) * ((1.0 - wx) * np.float64(own[c]) + wx * np.float64(along[c])) + wy * (
        (1.0 - wx) * np.float64(across[c]) + wx * np.float64(corner[c])
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _chroma_at(
    chroma: np.ndarray, e: int, y: int, x: int, reach: np.ndarray
) -> tuple[float, float, float]:  # pragma: no cover - compiled
    """headdriver.colour_images.chroma_at at one pixel of chroma[e] (e, h2, w2, 3): (r, g, b);
    reach: :func:`_reach`. Whether a cell is NaN is read from the cells themselves: the
    caller's fast-math lets LLVM fold a NaN test of a sum away."""
    row, column = y >> 1, x >> 1
    row_beside = min(max(row + (1 if y & 1 else -1), 0), chroma.shape[1] - 1)
    column_beside = min(max(column + (1 if x & 1 else -1), 0), chroma.shape[2] - 1)
    own = chroma[e, row, column]
    along, across, corner = (
        chroma[e, row, column_beside],
        chroma[e, row_beside, column],
        chroma[e, row_beside, column_beside],
    )
    if not (
        np.isfinite(along[1]) and np.isfinite(across[1]) and np.isfinite(corner[1])
    ):  # a cell is NaN in all three or none
        return np.float64(own[0]), np.float64(own[1]), np.float64(own[2])
    weights = reach[y & 1, x & 1]
    return (
        _between(own, along, across, corner, 0, weights[0, 0], weights[0, 1]),
        _between(own, along, across, corner, 1, weights[1, 0], weights[1, 1]),
        _between(own, along, across, corner, 2, weights[2, 0], weights[2, 1]),
    )


@numba.njit(cache=True, inline="always", error_model="numpy")
def _light_images(
    m: int,
    where: np.ndarray,
    raw: np.ndarray,
    chroma: np.ndarray,
    exposure_scale: np.ndarray,
    pooled: int,
    channels: np.ndarray,
    reach: np.ndarray,
    saturated_dn: int,
    chart: float,
    settings: np.ndarray,
    irradiance: np.ndarray,
    cosine2: np.ndarray,
    exposure: np.ndarray,
    lit: np.ndarray,
    outside: np.ndarray,
    rgb: np.ndarray,
    keep_signals: bool,
    signal: np.ndarray,
) -> None:  # pragma: no cover
    """For one light at the block's points: lit (B,) (unsaturated at some exposure, lit well
    enough, signal in every channel), outside (B,) (lit, outside the specular cone), rgb
    (3, B) corrected for the irradiance (headdriver ExposureStack.rgb_at: the longest exposure
    unsaturated, in DN of the first; red and blue from the window's chroma where pooled and
    the window held no saturated value) and, with keep_signals, signal (B,); exposure (B,)
    scratch. raw (E, h, w), chroma (E, h2, w2, 3) float32 (read only if pooled), reach:
    :func:`_reach` of channels."""
    exposures, min_ratio, cos_cone2, cone_deg = (
        exposure_scale.shape[0],
        settings[0],
        settings[1],
        settings[2],
    )
    exposure[:m] = -1
    for e in range(exposures - 1, -1, -1):  # the longest exposure first
        for i in range(m):
            if exposure[i] >= 0:
                continue
            x, y = where[0, i], where[1, i]
            mean_r, mean_g, mean_b = np.nan, np.nan, np.nan
            if pooled:
                mean_r, mean_g, mean_b = _chroma_at(chroma, e, y, x, reach)
            if pooled == POOLED_COVERING and np.isfinite(
                mean_g
            ):  # the window, and so the pixel's 3 x 3, held no saturated value
                r, g, b = np.nan, _pixel_green(raw, e, y, x, channels), np.nan
            else:
                r, g, b, saturated = _pixel_rgb(raw, e, y, x, channels, saturated_dn)
                if saturated:
                    continue
            exposure[i] = e
            if np.isfinite(mean_g):
                scale = g / mean_g if mean_g > 0.0 else np.nan
                r, b = mean_r * scale, mean_b * scale
            rgb[0, i], rgb[1, i], rgb[2, i] = r, g, b
    near = 0
    for i in range(m):
        light, scale = irradiance[i], exposure_scale[max(exposure[i], 0)]
        r, g, b = rgb[0, i] * scale, rgb[1, i] * scale, rgb[2, i] * scale
        lit_enough = light / chart >= min_ratio
        lit[i] = lit_enough & (exposure[i] >= 0) & (r > 0.0) & (g > 0.0) & (b > 0.0)
        inverse = 1.0 / light
        rgb[0, i], rgb[1, i], rgb[2, i] = r * inverse, g * inverse, b * inverse
        outside[i] = lit[i] & (cosine2[i] < cos_cone2)
        near += abs(cosine2[i] - cos_cone2) < 1e-9
        if keep_signals:
            signal[i] = np.inf if exposure[i] < 0 else (g * inverse if lit_enough else np.nan)
    for i in range(m if near else 0):  # at the cone's edge decide by the angle itself
        if abs(cosine2[i] - cos_cone2) < 1e-9:
            outside[i] = lit[i] & (np.degrees(np.arccos(np.sqrt(cosine2[i]))) >= cone_deg)


@numba.njit(cache=True, inline="always", error_model="numpy")
def _keep_farthest(
    lit: np.ndarray,
    outside: np.ndarray,
    cosine2: np.ndarray,
    m: int,
    min_images: int,
    count: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """Where fewer than min_images of a block point's images are outside the specular cone,
    keep (in outside (k, B)) its min_images lit images farthest from the mirror direction
    (ties: the first). count (B,) scratch."""
    k = lit.shape[0]
    count[:m] = 0
    for j in range(k):
        for i in range(m):
            count[i] += outside[j, i]
    for i in range(m):
        if count[i] >= min_images:
            continue
        outside[:, i] = False
        for _ in range(min_images):
            best = -1
            for j in range(k):
                if (
                    lit[j, i]
                    and not outside[j, i]
                    and (best < 0 or cosine2[j, i] < cosine2[best, i])
                ):
                    best = j
            if best >= 0:
                outside[best, i] = True


@numba.njit(cache=True, inline="always", error_model="numpy")
def _median(values: np.ndarray, count: int) -> float:  # pragma: no cover - compiled
    """Median of values[:count]: of three or four by minima and maxima (no branches), of
    more by sorting them in place by insertion."""
    if count == 3:
        a, b = min(values[0], values[1]), max(values[0], values[1])
        return max(a, min(b, values[2]))
    if count == 4:
        low = max(min(values[0], values[1]), min(values[2], values[3]))
        high = min(max(values[0], values[1]), max(values[2], values[3]))
        return (low + high) / 2.0
    if count <= 2:
        return values[0] if count == 1 else (values[0] + values[1]) / 2.0
    for i in range(1, count):
        v, m = values[i], i
        while m > 0 and values[m - 1] > v:
            values[m] = values[m - 1]
            m -= 1
        values[m] = v
    half = count // 2
    return values[half] if count % 2 else (values[half - 1] + values[half]) / 2.0


@numba.njit(cache=True, inline="always", error_model="numpy")
def _combine(
    lab: np.ndarray,
    usable: np.ndarray,
    m: int,
    ab_mean: bool,
    count: np.ndarray,
    ends: np.ndarray,
    total: np.ndarray,
    values: np.ndarray,
    out: np.ndarray,
) -> None:  # pragma: no cover - compiled
    """scancolour.combine.combine_lab of the block's points: out (3, B) from lab (k, 3, B)
    where usable (k, B) (a finite per-image CIELab); count (B,) how many were. With three or
    more the darkest and brightest (by L*, ties in image order: the first lowest, the last
    highest) are dropped. ends (2, B) int, total (3, B), values (k,) scratch."""
    k = lab.shape[0]
    count[:m], ends[:, :m], total[:, :m] = 0, -1, 0.0
    for j in range(k):
        for i in range(m):
            lightness, use = lab[j, 0, i], usable[j, i]
            darker = use & ((ends[0, i] < 0) | (lightness < total[0, i]))
            brighter = use & ((ends[1, i] < 0) | (lightness >= total[1, i]))
            ends[0, i], total[0, i] = (j, lightness) if darker else (ends[0, i], total[0, i])
            ends[1, i], total[1, i] = (j, lightness) if brighter else (ends[1, i], total[1, i])
            count[i] += use
    total[:, :m] = 0.0
    for j in range(k):
        for i in range(m):
            keep = usable[j, i] & ((count[i] < 3) | ((j != ends[0, i]) & (j != ends[1, i])))
            total[0, i] += lab[j, 0, i] if keep else 0.0
            total[1, i] += lab[j, 1, i] if keep else 0.0
            total[2, i] += lab[j, 2, i] if keep else 0.0
    for i in range(m):
        kept = count[i] - 2 if count[i] >= 3 else count[i]
        for c in range(3):
            out[c, i] = total[c, i] / kept
        if kept < 3:  # the median of one or two is their mean
            continue
        for c in range(1 if ab_mean else 3):
            n = 0
            for j in range(
                k
            ):  # the kept images' values (written always, counted where kept: no branch)
                values[n] = lab[j, c, i]
                n += usable[j, i] & (j != ends[0, i]) & (j != ends[1, i])
            out[c, i] = _median(values, n)


@numba.njit(parallel=True, fastmath=FASTMATH, cache=True, error_model="numpy")
def colour_points_kernel(
    points: np.ndarray,
    normals: np.ndarray,
    pixels: np.ndarray,
    raws: tuple[np.ndarray, ...],
    chromas: tuple[np.ndarray, ...],
    exposure_scale: np.ndarray,
    pooled: int,
    channels: np.ndarray,
    saturated_dn: int,
    camera_centre: np.ndarray,
    light_position: np.ndarray,
    light_axis: np.ndarray,
    light_scalars: np.ndarray,
    settings: np.ndarray,
    exponents: np.ndarray,
    models: np.ndarray,
    matrices: np.ndarray,
    model_whites: np.ndarray,
    white: np.ndarray,
    out_xyz: np.ndarray,
    out_lab: np.ndarray,
    out_images: np.ndarray,
    keep_signals: bool,
    out_signal: np.ndarray,
) -> None:  # pragma: no cover
    """Per-point colour of n points of one camera under k lights
    (scancolour.point_colour.colour_points).

    points, normals: (n, 3) head frame mm (a NaN normal: towards the head origin); pixels (n, 2)
    (x, y). raws: k arrays (E, h, w) int, each light's raw frame less the ambient frame at E
    exposures (saturated_dn where saturated); chromas: k arrays (E, ceil(h / 2), ceil(w / 2),
    3) float32, the mean R, G, B of the window around each Bayer cell (NaN: the window held a
    saturated value; read only if pooled); exposure_scale (E,) the first exposure over each;
    pooled POOLED_NONE, POOLED or POOLED_COVERING; channels (2, 2) the channel at each parity
    of (y, x). camera_centre (3,); lights: positions and axes (k, 3), (emission exponent,
    reference mm, chart irradiance) (k, 3); settings: (min ratio, squared cos and deg of the
    specular cone, min images, 1 for the mean of a* b*); models: exponents (k, T, 3), ints (k,
    6), matrices (k, T, 3), own whites (k, 3); white (3,) XYZ. Writes out_xyz, out_lab (n, 3)
    float32 (NaN: no usable image), out_images (n,) and, with keep_signals, out_signal (n, k).

    Points are taken in blocks; within a block the arithmetic runs light by light over arrays
    of the block's points (loops the compiler turns into SIMD), the choices per point in
    between.
    """
    n, k = points.shape[0], light_position.shape[0]
    blocks = (n + BLOCK - 1) // BLOCK
    reach = _reach(channels)
    for task in numba.prange((blocks + BLOCKS_PER_TASK - 1) // BLOCKS_PER_TASK):
        geometry, where, irradiance, cosine2 = (
            np.empty((9, BLOCK)),
            np.empty((2, BLOCK), np.int64),
            np.empty((k, BLOCK)),
            np.empty((k, BLOCK)),
        )
        lit, usable, rows = (
            np.empty((k, BLOCK), np.bool_),
            np.empty((k, BLOCK), np.bool_),
            np.empty(BLOCK, np.int64),
        )
        rgb, chosen, lab, compact = (
            np.empty((k, 3, BLOCK)),
            np.empty((3, BLOCK)),
            np.empty((k, 3, BLOCK)),
            np.empty((3, 3, BLOCK)),
        )
        powers = np.ones((3, max(models[:, 1].max(), 1) + 1, BLOCK))
        signal, values, combined = np.empty((k, BLOCK)), np.empty(k), np.empty((3, BLOCK))
        exposure, counts, ends = (
            np.empty(BLOCK, np.int64),
            np.empty(BLOCK, np.int64),
            np.empty((2, BLOCK), np.int64),
        )
        inverse_white = 1.0 / white
        for block in range(task * BLOCKS_PER_TASK, min(blocks, (task + 1) * BLOCKS_PER_TASK)):
            start = block * BLOCK
            m = min(BLOCK, n - start)
            _load_points(points, normals, pixels, camera_centre, start, m, geometry, where)
            for j in range(k):
                _light_at_points(
                    geometry,
                    m,
                    light_position[j],
                    light_axis[j],
                    light_scalars[j, 0],
                    light_scalars[j, 1],
                    irradiance[j],
                    cosine2[j],
                    compact[0, 0],
                )
                _light_images(
                    m,
                    where,
                    raws[j],
                    chromas[j],
                    exposure_scale,
                    pooled,
                    channels,
                    reach,
                    saturated_dn,
                    light_scalars[j, 2],
                    settings,
                    irradiance[j],
                    cosine2[j],
                    exposure,
                    lit[j],
                    usable[j],
                    rgb[j],
                    keep_signals,
                    signal[j],
                )
            _keep_farthest(lit, usable, cosine2, m, int(settings[3]), counts)
            for j in range(k):  # each model only where its image is usable
                count = 0
                for i in range(m):
                    rows[count], chosen[0, count], chosen[1, count], chosen[2, count] = (
                        i,
                        rgb[j, 0, i],
                        rgb[j, 1, i],
                        rgb[j, 2, i],
                    )
                    count += usable[j, i]
                _model_lab(
                    chosen,
                    count,
                    exponents[j],
                    models[j],
                    matrices[j],
                    model_whites[j],
                    inverse_white,
                    powers,
                    compact[0],
                    compact[1],
                    compact[2],
                )
                for q in range(count):  # a per-image CIELab that is not finite is not usable
                    lab[j, 0, rows[q]], lab[j, 1, rows[q]], lab[j, 2, rows[q]] = (
                        compact[2, 0, q],
                        compact[2, 1, q],
                        compact[2, 2, q],
                    )
                    usable[j, rows[q]] = (
                        np.isfinite(compact[2, 0, q])
                        & np.isfinite(compact[2, 1, q])
                        & np.isfinite(compact[2, 2, q])
                    )
            _combine(lab, usable, m, settings[4] > 0, counts, ends, compact[0], values, combined)
            for i in range(m):
                out_images[start + i] = counts[i]
                if counts[i] == 0:
                    out_lab[start + i, :], out_xyz[start + i, :] = np.nan, np.nan
                else:
                    out_lab[start + i, 0], out_lab[start + i, 1], out_lab[start + i, 2] = (
                        combined[0, i],
                        combined[1, i],
                        combined[2, i],
                    )
                    out_xyz[start + i, 0], out_xyz[start + i, 1], out_xyz[start + i, 2] = (
                        _lab_to_xyz(combined[0, i], combined[1, i], combined[2, i], white)
                    )
                if keep_signals:
                    out_signal[start + i, :] = signal[:, i]
