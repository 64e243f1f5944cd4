"""The compiled per-point colour gives what the numpy reference gives (headdriver's
ExposureStack.rgb_at, lighting, mirror angles and point_colour) on a seeded synthetic scene of
raw Bayer frames (saturated pixels, channels without signal, unknown normals, a light that barely
reaches,
highlights), for models of every kind, with pooled chroma and with exposure stacks; and every
form's exponent table reproduces its design matrix."""

from __future__ import annotations

from fractions import Fraction

import numba
import numpy as np
import pytest

from headdriver.colour_images import ExposureStack, exposure_stack
from headdriver.interfaces import SensorInfo
from scancolour.lighting import LightGeometry, mirror_angle_deg, relative_irradiance
from scancolour.model_forms import _TERMS, ModelForm, expand
from scancolour.models import ColourModel, fit_colour_model
from scancolour.point_colour import (
    ColourSettings,
    PointColour,
    colour_points,
    exponent_table,
    monomials,
)
from scancolour.point_colour_kernels import FASTMATH, _cube_roots, _median
from scancolour.point_colour_reference import point_colour

D65_XY = np.array([0.31272, 0.32903])
D50_XY = np.array([0.34567, 0.35850])
M = np.array(
    [[0.41, 0.36, 0.18], [0.21, 0.72, 0.07], [0.02, 0.12, 0.95]]
)  # camera RGB -> XYZ before a mild non-linearity
WIDTH, HEIGHT, POINTS = 40, 31, 4000  # an odd height: cells past the edge mirror it
INFO = SensorInfo(WIDTH, HEIGHT, 12, "GRBG", 64.0, 3.69, "test", "s1", 3.7, 2.4)
FULL_DN = 4095
CAMERA_CENTRE = np.array([60.0, 0.0, 0.0])


def _light(
    name: str,
    position: tuple[float, float, float],
    aim: tuple[float, float, float],
    exponent: float,
) -> LightGeometry:
    axis = np.subtract(aim, position) / np.linalg.norm(np.subtract(aim, position))
    return LightGeometry(name, position, tuple(axis), exponent, 500.0)


# Four on the head around the cameras, two on a column; the last one rakes the wall and barely
# reaches much of it.
LIGHTS = (
    _light("head-left-top", (-150.0, -100.0, 0.0), (0.0, 0.0, 500.0), 1.0),
    _light("head-right-top", (150.0, -100.0, 0.0), (0.0, 0.0, 500.0), 1.0),
    _light("head-left-bottom", (-150.0, 100.0, 0.0), (0.0, 0.0, 500.0), 2.0),
    _light("head-right-bottom", (150.0, 100.0, 0.0), (0.0, 0.0, 500.0), 1.0),
    _light("column-left", (-700.0, 0.0, 150.0), (-100.0, 0.0, 500.0), 1.5),
    _light("column-right", (500.0, 0.0, 450.0), (520.0, 0.0, 900.0), 1.0),
)


def _scene(seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[np.ndarray], np.ndarray]:
    """Points on a wall ~500 mm in front of the head, normals near its normal (some unknown),
    pixels, and six lights' raw Bayer frames with an ambient frame (saturated and dark pixels)."""
    rng = np.random.default_rng(seed)
    points = np.column_stack(
        [
            rng.uniform(-250, 250, POINTS),
            rng.uniform(-200, 200, POINTS),
            rng.uniform(480, 520, POINTS),
        ]
    )
    normals = np.array([0.0, 0.0, -1.0]) + rng.normal(0.0, 0.12, (POINTS, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    normals[rng.random(POINTS) < 0.05] = np.nan
    pixels = np.column_stack(
        [rng.integers(0, WIDTH, POINTS), rng.integers(0, HEIGHT, POINTS)]
    ).astype(np.uint16)
    ambient = rng.integers(50, 400, (HEIGHT, WIDTH)).astype(np.uint16)
    images = [
        _raw(ambient + rng.integers(-300, 3500, (HEIGHT, WIDTH)), rng, 0.004) for _ in LIGHTS
    ]  # some at or below the ambient
    for image in images:  # a corner each light misses: no signal there, even in a window's mean
        image[:6, :6] = np.clip(ambient[:6, :6].astype(int) - 100, 0, None)
    return points.astype(np.float32), normals.astype(np.float32), pixels, images, ambient


def _raw(values: np.ndarray, rng: np.random.Generator, saturated: float) -> np.ndarray:
    """A 12-bit raw frame of ``values``, a fraction ``saturated`` of its pixels at full scale."""
    raw = np.clip(values, 0, FULL_DN).astype(np.uint16)
    raw[rng.random(raw.shape) < saturated] = FULL_DN
    return raw


def _single(images: list[np.ndarray], ambient: np.ndarray, window: int) -> list[ExposureStack]:
    """Each light at one exposure over the ambient frame, chroma over ``window`` cells (0: none)."""
    return [exposure_stack([image], [ambient], INFO, [150.0], window) for image in images]


def _stacks(
    images: list[np.ndarray], ambient: np.ndarray, seed: int, window: int
) -> list[ExposureStack]:
    """Each light at 150 and 600 ms: the long exposure four times the light (saturating more
    often) over its own ambient frame."""
    rng = np.random.default_rng(seed)
    long_ambient = _raw(ambient * 4.0 + rng.integers(0, 40, ambient.shape), rng, 0.0)
    stacks = []
    for image in images:
        light = image.astype(np.float64) - ambient
        long = _raw(long_ambient + 4.0 * light + rng.normal(0.0, 30.0, light.shape), rng, 0.01)
        stacks.append(
            exposure_stack([image, long], [ambient, long_ambient], INFO, [150.0, 600.0], window)
        )
    return stacks


def _model(form: ModelForm, seed: int, illuminant_xy: np.ndarray = D65_XY) -> ColourModel:
    """A model fitted on 30 synthetic patches of corrected RGB in the scene's range."""
    rng = np.random.default_rng(seed)
    rgb = rng.uniform(300.0, 40000.0, (30, 3))
    xyz = (np.clip(rgb / 45000.0, 0, None) @ M.T) ** 1.08
    return fit_colour_model(rgb, xyz, form, illuminant_xy=illuminant_xy)


MODEL_SETS = {
    "mixed": [
        ModelForm("linear", 1),
        ModelForm("polynomial", 2),
        ModelForm("root-polynomial", 3),
        ModelForm("cube-root-lab", 2),
        ModelForm("polynomial", 3),
        ModelForm("cube-root-lab", 3),
    ],
    "roots": [
        ModelForm("root-polynomial", 4),
        ModelForm("root-polynomial", 2),
        ModelForm("cube-root-lab", 1),
        ModelForm("polynomial", 1),
        ModelForm("root-polynomial", 1),
        ModelForm("cube-root-lab", 3),
    ],
}


def _models(name: str) -> list[ColourModel]:
    models = [_model(form, seed) for seed, form in enumerate(MODEL_SETS[name])]
    if name == "roots":  # a Lab model fitted for another white: converted through XYZ
        models[2] = _model(MODEL_SETS[name][2], 2, D50_XY)
    return models


def _chart_irradiance() -> np.ndarray:
    centre = np.array([[0.0, 0.0, 500.0]])
    return np.array(
        [relative_irradiance(centre, np.array([[0.0, 0.0, -1.0]]), light)[0] for light in LIGHTS]
    )


def _numpy_colour(
    points: np.ndarray,
    normals: np.ndarray,
    pixels: np.ndarray,
    measured: list[tuple[np.ndarray, np.ndarray]],
    models: list[ColourModel],
    settings: ColourSettings,
) -> PointColour:
    """The reference: the inputs built as cell.measure.point_colour did before the kernel; measured:
    each light's (rgb (n, 3), saturated (n,)) from headdriver's ExposureStack.rgb_at."""
    points = points.astype(np.float64)
    normals = normals.astype(np.float64)
    missing = ~np.isfinite(normals).all(axis=1)
    normals[missing] = -points[missing] / np.linalg.norm(points[missing], axis=1, keepdims=True)
    rgb, saturated = (
        np.stack([m[0] for m in measured], axis=1),
        np.stack([m[1] for m in measured], axis=1),
    )
    irradiance = np.stack([relative_irradiance(points, normals, light) for light in LIGHTS], axis=1)
    mirror = np.stack(
        [mirror_angle_deg(points, normals, CAMERA_CENTRE, light) for light in LIGHTS], axis=1
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        return point_colour(
            rgb,
            saturated,
            irradiance,
            mirror,
            _chart_irradiance(),
            models,
            illuminant_xy=D65_XY,
            settings=settings,
            keep_signals=True,
        )


def _assert_same(got: PointColour, expected: PointColour) -> None:
    assert (
        got.lab.dtype == got.xyz.dtype == np.float32
        and got.images.dtype == np.uint8
        and got.image_signal.dtype == np.float32
    )
    np.testing.assert_array_equal(got.images, expected.images)
    np.testing.assert_allclose(got.lab, expected.lab, rtol=0, atol=1e-4)
    # two float32 ulps: the kernel's fast-math division (arcp) may round a ratio differently from
    # numpy's
    np.testing.assert_allclose(
        got.xyz, expected.xyz, rtol=2 * float(np.finfo(np.float32).eps), atol=1e-9
    )
    np.testing.assert_allclose(got.image_signal, expected.image_signal, rtol=1e-6)


@pytest.mark.parametrize("model_set", sorted(MODEL_SETS))
@pytest.mark.parametrize(
    "settings",
    [
        ColourSettings(),
        ColourSettings(ab_statistic="mean"),
        ColourSettings(min_irradiance_ratio=0.0, specular_cone_deg=25.0, min_images=3),
    ],
    ids=["median", "mean", "unlit-allowed"],
)
def test_the_kernel_gives_what_the_numpy_reference_gives(
    model_set: str, settings: ColourSettings
) -> None:
    points, normals, pixels, images, ambient = _scene(seed=7)
    models, stacks = _models(model_set), _single(images, ambient, window=0)
    expected = _numpy_colour(
        points, normals, pixels, [stack.rgb_at(pixels) for stack in stacks], models, settings
    )
    got = colour_points(
        points,
        normals,
        pixels,
        stacks,
        LIGHTS,
        CAMERA_CENTRE,
        _chart_irradiance(),
        models,
        illuminant_xy=D65_XY,
        settings=settings,
        keep_signals=True,
    )
    _assert_same(got, expected)
    counts = np.bincount(expected.images, minlength=7)
    assert counts[0] > 0 and counts[1:3].sum() > 0 and counts[3:].sum() > 0, (
        counts
    )  # every case of combine_lab met


@pytest.mark.parametrize("stacked", [False, True], ids=["single", "stacked"])
@pytest.mark.parametrize("window", [0, 1, 3], ids=["pixel", "one-cell", "pooled"])
def test_pooled_chroma_and_exposure_stacks_are_read_as_headdriver_reads_them(
    stacked: bool, window: int
) -> None:
    points, normals, pixels, images, ambient = _scene(seed=11)
    models = _models("mixed")
    stacks = (
        _stacks(images, ambient, seed=12, window=window)
        if stacked
        else _single(images, ambient, window)
    )
    measured = [stack.rgb_at(pixels) for stack in stacks]
    with np.errstate(invalid="ignore"):
        expected = _numpy_colour(points, normals, pixels, measured, models, ColourSettings())
    got = colour_points(
        points,
        normals,
        pixels,
        stacks,
        LIGHTS,
        CAMERA_CENTRE,
        _chart_irradiance(),
        models,
        illuminant_xy=D65_XY,
        keep_signals=True,
    )
    _assert_same(got, expected)
    if window:
        assert any(
            np.isnan(m[0][:, 0]).any() for m in measured
        )  # windows without green: not usable


def test_the_scene_meets_every_reason_to_leave_an_image_out() -> None:
    points, normals, pixels, images, ambient = _scene(seed=7)
    reference = _numpy_colour(
        points,
        normals,
        pixels,
        [stack.rgb_at(pixels) for stack in _single(images, ambient, window=0)],
        _models("mixed"),
        ColourSettings(),
    )
    signal = reference.image_signal
    assert (
        np.isinf(signal).mean() > 0.02 and np.isnan(signal).mean() > 0.05
    )  # saturated; barely lit
    mirror = np.stack(
        [
            mirror_angle_deg(
                points.astype(float),
                np.nan_to_num(normals.astype(float), nan=0.0),
                CAMERA_CENTRE,
                light,
            )
            for light in LIGHTS
        ],
        axis=1,
    )
    assert (mirror < 15.0).mean() > 0.05  # highlights


def test_without_signals_none_are_returned_and_colour_is_the_same() -> None:
    points, normals, pixels, images, ambient = _scene(seed=3)
    models, stacks = _models("mixed"), _single(images, ambient, window=3)
    with_signals = colour_points(
        points,
        normals,
        pixels,
        stacks,
        LIGHTS,
        CAMERA_CENTRE,
        _chart_irradiance(),
        models,
        illuminant_xy=D65_XY,
        keep_signals=True,
    )
    plain = colour_points(
        points,
        normals,
        pixels,
        stacks,
        LIGHTS,
        CAMERA_CENTRE,
        _chart_irradiance(),
        models,
        illuminant_xy=D65_XY,
    )
    assert plain.image_signal is None
    np.testing.assert_array_equal(plain.lab, with_signals.lab)
    np.testing.assert_array_equal(plain.images, with_signals.images)


def test_pixels_outside_the_images_are_refused() -> None:
    points, normals, pixels, images, ambient = _scene(seed=3)
    pixels[0] = (WIDTH, 0)
    with pytest.raises(ValueError, match="inside"):
        colour_points(
            points,
            normals,
            pixels,
            _single(images, ambient, window=0),
            LIGHTS,
            CAMERA_CENTRE,
            _chart_irradiance(),
            _models("mixed"),
            illuminant_xy=D65_XY,
        )


@pytest.mark.parametrize("kind, degree", sorted(_TERMS))
def test_every_forms_exponent_table_reproduces_its_design_matrix(kind: str, degree: int) -> None:
    form = ModelForm(kind, degree)
    numerators, denominator = exponent_table(form)
    assert numerators.shape == (form.terms, 3) and denominator <= 12
    rgb = np.random.default_rng(5).uniform(1e-3, 5e4, (200, 3))
    np.testing.assert_allclose(
        monomials(rgb, numerators, denominator), expand(rgb, form), rtol=1e-11
    )


def _ulps_from_cube_root(y: float, x: float) -> float:
    """How far y is from the exact cube root of x, in units of y's last place (a Newton step
    in exact rational arithmetic is far closer to the root than an ulp)."""
    y_, x_ = Fraction(y), Fraction(x)
    return float(abs((y_**3 - x_) / (3 * y_**2)) / Fraction(float(np.spacing(y))))


@numba.njit(fastmath=FASTMATH, error_model="numpy")
def _cube_roots_as_in_the_kernel(x: np.ndarray) -> np.ndarray:
    out = np.empty_like(x)
    _cube_roots(x, x.size, out)
    return out


def test_the_compiled_cube_root_is_within_an_ulp() -> None:
    positive = np.concatenate(
        [np.logspace(-300, 300, 1501), np.random.default_rng(2).uniform(0.0, 2.0, 1500), [5e-320]]
    )
    roots = _cube_roots_as_in_the_kernel(positive)
    assert (
        max(_ulps_from_cube_root(y, v) for y, v in zip(roots, positive, strict=True)) < 0.7
    )  # glibc's np.cbrt: up to ~2.6
    negative = -positive[positive > 0]
    # not positive normal: libm's cbrt as compiled (it may differ from numpy's own by an ulp,
    # machine to machine)
    assert (
        max(
            _ulps_from_cube_root(y, v)
            for y, v in zip(_cube_roots_as_in_the_kernel(negative), negative, strict=True)
        )
        < 3.0
    )
    special = np.array(
        [0.0, -8.0, 27.0, np.inf, -np.inf, np.nan]
    )  # exact (not glibc's, which may differ by an ulp elsewhere)
    np.testing.assert_array_equal(
        _cube_roots_as_in_the_kernel(special), [0.0, -2.0, 3.0, np.inf, -np.inf, np.nan]
    )


@numba.njit(fastmath=FASTMATH, error_model="numpy")
def _median_as_in_the_kernel(values: np.ndarray, count: int) -> float:
    return _median(values.copy(), count)


def test_the_compiled_median_is_numpys_for_every_count() -> None:
    rng = np.random.default_rng(4)
    for count in range(1, 9):
        for _ in range(50):
            values = rng.normal(50.0, 20.0, 8).round(rng.integers(0, 3))  # ties too
            assert _median_as_in_the_kernel(values, count) == np.median(values[:count])
