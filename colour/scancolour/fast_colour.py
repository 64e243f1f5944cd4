"""Per-point colour in one compiled pass (:mod:`scancolour.kernels`): the same result as
:func:`scancolour.per_point.point_colour` fed by :func:`scancolour.lighting.relative_irradiance`
and :func:`scancolour.lighting.mirror_angle_deg`, without its (n, k) working arrays.

Every colour model form is a sum of monomials r^a g^b b^c with rational exponents (a
constant, integer powers, roots of products, powers of cube roots); each form's exponent
table is derived from :func:`scancolour.model_forms.expand` itself and checked against it,
so the kernel can never drift from the forms the models were fitted with.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from fractions import Fraction
from functools import lru_cache
from typing import Any

import numpy as np

from scancolour.kernels import OUT_LAB, OUT_LAB_OTHER_WHITE, OUT_XYZ, colour_points_kernel
from scancolour.lighting import LightGeometry
from scancolour.model_forms import ModelForm, expand
from scancolour.models import ColourModel
from scancolour.per_point import ColourSettings, PointColour

MAX_DENOMINATOR = 12
"""Largest denominator an exponent of a model term may have (root-polynomial 4: 1/4)."""


@lru_cache(maxsize=None)
def exponent_table(form: ModelForm) -> tuple[np.ndarray, int]:
    """(terms, 3) int64 numerators and their common denominator: term t of ``expand`` is
    r^(e[t,0]/d) g^(e[t,1]/d) b^(e[t,2]/d) for positive rgb. Solved from ``expand`` at a few
    positive colours, rounded to small fractions and checked at others (ValueError if a
    form is not such a monomial table)."""
    rng = np.random.default_rng(1)
    rgb = rng.uniform(0.3, 3.0, (8, 3))
    exponents = np.linalg.lstsq(np.log(rgb), np.log(expand(rgb, form)), rcond=None)[0].T  # (terms, 3)
    fractions = [[Fraction(float(e)).limit_denominator(MAX_DENOMINATOR) for e in row] for row in exponents]
    denominator = math.lcm(*(f.denominator for row in fractions for f in row))
    numerators = np.array([[int(f * denominator) for f in row] for row in fractions], dtype=np.int64)
    check = rng.uniform(0.05, 20.0, (16, 3))
    if not np.allclose(monomials(check, numerators, denominator), expand(check, form), rtol=1e-12, atol=0.0):
        raise ValueError(f"model form {form.name}: its terms are not monomials with exponents of denominator <= {MAX_DENOMINATOR}")
    numerators.flags.writeable = False
    return numerators, denominator


def monomials(rgb: np.ndarray, numerators: np.ndarray, denominator: int) -> np.ndarray:
    """(n, terms) the monomials of an exponent table at rgb (n, 3) > 0 (numpy, for checks)."""
    return np.prod(np.asarray(rgb, dtype=np.float64)[:, None, :] ** (numerators[None] / denominator), axis=2)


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


def _model_tables(models: Sequence[ColourModel], illuminant_xy: np.ndarray) -> tuple[np.ndarray, ...]:
    """Models packed for the kernel: exponents (k, T, 3) int64 (T the most terms); per model
    (terms, top power, square roots, cube roots, other root, what it predicts) (k, 6) int64;
    matrices (k, T, 3) zero-padded; each model's white XYZ (k, 3)."""
    k, most = len(models), max(m.form.terms for m in models)
    exponents, matrices, ints = np.zeros((k, most, 3), np.int64), np.zeros((k, most, 3)), np.zeros((k, 6), np.int64)
    for j, model in enumerate(models):
        numerators, denominator = exponent_table(model.form)
        same_white = np.array_equal(model.illuminant_xy, np.asarray(illuminant_xy, dtype=np.float64))
        output = OUT_XYZ if not model.form.targets_lab else (OUT_LAB if same_white else OUT_LAB_OTHER_WHITE)
        ints[j] = (len(numerators), max(int(numerators.max()), 1), *_root_steps(denominator), output)
        exponents[j, :len(numerators)], matrices[j, :len(numerators)] = numerators, model.matrix
    return exponents, ints, matrices, np.array([white_xyz(m.illuminant_xy) for m in models])


def _light_tables(lights: Sequence[LightGeometry], chart_irradiance: Sequence[float]) -> tuple[np.ndarray, ...]:
    """Positions (k, 3), axes (k, 3) and (emission exponent, reference distance mm, chart
    irradiance) (k, 3), float64."""
    return (np.array([light.position_mm for light in lights], dtype=np.float64),
            np.array([light.axis for light in lights], dtype=np.float64),
            np.array([(light.emission_exponent, light.reference_distance_mm, chart) for light, chart in zip(lights, chart_irradiance)],
                     dtype=np.float64))


def _image_arrays(image: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray | None, np.ndarray | None]:
    """(rgb (h, w, 3), saturated (h, w) bool, window mean (h, w, 3) uint16 and window
    saturated (h, w) bool, or None, None) of an object with ``.rgb``, ``.saturated`` (and
    optionally ``.window_mean``, ``.window_saturated``) or of an (rgb, saturated) pair;
    C-contiguous (a copy only where they were not)."""
    rgb, saturated = (image.rgb, image.saturated) if hasattr(image, "rgb") else image
    window = getattr(image, "window_mean", None)
    touched = getattr(image, "window_saturated", None)
    rgb, saturated = np.ascontiguousarray(rgb), np.ascontiguousarray(saturated, dtype=bool)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or saturated.shape != rgb.shape[:2]:
        raise ValueError(f"an image must be rgb (h, w, 3) with saturated (h, w); got {rgb.shape} and {saturated.shape}")
    if window is not None and np.shape(window) != rgb.shape:
        raise ValueError(f"an image's window mean must be (h, w, 3) like its rgb; got {np.shape(window)}")
    if window is not None and np.asarray(window).dtype != np.uint16:
        raise ValueError(f"an image's window mean must be uint16 (as headdriver's demosaiced makes it); got {np.asarray(window).dtype}")
    if window is None:
        return rgb, saturated, None, None
    touched = np.zeros(saturated.shape, bool) if touched is None else np.ascontiguousarray(touched, dtype=bool)
    if touched.shape != saturated.shape:
        raise ValueError(f"an image's window_saturated must be (h, w) like its saturated; got {touched.shape}")
    return rgb, saturated, np.ascontiguousarray(window), touched


SHARED_EXPOSURES = 2
"""Inputs with one exposure are given to the kernel as this many identical ones (the kernel
then takes the same image: the result is unchanged). Every capture of the default two
colour exposures, old single-exposure captures and single images then share one compiled
kernel: a compilation takes about 70 s, per tuple length."""


def _exposures(images: Sequence[Any], ambient: Any) -> tuple[list[list[tuple[Any, Any]]], tuple[float, ...]]:
    """Per light its (image, ambient frame) by exposure, and the exposures (ms; 1.0 for
    single images): from exposure stacks (objects with ``.images``, ``.ambients`` and
    ``.exposures_ms``, e.g. headdriver's ExposureStack; ambient None) or single images. One
    exposure comes back SHARED_EXPOSURES times."""
    if all(hasattr(image, "exposures_ms") for image in images):
        exposures = tuple(float(e) for e in images[0].exposures_ms)
        if any(tuple(float(e) for e in image.exposures_ms) != exposures for image in images):
            raise ValueError("every light's exposure stack must have the same exposures")
        per_light = [list(zip(image.images, image.ambients)) for image in images]
    elif ambient is None or any(hasattr(image, "exposures_ms") for image in images):
        raise ValueError("give single images with their ambient frame, or exposure stacks for every light")
    else:
        per_light, exposures = [[(image, ambient)] for image in images], (1.0,)
    if len(exposures) == 1:
        return [frames * SHARED_EXPOSURES for frames in per_light], exposures * SHARED_EXPOSURES
    return per_light, exposures


def _image_tuples(images: Sequence[Any], ambient: Any) -> dict[str, Any]:
    """The kernel's image arguments: tuples of arrays (nothing stacked), light j at exposure
    e at j * E + e, each with its ambient frame and window means (dummies where not pooled);
    the scale of each exposure to the first."""
    per_light, exposures = _exposures(images, ambient)
    frames = [(_image_arrays(image), _image_arrays(dark)) for light in per_light for image, dark in light]
    every = [f for pair in frames for f in pair]
    if len({f[0].shape for f in every}) != 1:
        raise ValueError(f"every image and ambient frame must have the same shape; got {sorted({f[0].shape for f in every})}")
    pooled = every[0][2] is not None
    if any((f[2] is not None) != pooled for f in every):
        raise ValueError("an image and its ambient frame must be demosaiced with the same chroma_window_px")
    common = np.result_type(*(f[0].dtype for f in every))
    dummy, no = np.zeros((1, 1, 3), np.uint16), np.zeros((1, 1), bool)  # unread where not pooled; the same types either way
    return {"images": tuple(f[0].astype(common, copy=False) for f, _ in frames), "saturation": tuple(f[1] for f, _ in frames),
            "windows": tuple(f[2] if pooled else dummy for f, _ in frames),
            "window_saturation": tuple(f[3] if pooled else no for f, _ in frames),
            "ambients": tuple(d[0].astype(common, copy=False) for _, d in frames), "ambient_saturation": tuple(d[1] for _, d in frames),
            "ambient_windows": tuple(d[2] if pooled else dummy for _, d in frames),
            "ambient_window_saturation": tuple(d[3] if pooled else no for _, d in frames),
            "exposure_scale": np.array([exposures[0] / e for e in exposures], dtype=np.float64), "pooled": int(pooled)}


def _settings_table(settings: ColourSettings) -> np.ndarray:
    """(5,) float64: min irradiance ratio; the squared cosine of the specular cone (2: every
    lit image is outside it, -1: none is); the cone in degrees; min images; 1 for the mean."""
    cosine = float(np.cos(np.radians(settings.specular_cone_deg)))
    cone2 = 2.0 if settings.specular_cone_deg <= 0 else (cosine * cosine if cosine > 0 else -1.0)
    return np.array([settings.min_irradiance_ratio, cone2, settings.specular_cone_deg, settings.min_images,
                     settings.ab_statistic == "mean"], dtype=np.float64)


def _checked_pixels(pixels: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """(n, 2) integer (x, y) pixels, every one inside an image of ``shape`` (h, w, 3)."""
    pixels = np.ascontiguousarray(pixels)
    if pixels.ndim != 2 or pixels.shape[1] != 2 or pixels.dtype.kind not in "iu":
        raise ValueError(f"pixels must be (n, 2) integer (x, y); got {pixels.shape} {pixels.dtype}")
    if len(pixels) and (pixels.min(axis=0) < 0).any() | (pixels.max(axis=0) >= (shape[1], shape[0])).any():
        raise ValueError(f"pixels must lie inside the {shape[1]} x {shape[0]} images")
    return pixels


def _check_out(out: PointColour, n: int, k: int, keep_signals: bool) -> None:
    """ValueError unless ``out`` holds C-contiguous arrays of the result's shapes and types."""
    wanted = [(out.xyz, (n, 3), np.float64), (out.lab, (n, 3), np.float64), (out.images, (n,), np.uint8)]
    wanted += [(out.image_signal, (n, k), np.float32)] if keep_signals else []
    for array, shape, dtype in wanted:
        if not isinstance(array, np.ndarray) or array.shape != shape or array.dtype != dtype or not array.flags.c_contiguous:
            raise ValueError(f"out arrays must be C-contiguous {', '.join(f'{s} {d.__name__}' for _, s, d in wanted)}")


def colour_points(points: np.ndarray, normals: np.ndarray, pixels: np.ndarray, images: Sequence[Any], ambient: Any,
                  lights: Sequence[LightGeometry], camera_centre_mm: np.ndarray, chart_irradiance: Sequence[float],
                  models: Sequence[ColourModel], *, illuminant_xy: np.ndarray, settings: ColourSettings = ColourSettings(),
                  keep_signals: bool = False, out: PointColour | None = None) -> PointColour:
    """Colour of n points seen by one camera under k lights, in parallel over the points.

    points: (n, 3) head frame mm; normals: (n, 3) unit (a row with a NaN: the direction from
    the point to the head origin); pixels: (n, 2) integer (x, y) in the camera's images;
    images: k per-light images of that camera (objects with ``.rgb`` (h, w, 3) and
    ``.saturated`` (h, w) bool, e.g. headdriver's ColourImage, or (rgb, saturated) pairs),
    ambient: the camera's frame with every light off, the same; lights: k geometries, head
    frame; camera_centre_mm: (3,) head frame; chart_irradiance: (k,) each light's relative
    irradiance on the calibration chart; models: k, each light's model for this camera.

    Returns :class:`~scancolour.per_point.PointColour` exactly as ``point_colour`` does:
    ``xyz`` and ``lab`` (n, 3) float64 (NaN where no image was usable), ``images`` (n,)
    uint8 and, with ``keep_signals``, ``image_signal`` (n, k) float32. ``out``: arrays of
    those shapes and types to write into instead (e.g. rows of a larger result; returned).
    """
    if settings.ab_statistic not in ("median", "mean"):
        raise ValueError(f"ab_statistic must be 'median' or 'mean', not {settings.ab_statistic!r}")
    if not len(images) == len(lights) == len(chart_irradiance) == len(models) > 0:
        raise ValueError(f"need one light, chart irradiance and model per image; got {len(images)}, {len(lights)}, "
                         f"{len(chart_irradiance)}, {len(models)}")
    points, normals = np.ascontiguousarray(points, np.float32), np.ascontiguousarray(normals, np.float32)
    if points.ndim != 2 or points.shape[1] != 3 or normals.shape != points.shape or len(pixels) != len(points):
        raise ValueError(f"points and normals must be (n, 3) and pixels (n, 2); got {points.shape}, {normals.shape}, {np.shape(pixels)}")
    arrays = _image_tuples(images, ambient)
    pixels = _checked_pixels(pixels, arrays["images"][0].shape)
    n, k = len(points), len(images)
    if out is None:
        out = PointColour(np.empty((n, 3)), np.empty((n, 3)), np.empty(n, np.uint8), np.empty((n, k), np.float32) if keep_signals else None)
    _check_out(out, n, k, keep_signals)
    signal = out.image_signal if keep_signals else np.empty((0, k), np.float32)
    colour_points_kernel(points, normals, pixels, *arrays.values(), np.asarray(camera_centre_mm, dtype=np.float64).reshape(3),
                         *_light_tables(lights, chart_irradiance), _settings_table(settings), *_model_tables(models, illuminant_xy),
                         white_xyz(illuminant_xy), out.xyz, out.lab, out.images, keep_signals, signal)
    return out if keep_signals or out.image_signal is None else PointColour(out.xyz, out.lab, out.images)
