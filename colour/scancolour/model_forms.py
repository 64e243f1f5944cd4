"""The forms a colour model can take (:class:`ModelForm`: four kinds, after Hardeberg (2001),
Cheung et al. (2004) and Finlayson et al. (2015)), and their design matrices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from colour.algebra import spow
from colour.characterisation import matrix_augmented_Cheung2004, polynomial_expansion_Finlayson2015

# (kind, degree) -> number of terms of the design matrix.
_TERMS: dict[tuple[str, int], int] = {
    ("linear", 1): 3,
    ("polynomial", 1): 4,
    ("polynomial", 2): 10,
    ("polynomial", 3): 20,
    ("root-polynomial", 1): 3,
    ("root-polynomial", 2): 6,
    ("root-polynomial", 3): 13,
    ("root-polynomial", 4): 22,
    ("cube-root-lab", 1): 4,
    ("cube-root-lab", 2): 10,
    ("cube-root-lab", 3): 20,
}
KINDS: tuple[str, ...] = ("linear", "polynomial", "root-polynomial", "cube-root-lab")


@dataclass(frozen=True)
class ModelForm:
    """The shape of a colour model: its ``kind`` and ``degree``.

    ``"linear"`` (degree 1 only)
        A 3x3 matrix on linear RGB, no constant: 3 terms. Black maps to black (the dark
        offset is removed before the model) and the model scales with exposure.
    ``"polynomial"`` (degree 1, 2 or 3)
        Cheung 2004 terms *with* a constant term: 4, 10 or 20 terms (degree 3 is the full
        cubic, :func:`colour.characterisation.matrix_augmented_Cheung2004` with 20 terms).
        Not exposure invariant.
    ``"root-polynomial"`` (degree 1 to 4)
        Finlayson 2015 root-polynomial terms, no constant: 3, 6, 13 or 22 terms. Every term
        is of degree one in RGB, so ``apply(k * rgb) == k * apply(rgb)``.
    ``"cube-root-lab"`` (degree 1, 2 or 3)
        Hardeberg's best variant: the Cheung terms (with constant, 4, 10 or 20 terms) of
        cube-root RGB, predicting CIELab rather than XYZ.
    """

    kind: str
    degree: int

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"ModelForm kind {self.kind!r} is unknown; use one of {KINDS}")
        if isinstance(self.degree, bool) or not isinstance(self.degree, (int, np.integer)):
            raise ValueError(f"ModelForm degree must be an int, got {self.degree!r}")
        allowed = sorted(d for k, d in _TERMS if k == self.kind)
        if self.degree not in allowed:
            raise ValueError(
                f"ModelForm {self.kind!r} supports degree {allowed}, got {self.degree}"
            )

    @property
    def name(self) -> str:
        """E.g. ``"root-polynomial-2"``; the linear form is just ``"linear"``."""
        return "linear" if self.kind == "linear" else f"{self.kind}-{self.degree}"

    @property
    def terms(self) -> int:
        """Number of columns of the design matrix (unknowns per output channel)."""
        return _TERMS[(self.kind, int(self.degree))]

    @property
    def targets_lab(self) -> bool:
        """True when the model predicts CIELab (then converted to XYZ) rather than XYZ."""
        return self.kind == "cube-root-lab"


# The candidates for selection: the 3x3 matrix, the quadratic and cubic polynomials (known to
# overfit a 24-patch chart, kept so leave-one-out can reject them), root-polynomials of degree
# 2 and 3, and Hardeberg's cube-root RGB -> Lab of degree 1 to 3.
DEFAULT_FORMS: tuple[ModelForm, ...] = (
    ModelForm("linear", 1),
    ModelForm("polynomial", 2),
    ModelForm("polynomial", 3),
    ModelForm("root-polynomial", 2),
    ModelForm("root-polynomial", 3),
    ModelForm("cube-root-lab", 1),
    ModelForm("cube-root-lab", 2),
    ModelForm("cube-root-lab", 3),
)

_CHEUNG_TERMS_OF_DEGREE = {1: 4, 2: 10, 3: 20}


def expand(rgb: np.ndarray, form: ModelForm) -> np.ndarray:
    """Design matrix of ``form`` for ``rgb``.

    rgb: (n, 3) float64, linear camera RGB, dark removed. Returns (n, form.terms) float64.
    Negative values (noise in dark pixels) go through sign-preserving powers.
    """
    rgb = np.asarray(rgb, dtype=np.float64)
    if rgb.ndim != 2 or rgb.shape[1] != 3:
        raise ValueError(f"rgb must have shape (n, 3), got {rgb.shape}")
    if form.kind == "linear":
        return rgb.copy()
    if not len(rgb):  # colour-science's expansions cannot reshape zero rows
        return np.empty((0, form.terms))
    if form.kind == "root-polynomial":
        return np.asarray(
            polynomial_expansion_Finlayson2015(rgb, form.degree), dtype=np.float64
        ).reshape(len(rgb), -1)
    base = spow(rgb, 1.0 / 3.0) if form.targets_lab else rgb
    terms = _CHEUNG_TERMS_OF_DEGREE[form.degree]
    return np.asarray(matrix_augmented_Cheung2004(base, terms), dtype=np.float64).reshape(
        len(rgb), -1
    )
