"""Colour models (scancolour.models) against colour-science spectra: a Nikon 5100 under a white
LED photographs the ColorChecker; reference XYZ is under D65, CIE 1931 2 degree; the held-out
set is the 99 CIE 2017 colour-fidelity samples, none of them on the chart."""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pytest
from colour.quality.cfi2017 import load_TCS_CIE2017

import colour
from scancolour.models import (
    DEFAULT_FORMS,
    ColourModel,
    FitReport,
    ModelForm,
    delta_e2000,
    expand,
    fit_colour_model,
    leave_one_out_de2000,
    select_colour_model,
)

SHAPE = colour.SpectralShape(380, 780, 5)
OBSERVER = "CIE 1931 2 Degree Standard Observer"
LINEAR = ModelForm("linear", 1)
CUBIC = ModelForm("polynomial", 3)
SRGB_TO_XYZ = np.array(
    [[0.4124, 0.3576, 0.1805], [0.2126, 0.7152, 0.0722], [0.0193, 0.1192, 0.9505]]
)


def _aligned(
    spectrum: colour.SpectralDistribution | colour.MultiSpectralDistributions,
) -> np.ndarray:
    return spectrum.copy().align(SHAPE).values


@dataclass(frozen=True)
class Scene:
    """Spectra on SHAPE: chart (24, w) and held_out (99, w) reflectances, camera (w, 3),
    led and d65 (w,), cmfs (w, 3)."""

    chart: np.ndarray
    held_out: np.ndarray
    camera: np.ndarray
    led: np.ndarray
    d65: np.ndarray
    cmfs: np.ndarray

    def rgb(self, reflectance: np.ndarray) -> np.ndarray:
        """Camera RGB under the LED, each channel scaled so a perfect white reads 1."""
        return (reflectance * self.led) @ self.camera / (self.led @ self.camera)

    def xyz(self, reflectance: np.ndarray) -> np.ndarray:
        """XYZ under D65, 0-1 scale (perfect white Y = 1)."""
        return (reflectance * self.d65) @ self.cmfs / (self.d65 @ self.cmfs[:, 1])

    @property
    def white_xy(self) -> np.ndarray:
        return colour.XYZ_to_xy(self.xyz(np.ones((1, len(self.led))))[0])


@pytest.fixture(scope="module")
def scene() -> Scene:
    patches = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"].values()
    return Scene(
        chart=np.stack([_aligned(sd) for sd in patches]),
        held_out=_aligned(load_TCS_CIE2017(SHAPE)).T,
        camera=_aligned(colour.MSDS_CAMERA_SENSITIVITIES["Nikon 5100 (NPL)"]),
        led=_aligned(colour.SDS_ILLUMINANTS["LED-B4"]),
        d65=_aligned(colour.SDS_ILLUMINANTS["D65"]),
        cmfs=_aligned(colour.MSDS_CMFS[OBSERVER]),
    )


@pytest.fixture(scope="module")
def selection(scene: Scene) -> tuple[ColourModel, tuple[FitReport, ...]]:
    return select_colour_model(
        scene.rgb(scene.chart), scene.xyz(scene.chart), illuminant_xy=scene.white_xy
    )


def _report(reports: tuple[FitReport, ...], name: str) -> FitReport:
    return next(r for r in reports if r.form_name == name)


def _linear_world(n: int = 24, seed: int = 7) -> tuple[np.ndarray, np.ndarray]:
    rgb = np.random.default_rng(seed).uniform(0.05, 1.0, size=(n, 3))
    return rgb, rgb @ SRGB_TO_XYZ.T


def test_scene_xyz_matches_colour_science(scene: Scene) -> None:
    sd = colour.SDS_COLOURCHECKERS["ColorChecker N Ohta"]["dark skin"].copy().align(SHAPE)
    cmfs = colour.MSDS_CMFS[OBSERVER].copy().align(SHAPE)
    d65 = colour.SDS_ILLUMINANTS["D65"].copy().align(SHAPE)
    expected = colour.sd_to_XYZ(sd, cmfs, d65, method="Integration") / 100  # 0-100 by default
    np.testing.assert_allclose(scene.xyz(scene.chart[:1])[0], expected, rtol=1e-9)
    assert scene.chart.shape == (24, 81) and scene.held_out.shape == (99, 81)


def test_linear_world_is_recovered_exactly() -> None:
    rgb, xyz = _linear_world()
    xy = colour.XYZ_to_xy(SRGB_TO_XYZ.sum(axis=1))
    model = fit_colour_model(rgb, xyz, LINEAR, illuminant_xy=xy)
    np.testing.assert_allclose(model.matrix.T, SRGB_TO_XYZ, atol=1e-9)
    assert leave_one_out_de2000(rgb, xyz, LINEAR, illuminant_xy=xy).max() < 1e-6
    chosen, reports = select_colour_model(rgb, xyz, illuminant_xy=xy)
    assert chosen.form == LINEAR  # the polynomials tie at ~0 and lose on term count
    assert _report(reports, "polynomial-3").loo_mean_de2000 < 1e-4


@pytest.mark.parametrize(
    "form", [LINEAR, ModelForm("root-polynomial", 2), ModelForm("root-polynomial", 3)]
)
def test_root_polynomials_are_exposure_invariant(scene: Scene, form: ModelForm) -> None:
    rgb = scene.rgb(scene.chart)
    model = fit_colour_model(rgb, scene.xyz(scene.chart), form, illuminant_xy=scene.white_xy)
    for k in (0.3, 2.5):
        np.testing.assert_allclose(model.apply(k * rgb), k * model.apply(rgb), rtol=0, atol=1e-9)


@pytest.mark.parametrize("form", [ModelForm("polynomial", 2), CUBIC, ModelForm("cube-root-lab", 2)])
def test_polynomials_are_not_exposure_invariant(scene: Scene, form: ModelForm) -> None:
    rgb = scene.rgb(scene.chart)
    model = fit_colour_model(rgb, scene.xyz(scene.chart), form, illuminant_xy=scene.white_xy)
    assert np.abs(model.apply(0.5 * rgb) - 0.5 * model.apply(rgb)).max() > 1e-3


def test_cubic_overfits_and_is_not_selected(
    selection: tuple[ColourModel, tuple[FitReport, ...]],
) -> None:
    model, reports = selection
    linear, cubic = _report(reports, "linear"), _report(reports, "polynomial-3")
    assert cubic.train_mean_de2000 < 0.5 * linear.train_mean_de2000  # measured 0.35 vs 1.16
    assert cubic.loo_mean_de2000 > 2.0 * linear.loo_mean_de2000  # measured 3.70 vs 1.30
    assert model.form != CUBIC
    assert model.form.name == min(reports, key=lambda r: r.loo_mean_de2000).form_name
    assert [r.form_name for r in reports] == [f.name for f in DEFAULT_FORMS]
    assert not any(r.skipped for r in reports)  # 20 terms <= 24 patches - 3


def test_selected_model_generalises_to_held_out_samples(
    scene: Scene, selection: tuple[ColourModel, tuple[FitReport, ...]]
) -> None:
    model, _ = selection
    rgb, xyz, xy = scene.rgb(scene.chart), scene.xyz(scene.chart), scene.white_xy

    def held_out(m: ColourModel) -> np.ndarray:
        return delta_e2000(
            m.apply(scene.rgb(scene.held_out)), scene.xyz(scene.held_out), illuminant_xy=xy
        )

    chosen = held_out(model)
    assert chosen.mean() <= 1.6 and chosen.max() <= 6.0  # measured root-polynomial-2: 1.38 / 5.17
    others = {
        f.name: held_out(fit_colour_model(rgb, xyz, f, illuminant_xy=xy)).mean()
        for f in DEFAULT_FORMS
    }
    assert chosen.mean() <= min(others.values()) + 0.1
    assert others["polynomial-3"] > 3.0 * chosen.mean()  # measured 5.21


def test_leave_one_out_refits_without_the_patch(scene: Scene) -> None:
    rgb, xyz, xy = scene.rgb(scene.chart), scene.xyz(scene.chart), scene.white_xy
    form = ModelForm("cube-root-lab", 2)
    loo = leave_one_out_de2000(rgb, xyz, form, illuminant_xy=xy)
    keep = np.arange(24) != 5
    model = fit_colour_model(rgb[keep], xyz[keep], form, illuminant_xy=xy)
    assert loo[5] == pytest.approx(
        delta_e2000(model.apply(rgb[5:6]), xyz[5:6], illuminant_xy=xy)[0], rel=1e-9
    )


@pytest.mark.parametrize("form", DEFAULT_FORMS, ids=lambda f: f.name)
def test_dict_round_trip_predicts_identically(scene: Scene, form: ModelForm) -> None:
    model = fit_colour_model(
        scene.rgb(scene.chart), scene.xyz(scene.chart), form, illuminant_xy=scene.white_xy
    )
    restored = ColourModel.from_dict(json.loads(json.dumps(model.to_dict())))
    assert restored.form == form and restored.observer == OBSERVER
    rgb = scene.rgb(scene.held_out)
    np.testing.assert_array_equal(restored.apply(rgb), model.apply(rgb))
    assert expand(rgb, form).shape == (99, form.terms)


@pytest.mark.parametrize(
    ("field", "corrupt"),
    [
        ("matrix", lambda d: d.pop("matrix")),
        ("matrix", lambda d: d["matrix"].pop()),
        ("matrix", lambda d: d["matrix"][0].__setitem__(0, None)),
        ("form", lambda d: d["form"].__setitem__("kind", "cubic")),
        ("form", lambda d: d["form"].__setitem__("degree", 2.0)),
        ("illuminant_xy", lambda d: d["illuminant_xy"].append(0.3)),
        ("observer", lambda d: d.__setitem__("observer", 2)),
    ],
)
def test_from_dict_names_the_bad_field(field: str, corrupt) -> None:
    rgb, xyz = _linear_world()
    d = fit_colour_model(rgb, xyz, LINEAR, illuminant_xy=[0.3127, 0.329]).to_dict()
    corrupt(d)
    with pytest.raises(ValueError, match=field):
        ColourModel.from_dict(d)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda rgb, xyz: (np.where(np.arange(24)[:, None] == 3, np.nan, rgb), xyz), "NaN"),
        (lambda rgb, xyz: (rgb[:5], xyz[:5]), "too few"),
        (lambda rgb, xyz: (rgb, xyz[:-1]), "same patches"),
        (lambda rgb, xyz: (rgb[:, :2], xyz), r"shape \(n, 3\)"),
        (lambda rgb, xyz: (rgb - 0.5, xyz), "negative signal"),
        (lambda rgb, xyz: (rgb, 100 * xyz), "0-100 scale"),
    ],
)
def test_bad_input_is_refused(change, message: str) -> None:
    rgb, xyz = change(*_linear_world())
    with pytest.raises(ValueError, match=message):
        select_colour_model(rgb, xyz, illuminant_xy=[0.3127, 0.329])


def test_bad_forms_and_too_small_charts_are_refused() -> None:
    for kind, degree in (("cubic", 1), ("linear", 2), ("polynomial", 4), ("root-polynomial", True)):
        with pytest.raises(ValueError, match="ModelForm"):
            ModelForm(kind, degree)
    rgb, xyz = _linear_world(n=9)
    with pytest.raises(ValueError, match="too few"):
        fit_colour_model(rgb, xyz, CUBIC, illuminant_xy=[0.3127, 0.329])
    _, reports = select_colour_model(rgb, xyz, illuminant_xy=[0.3127, 0.329])
    assert _report(reports, "polynomial-2").skipped and np.isnan(
        _report(reports, "polynomial-2").loo_mean_de2000
    )
    assert not _report(reports, "root-polynomial-2").skipped  # 6 terms <= 9 - 3


def test_inputs_are_not_modified(scene: Scene) -> None:
    rgb, xyz = scene.rgb(scene.chart), scene.xyz(scene.chart)
    xy = scene.white_xy
    copies = (rgb.copy(), xyz.copy(), xy.copy())
    model, _ = select_colour_model(rgb, xyz, illuminant_xy=xy)
    fit_colour_model(rgb, xyz, ModelForm("cube-root-lab", 3), illuminant_xy=xy).apply(rgb)
    leave_one_out_de2000(rgb, xyz, LINEAR, illuminant_xy=xy)
    delta_e2000(xyz, model.apply(rgb), illuminant_xy=xy)
    expand(rgb, ModelForm("root-polynomial", 3))
    for before, after in zip(copies, (rgb, xyz, xy), strict=True):
        np.testing.assert_array_equal(before, after)
    assert not model.matrix.flags.writeable
