"""Colour models from linear camera RGB to CIE XYZ, chosen by leave-one-out dE2000 on the
chart, not by training error: a 20-term cubic on 24 patches fits the chart almost exactly and
everything else badly. The public face of :mod:`scancolour.model_forms` and
:mod:`scancolour.model_fit` (whose docstring states the array conventions).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from scancolour import logger
from scancolour.model_fit import (
    DEFAULT_OBSERVER,
    LOO_TIE_DE2000,
    MIN_DEGREES_OF_FREEDOM,
    MIN_PATCHES,
    ColourModel,
    checked_patches,
    checked_xy,
    delta_e2000,
    fit_checked,
    fit_colour_model,
)
from scancolour.model_forms import DEFAULT_FORMS, ModelForm, expand

__all__ = [
    "DEFAULT_FORMS",
    "DEFAULT_OBSERVER",
    "ColourModel",
    "FitReport",
    "ModelForm",
    "delta_e2000",
    "expand",
    "fit_colour_model",
    "leave_one_out_de2000",
    "select_colour_model",
]


def leave_one_out_de2000(
    rgb: np.ndarray, xyz: np.ndarray, form: ModelForm, *, illuminant_xy: np.ndarray
) -> np.ndarray:
    """(n,) dE2000 of each patch as predicted by ``form`` fitted on the other n - 1 patches."""
    rgb, xyz = checked_patches(rgb, xyz, form.terms + 1)
    xy = checked_xy(illuminant_xy)
    return delta_e2000(_loo_predictions(rgb, xyz, form, xy), xyz, illuminant_xy=xy)


def _loo_predictions(
    rgb: np.ndarray, xyz: np.ndarray, form: ModelForm, xy: np.ndarray
) -> np.ndarray:
    rows = []
    for i in range(len(rgb)):
        model = fit_checked(
            np.delete(rgb, i, axis=0), np.delete(xyz, i, axis=0), form, xy, DEFAULT_OBSERVER
        )
        rows.append(model.apply(rgb[i : i + 1])[0])
    return np.array(rows)


@dataclass(frozen=True)
class FitReport:
    """How one candidate form did on the chart. When ``skipped`` is non-empty (its reason), the
    form was not fitted and the four dE2000 values are NaN."""

    form_name: str
    terms: int
    train_mean_de2000: float
    train_max_de2000: float
    loo_mean_de2000: float
    loo_max_de2000: float
    skipped: str = ""


def _report(rgb: np.ndarray, xyz: np.ndarray, form: ModelForm, xy: np.ndarray) -> FitReport:
    limit = len(rgb) - MIN_DEGREES_OF_FREEDOM
    if form.terms > limit:
        reason = (
            f"{form.terms} terms > {len(rgb)} patches - {MIN_DEGREES_OF_FREEDOM} degrees of freedom"
        )
        nan = float("nan")  # no dE2000 figures: the form was not fitted
        return FitReport(form.name, form.terms, nan, nan, nan, nan, skipped=reason)
    train = delta_e2000(
        fit_checked(rgb, xyz, form, xy, DEFAULT_OBSERVER).apply(rgb), xyz, illuminant_xy=xy
    )
    loo = delta_e2000(_loo_predictions(rgb, xyz, form, xy), xyz, illuminant_xy=xy)
    return FitReport(
        form.name,
        form.terms,
        float(train.mean()),
        float(train.max()),
        float(loo.mean()),
        float(loo.max()),
    )


def _best(reports: Sequence[FitReport]) -> FitReport:
    fitted = [r for r in reports if not r.skipped]
    lowest = min(r.loo_mean_de2000 for r in fitted)
    tied = [r for r in fitted if r.loo_mean_de2000 <= lowest + LOO_TIE_DE2000]
    return min(tied, key=lambda r: (r.terms, r.loo_mean_de2000))


def select_colour_model(
    rgb: np.ndarray,
    xyz: np.ndarray,
    forms: Sequence[ModelForm] = DEFAULT_FORMS,
    *,
    illuminant_xy: np.ndarray,
    observer: str = DEFAULT_OBSERVER,
) -> tuple[ColourModel, tuple[FitReport, ...]]:
    """Fit every form with terms <= n - MIN_DEGREES_OF_FREEDOM, pick the lowest leave-one-out
    mean dE2000 (within LOO_TIE_DE2000: fewer terms), refit it on all n >= MIN_PATCHES patches.
    Returns the model and one report per form, in the order of ``forms``.

    A camera photographs a colour chart under one light; for that camera-light pair this fits
    a model from RGB to XYZ of the chart under the stated illuminant and observer, or from
    cube-root RGB to CIELab (Hardeberg 2001). Inputs are never modified."""
    rgb, xyz = checked_patches(rgb, xyz, MIN_PATCHES)
    xy = checked_xy(illuminant_xy)
    reports = tuple(_report(rgb, xyz, form, xy) for form in forms)
    if all(r.skipped for r in reports):
        raise ValueError(
            f"no candidate form fits {len(rgb)} patches with {MIN_DEGREES_OF_FREEDOM} spare; "
            "photograph more patches or pass simpler forms"
        )
    best = _best(reports)
    form = next(f for f in forms if f.name == best.form_name)
    logger.info(
        "colour model %s: LOO dE2000 mean %.2f max %.2f",
        best.form_name,
        best.loo_mean_de2000,
        best.loo_max_de2000,
    )
    return fit_checked(rgb, xyz, form, xy, observer), reports
