"""Fitting and applying one colour model; the thresholds of fitting and of selection.

Conventions for :mod:`scancolour.models`: ``rgb`` (n, 3) float64 linear camera RGB, dark
removed; ``xyz`` (n, 3) float64 CIE XYZ on the 0-1 scale (white Y = 1; colour-science's
``sd_to_XYZ`` gives 0-100); ``illuminant_xy`` (2,) that white's chromaticity. Inputs are
never modified.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np

import colour
from scancolour import logger
from scancolour.model_forms import ModelForm, expand

_T = TypeVar("_T")

# --- Thresholds, all in one place -------------------------------------------------------------
# A candidate form is fitted only if terms <= n_patches - MIN_DEGREES_OF_FREEDOM; others are
# reported as skipped. With a 24-patch chart the 20-term cubic is still tried (and rejected by
# leave-one-out), the 22-term root-polynomial of degree 4 is not.
MIN_DEGREES_OF_FREEDOM = 3
# Fewest chart patches select_colour_model accepts: the 3x3 matrix with its spare patches.
MIN_PATCHES = 3 + MIN_DEGREES_OF_FREEDOM
# Leave-one-out mean dE2000 values closer than this are a tie, won by the form with fewer terms.
LOO_TIE_DE2000 = 0.01
# Every channel of every chart patch must exceed this (linear RGB, dark removed).
MIN_PATCH_SIGNAL = 0.0
# A chart patch with Y above this is taken as XYZ on the 0-100 scale rather than 0-1.
MAX_PLAUSIBLE_Y = 2.0

DEFAULT_OBSERVER = "CIE 1931 2 Degree Standard Observer"
_DICT_FIELDS = ("form", "matrix", "illuminant_xy", "observer")


def _xyz_to_lab(xyz: np.ndarray, illuminant_xy: np.ndarray) -> np.ndarray:
    with colour.domain_range_scale("reference"):
        return np.asarray(colour.XYZ_to_Lab(xyz, illuminant_xy), dtype=np.float64)


def _lab_to_xyz(lab: np.ndarray, illuminant_xy: np.ndarray) -> np.ndarray:
    with colour.domain_range_scale("reference"):
        return np.asarray(colour.Lab_to_XYZ(lab, illuminant_xy), dtype=np.float64)


def _read_only(a: Any, field: str, shape: tuple[int, ...]) -> np.ndarray:
    values = np.array(a, dtype=np.float64)
    if values.shape != shape or not np.isfinite(values).all():
        raise ValueError(
            f"{field} must be a finite array of shape {shape}, got shape {values.shape}"
        )
    values.flags.writeable = False
    return values


def checked_xy(illuminant_xy: Any) -> np.ndarray:
    """(2,) read-only float64 copy of a chromaticity, or ValueError."""
    xy = _read_only(illuminant_xy, "illuminant_xy", (2,))
    if xy.min() <= 0 or xy.sum() >= 1:
        raise ValueError(f"illuminant_xy {xy.tolist()} is not a chromaticity (x, y > 0, x + y < 1)")
    return xy


def _checked_observer(observer: Any) -> str:
    if not isinstance(observer, str) or not observer:
        raise ValueError(f"observer must be a non-empty string, got {observer!r}")
    return observer


@dataclass(frozen=True, eq=False)
class ColourModel:
    """A fitted model. matrix: (form.terms, 3) float64; illuminant_xy: (2,) float64, the white
    of the target XYZ (and of CIELab for ``cube-root-lab``); observer: CMFS name."""

    form: ModelForm
    matrix: np.ndarray
    illuminant_xy: np.ndarray
    observer: str = DEFAULT_OBSERVER

    def __post_init__(self) -> None:
        if not isinstance(self.form, ModelForm):
            raise ValueError(f"form must be a ModelForm, got {type(self.form).__name__}")
        object.__setattr__(self, "matrix", _read_only(self.matrix, "matrix", (self.form.terms, 3)))
        object.__setattr__(self, "illuminant_xy", checked_xy(self.illuminant_xy))
        _checked_observer(self.observer)

    def apply(self, rgb: np.ndarray) -> np.ndarray:
        """rgb: (n, 3) float64, linear camera RGB, dark removed -> (n, 3) XYZ, 0-1 scale."""
        predicted = expand(rgb, self.form) @ self.matrix
        return _lab_to_xyz(predicted, self.illuminant_xy) if self.form.targets_lab else predicted

    def to_dict(self) -> dict[str, Any]:
        """JSON-serialisable; :meth:`from_dict` restores it exactly."""
        form = {"kind": self.form.kind, "degree": int(self.form.degree)}
        return {
            "form": form,
            "matrix": self.matrix.tolist(),
            "illuminant_xy": self.illuminant_xy.tolist(),
            "observer": self.observer,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> ColourModel:
        """Inverse of :meth:`to_dict`; raises ValueError naming the first bad field."""
        if not isinstance(d, Mapping):
            raise ValueError(f"a colour model must be a mapping, got {type(d).__name__}")
        missing = [f for f in _DICT_FIELDS if f not in d]
        if missing:
            raise ValueError(f"colour model is missing field(s) {missing}")
        form = _parsed("form", lambda: ModelForm(**d["form"]))
        matrix = _parsed(
            "matrix", lambda: _read_only(_numbers(d["matrix"]), "matrix", (form.terms, 3))
        )
        xy = _parsed("illuminant_xy", lambda: checked_xy(_numbers(d["illuminant_xy"])))
        observer = _parsed("observer", lambda: _checked_observer(d["observer"]))
        return cls(form, matrix, xy, observer)


def _parsed(field: str, parse: Callable[[], _T]) -> _T:
    try:
        return parse()
    except (TypeError, ValueError, KeyError) as exc:
        raise ValueError(f"colour model field {field!r} is invalid: {exc}") from exc


def _numbers(value: Any) -> np.ndarray:
    array = np.asarray(value)
    if array.dtype.kind not in "iuf":
        raise ValueError(f"expected numbers, got {array.dtype} values")
    return array


def checked_patches(rgb: Any, xyz: Any, min_patches: int) -> tuple[np.ndarray, np.ndarray]:
    """float64 copies of chart (n, 3) rgb and xyz, or a ValueError naming the problem and fix."""
    rgb, xyz = np.array(rgb, dtype=np.float64), np.array(xyz, dtype=np.float64)
    for name, a in (("rgb", rgb), ("xyz", xyz)):
        if a.ndim != 2 or a.shape[1] != 3:
            raise ValueError(f"{name} must have shape (n, 3), one row per patch; got {a.shape}")
        if not np.isfinite(a).all():
            bad = np.flatnonzero(~np.isfinite(a).all(axis=1)).tolist()
            raise ValueError(
                f"{name} has NaN/inf in patch rows {bad}; drop or re-measure those patches"
            )
    if len(rgb) != len(xyz):
        raise ValueError(
            f"rgb has {len(rgb)} patches but xyz has {len(xyz)}; "
            "pass the same patches in the same order"
        )
    if len(rgb) < min_patches:
        raise ValueError(
            f"{len(rgb)} patches is too few (need >= {min_patches}); photograph a full chart"
        )
    _check_signal(rgb, xyz)
    return rgb, xyz


def _check_signal(rgb: np.ndarray, xyz: np.ndarray) -> None:
    dark = np.flatnonzero((rgb <= MIN_PATCH_SIGNAL).any(axis=1)).tolist()
    if dark:
        raise ValueError(
            f"rgb patch rows {dark} have zero or negative signal; check the dark offset and "
            "exposure, or leave those patches out"
        )
    if (xyz < 0).any() or (xyz[:, 1] <= 0).any():
        raise ValueError(
            "xyz has negative components or Y <= 0; reference XYZ must be of real reflectances"
        )
    if xyz[:, 1].max() > MAX_PLAUSIBLE_Y:
        raise ValueError(
            f"xyz has Y up to {xyz[:, 1].max():.3g}: looks like the 0-100 scale; divide by 100"
        )


def fit_colour_model(
    rgb: np.ndarray,
    xyz: np.ndarray,
    form: ModelForm,
    *,
    illuminant_xy: np.ndarray,
    observer: str = DEFAULT_OBSERVER,
) -> ColourModel:
    """Least-squares fit of ``form`` on all patches (in CIELab for ``cube-root-lab``).

    rgb: (n, 3) linear camera RGB, dark removed; xyz: (n, 3) 0-1 XYZ; n >= form.terms.
    """
    rgb, xyz = checked_patches(rgb, xyz, form.terms)
    return fit_checked(rgb, xyz, form, checked_xy(illuminant_xy), observer)


def fit_checked(
    rgb: np.ndarray, xyz: np.ndarray, form: ModelForm, xy: np.ndarray, observer: str
) -> ColourModel:
    """:func:`fit_colour_model` on arrays already checked by :func:`checked_patches`."""
    target = _xyz_to_lab(xyz, xy) if form.targets_lab else xyz
    matrix, _, rank, _ = np.linalg.lstsq(expand(rgb, form), target, rcond=None)
    if rank < form.terms:
        logger.debug(
            "%s: design matrix has rank %d < %d terms (leave-one-out will judge it)",
            form.name,
            rank,
            form.terms,
        )
    return ColourModel(form, matrix, xy, observer)


def delta_e2000(xyz_a: np.ndarray, xyz_b: np.ndarray, *, illuminant_xy: np.ndarray) -> np.ndarray:
    """CIEDE2000 between (n, 3) 0-1 XYZ arrays, both taken relative to ``illuminant_xy``: (n,)."""
    a, b = np.asarray(xyz_a, dtype=np.float64), np.asarray(xyz_b, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(
            f"xyz_a and xyz_b must both have shape (n, 3); got {a.shape} and {b.shape}"
        )
    xy = checked_xy(illuminant_xy)
    lab_a, lab_b = _xyz_to_lab(a, xy), _xyz_to_lab(b, xy)
    return np.atleast_1d(
        np.asarray(colour.delta_E(lab_a, lab_b, method="CIE 2000"), dtype=np.float64)
    )
