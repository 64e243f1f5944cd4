"""Per-point colour in one compiled pass (:mod:`scancolour.point_colour_kernels`): the same
result as :func:`scancolour.point_colour_reference.point_colour` fed by
:mod:`scancolour.lighting`, without its (n, k) working arrays.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from typing import Any

import numpy as np

from scancolour.lighting import LightGeometry
from scancolour.model_forms import ModelForm, expand
from scancolour.models import ColourModel
from scancolour.point_colour_kernels import (
    OUT_LAB,
    OUT_LAB_OTHER_WHITE,
    OUT_XYZ,
    POOLED,
    POOLED_COVERING,
    POOLED_NONE,
    colour_points_kernel,
)


@dataclass(frozen=True)
class ColourSettings:
    """``min_irradiance_ratio``: an image is used for a point only where its light's
    irradiance there is at least this fraction of the light's irradiance on the calibration
    chart. ``specular_cone_deg``: an image is not used where the camera looks within this
    angle of the light's mirror direction (:func:`scancolour.lighting.mirror_angle_deg`):
    there a glossy finish shows the light, not its colour. Lacquer's highlight lobe is about
    5 deg wide and reaches 2.5 times that; the rest is the normals' own uncertainty. Where
    fewer than ``min_images`` images would be left, the ones farthest from the mirror
    direction are kept. ``ab_statistic``: "median" or "mean" of a* and b* over the images
    kept by lightness (see :mod:`scancolour.combine`)."""

    min_irradiance_ratio: float = 0.25
    specular_cone_deg: float = 15.0
    min_images: int = 2
    ab_statistic: str = "median"


@dataclass(frozen=True)
class PointColour:
    """Per point: ``xyz`` (n, 3) CIE XYZ (D65, 2 deg, 0-1), ``lab`` (n, 3) CIELab, both NaN
    where no image was usable; ``images`` (n,) uint8 how many lights' images were usable;
    ``image_signal`` (n, k) float32, when asked for: each image's green signal divided by
    its light's relative irradiance (+inf where it saturated, NaN where its light barely
    reaches the point), before any image is left out for being near the mirror direction."""

    xyz: np.ndarray
    lab: np.ndarray
    images: np.ndarray
    image_signal: np.ndarray | None = None


MAX_DENOMINATOR = 12
"""Largest denominator an exponent of a model term may have (root-polynomial 4: 1/4)."""


@cache
def exponent_table(form: ModelForm) -> tuple[np.ndarray, int]:
    """(terms, 3) int64 numerators and their common denominator: term t of ``expand`` is
    r^(e[t,0]/d) g^(e[t,1]/d) b^(e[t,2]/d) for positive rgb. Solved from ``expand`` at a few
    positive colours, rounded to small fractions and checked at others (ValueError if a
    form is not such a monomial table).

    Every colour model form is a sum of monomials r^a g^b b^c with rational exponents (a
    constant, integer powers, roots of products, powers of cube roots); derived from
    :func:`scancolour.model_forms.expand` itself and checked against it, the table keeps the
    kernel from ever drifting from the forms the models were fitted with."""
    rng = np.random.default_rng(1)
    rgb = rng.uniform(0.3, 3.0, (8, 3))
    exponents = np.linalg.lstsq(np.log(rgb), np.log(expand(rgb, form)), rcond=None)[
        0
    ].T  # (terms, 3)
    fractions = [
        [Fraction(float(e)).limit_denominator(MAX_DENOMINATOR) for e in row] for row in exponents
    ]
    denominator = math.lcm(*(f.denominator for row in fractions for f in row))
    numerators = np.array(
        [[int(f * denominator) for f in row] for row in fractions], dtype=np.int64
    )
    check = rng.uniform(0.05, 20.0, (16, 3))
    if not np.allclose(
        monomials(check, numerators, denominator), expand(check, form), rtol=1e-12, atol=0.0
    ):
        raise ValueError(
            f"model form {form.name}: its terms are not monomials "
            f"with exponents of denominator <= {MAX_DENOMINATOR}"
        )
    numerators.flags.writeable = False
    return numerators, denominator


def monomials(rgb: np.ndarray, numerators: np.ndarray, denominator: int) -> np.ndarray:
    """(n, terms) the monomials of an exponent table at rgb (n, 3) > 0 (numpy, for checks)."""
    return np.prod(
        np.asarray(rgb, dtype=np.float64)[:, None, :] ** (numerators[None] / denominator), axis=2
    )


def white_xyz(illuminant_xy: np.ndarray) -> np.ndarray:
    """(3,) XYZ of the white of chromaticity ``illuminant_xy`` (2,) with Y = 1."""
    x, y = (float(v) for v in illuminant_xy)
    return np.array([x / y, 1.0, (1.0 - x - y) / y])


def _root_steps(denominator: int) -> tuple[int, int, int]:
    """x ** (1 / denominator) as (square roots, cube roots, the other root left)."""
    squares, cubes = 0, 0
    while denominator % 2 == 0:
        squares, denominator = squares + 1, denominator // 2
    while denominator % 3 == 0:
        cubes, denominator = cubes + 1, denominator // 3
    return squares, cubes, denominator


def _model_tables(
    models: Sequence[ColourModel], illuminant_xy: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Models packed for the kernel: exponents (k, T, 3) int64 (T the most terms); per model
    (terms, top power, square roots, cube roots, other root, what it predicts) (k, 6) int64;
    matrices (k, T, 3) zero-padded; each model's white XYZ (k, 3)."""
    k, most = len(models), max(m.form.terms for m in models)
    exponents, matrices, ints = (
        np.zeros((k, most, 3), np.int64),
        np.zeros((k, most, 3)),
        np.zeros((k, 6), np.int64),
    )
    for j, model in enumerate(models):
        numerators, denominator = exponent_table(model.form)
        same_white = np.array_equal(
            model.illuminant_xy, np.asarray(illuminant_xy, dtype=np.float64)
        )
        output = (
            OUT_XYZ
            if not model.form.targets_lab
            else (OUT_LAB if same_white else OUT_LAB_OTHER_WHITE)
        )
        ints[j] = (
            len(numerators),
            max(int(numerators.max()), 1),
            *_root_steps(denominator),
            output,
        )
        exponents[j, : len(numerators)], matrices[j, : len(numerators)] = numerators, model.matrix
    return exponents, ints, matrices, np.array([white_xyz(m.illuminant_xy) for m in models])


def _light_tables(
    lights: Sequence[LightGeometry], chart_irradiance: Sequence[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions (k, 3), axes (k, 3) and (emission exponent, reference distance mm, chart
    irradiance) (k, 3), float64."""
    return (
        np.array([light.position_mm for light in lights], dtype=np.float64),
        np.array([light.axis for light in lights], dtype=np.float64),
        np.array(
            [
                (light.emission_exponent, light.reference_distance_mm, chart)
                for light, chart in zip(lights, chart_irradiance, strict=True)
            ],
            dtype=np.float64,
        ),
    )


def _image_tuples(images: Sequence[Any]) -> dict[str, Any]:
    """The kernel's image arguments from k exposure stacks (objects with ``.raw`` (E, h, w)
    int16 or int32, ``.chroma`` (E, ceil(h / 2), ceil(w / 2), 3) float32 or None,
    ``.exposures_ms`` (E,), ``.chroma_window_cells``, ``.cell_channels`` (2, 2) (the colour at
    each parity of (y, x)) and ``.saturated_dn``, e.g. headdriver's ExposureStack): tuples
    of arrays (nothing copied), the scale of each exposure to the first."""
    exposures = tuple(float(e) for e in images[0].exposures_ms)
    if any(tuple(float(e) for e in image.exposures_ms) != exposures for image in images):
        raise ValueError("every light's exposure stack must have the same exposures")
    raws = tuple(np.ascontiguousarray(image.raw) for image in images)
    if (
        raws[0].ndim != 3
        or raws[0].dtype not in (np.int16, np.int32)
        or any(r.shape != raws[0].shape or r.dtype != raws[0].dtype for r in raws)
    ):
        raise ValueError(
            "every light's raw frames must be (E, h, w) int16 or int32 of one shape; "
            f"got {sorted({(r.shape, str(r.dtype)) for r in raws})}"
        )
    if any(
        not np.array_equal(image.cell_channels, images[0].cell_channels)
        or image.saturated_dn != images[0].saturated_dn
        for image in images
    ):
        raise ValueError(
            "every light's frames must come from one camera (one Bayer pattern and raw type)"
        )
    pooled = images[0].chroma is not None
    cells = (*raws[0].shape[:1], -(-raws[0].shape[1] // 2), -(-raws[0].shape[2] // 2), 3)
    if any((image.chroma is not None) != pooled for image in images):
        raise ValueError("every light's frames must be made with the same chroma window")
    chromas = tuple(
        np.ascontiguousarray(image.chroma) if pooled else np.zeros((1, 1, 1, 3), np.float32)
        for image in images
    )
    if pooled and any(c.shape != cells or c.dtype != np.float32 for c in chromas):
        raise ValueError(f"every light's chroma must be {cells} float32")
    return {
        "raws": raws,
        "chromas": chromas,
        "exposure_scale": np.array([exposures[0] / e for e in exposures], dtype=np.float64),
        "pooled": POOLED_NONE
        if not pooled
        else (POOLED_COVERING if min(i.chroma_window_cells for i in images) >= 3 else POOLED),
        "channels": np.ascontiguousarray(images[0].cell_channels, dtype=np.int64),
        "saturated_dn": int(images[0].saturated_dn),
    }


def _settings_table(settings: ColourSettings) -> np.ndarray:
    """(5,) float64: min irradiance ratio; the squared cosine of the specular cone (2: every
    lit image is outside it, -1: none is); the cone in degrees; min images; 1 for the mean."""
    cosine = float(np.cos(np.radians(settings.specular_cone_deg)))
    cone2 = 2.0 if settings.specular_cone_deg <= 0 else (cosine * cosine if cosine > 0 else -1.0)
    return np.array(
        [
            settings.min_irradiance_ratio,
            cone2,
            settings.specular_cone_deg,
            settings.min_images,
            settings.ab_statistic == "mean",
        ],
        dtype=np.float64,
    )


def _checked_pixels(pixels: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """(n, 2) integer (x, y) pixels, every one inside an image of ``shape`` (..., h, w)."""
    pixels = np.ascontiguousarray(pixels)
    if pixels.ndim != 2 or pixels.shape[1] != 2 or pixels.dtype.kind not in "iu":
        raise ValueError(f"pixels must be (n, 2) integer (x, y); got {pixels.shape} {pixels.dtype}")
    x, y = (
        pixels[:, 0],
        pixels[:, 1],
    )  # column by column: numpy reduces (n, 2) along axis 0 far slower
    if len(pixels) and (x.min() < 0 or y.min() < 0 or x.max() >= shape[-1] or y.max() >= shape[-2]):
        raise ValueError(f"pixels must lie inside the {shape[-1]} x {shape[-2]} images")
    return pixels


def _check_out(out: PointColour, n: int, k: int, keep_signals: bool) -> None:
    """ValueError unless ``out`` holds C-contiguous arrays of the result's shapes and types."""
    wanted: list[tuple[np.ndarray | None, tuple[int, ...], type[np.generic]]] = [
        (out.xyz, (n, 3), np.float32),
        (out.lab, (n, 3), np.float32),
        (out.images, (n,), np.uint8),
    ]
    wanted += [(out.image_signal, (n, k), np.float32)] if keep_signals else []
    for array, shape, dtype in wanted:
        if (
            not isinstance(array, np.ndarray)
            or array.shape != shape
            or array.dtype != dtype
            or not array.flags.c_contiguous
        ):
            raise ValueError(
                "out arrays must be C-contiguous "
                f"{', '.join(f'{s} {d.__name__}' for _, s, d in wanted)}"
            )


def colour_points(
    points: np.ndarray,
    normals: np.ndarray,
    pixels: np.ndarray,
    images: Sequence[Any],
    lights: Sequence[LightGeometry],
    camera_centre_mm: np.ndarray,
    chart_irradiance: Sequence[float],
    models: Sequence[ColourModel],
    *,
    illuminant_xy: np.ndarray,
    settings: ColourSettings = ColourSettings(),
    keep_signals: bool = False,
    out: PointColour | None = None,
) -> PointColour:
    """Colour of n points seen by one camera under k lights, in parallel over the points.

    points: (n, 3) head frame mm; normals: (n, 3) unit (a row with a NaN: the direction from
    the point to the head origin); pixels: (n, 2) integer (x, y) in the camera's images;
    images: k per-light exposure stacks of that camera, each less the ambient frame (objects
    with ``.raw``, ``.chroma``, ``.exposures_ms``, ``.cell_channels`` and ``.saturated_dn``, as
    headdriver's ExposureStack, read as its ``rgb_at`` reads them); lights: k geometries, head
    frame; camera_centre_mm: (3,) head frame; chart_irradiance: (k,) each light's relative
    irradiance on the calibration chart; models: k, each light's model for this camera.

    Returns :class:`~scancolour.point_colour_reference.PointColour` as ``point_colour`` does:
    ``xyz`` and ``lab`` (n, 3) float32, the precision a measurement stores (computed in
    float64; NaN where no image was usable), ``images`` (n,)
    uint8 and, with ``keep_signals``, ``image_signal`` (n, k) float32. ``out``: arrays of
    those shapes and types to write into instead (e.g. rows of a larger result; returned).
    """
    if settings.ab_statistic not in ("median", "mean"):
        raise ValueError(f"ab_statistic must be 'median' or 'mean', not {settings.ab_statistic!r}")
    if not len(images) == len(lights) == len(chart_irradiance) == len(models) > 0:
        raise ValueError(
            "need one light, chart irradiance and model per image; "
            f"got {len(images)}, {len(lights)}, "
            f"{len(chart_irradiance)}, {len(models)}"
        )
    points, normals = (
        np.ascontiguousarray(points, np.float32),
        np.ascontiguousarray(normals, np.float32),
    )
    if (
        points.ndim != 2
        or points.shape[1] != 3
        or normals.shape != points.shape
        or len(pixels) != len(points)
    ):
        raise ValueError(
            "points and normals must be (n, 3) and pixels (n, 2); "
            f"got {points.shape}, {normals.shape}, {np.shape(pixels)}"
        )
    arrays = _image_tuples(images)
    pixels = _checked_pixels(pixels, arrays["raws"][0].shape)
    n, k = len(points), len(images)
    if out is None:
        out = PointColour(
            np.empty((n, 3), np.float32),
            np.empty((n, 3), np.float32),
            np.empty(n, np.uint8),
            np.empty((n, k), np.float32) if keep_signals else None,
        )
    _check_out(out, n, k, keep_signals)
    signal = out.image_signal if keep_signals else np.empty((0, k), np.float32)
    assert signal is not None  # with keep_signals, _check_out has checked it is an array
    colour_points_kernel(  # type: ignore[call-arg]  # mypy maps *arrays onto every parameter left
        points,
        normals,
        pixels,
        *arrays.values(),
        np.ascontiguousarray(camera_centre_mm, dtype=np.float64).reshape(3),
        *_light_tables(lights, chart_irradiance),
        _settings_table(settings),
        *_model_tables(models, illuminant_xy),
        white_xyz(illuminant_xy),
        out.xyz,
        out.lab,
        out.images,
        keep_signals,
        signal,
    )
    return (
        out
        if keep_signals or out.image_signal is None
        else PointColour(out.xyz, out.lab, out.images)
    )
