"""Pigments and surface finishes of the virtual room, with their CIELab colours.

Mixing is linear in reflectance by definition in this simulator: a point whose pigment weights
are ``w`` (summing to 1) has the reflectance ``w @ R`` (no Kubelka-Munk).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import PchipInterpolator

import colour
from cell.sim.room.spectral import SPECTRAL_SHAPE, WAVELENGTHS_NM, resampled

_CMFS = colour.MSDS_CMFS["CIE 1931 2 Degree Standard Observer"].copy().align(SPECTRAL_SHAPE)
_D65 = colour.SDS_ILLUMINANTS["D65"].copy().align(SPECTRAL_SHAPE)
_D65_XY = colour.CCS_ILLUMINANTS["CIE 1931 2 Degree Standard Observer"]["D65"]

PIGMENT_TARGETS_LAB: dict[str, tuple[float, float, float]] = {
    "vermilion": (40.0, 50.0, 35.0),
    "black_lacquer": (15.0, 0.0, 0.0),
    "gold_ochre": (65.0, 10.0, 55.0),
    "azurite": (45.0, -5.0, -35.0),
    "malachite": (55.0, -35.0, 15.0),
    "lead_white": (90.0, 0.0, 0.0),
}
"""Target CIELab (D65, 2 deg) of each pigment; the nearest measured patch is used."""

GOLD_NM = np.array([380.0, 400.0, 450.0, 500.0, 550.0, 600.0, 650.0, 700.0, 750.0, 780.0])
GOLD_R = np.array([0.38, 0.38, 0.37, 0.47, 0.82, 0.92, 0.95, 0.97, 0.98, 0.98])
"""Normal-incidence reflectance of gold, R = ((n-1)^2 + k^2) / ((n+1)^2 + k^2) from the optical
constants of P. B. Johnson and R. W. Christy, "Optical Constants of the Noble Metals",
Phys. Rev. B 6, 4370 (1972); approximate values at these wavelengths (380 and 780 nm held
constant from their neighbours), interpolated with a monotone cubic (PCHIP)."""


@dataclass(frozen=True, eq=False)
class Pigment:
    """A pigment: ``reflectance`` (81,) float64 on :data:`SPECTRAL_SHAPE` (read-only)."""

    name: str
    reflectance: np.ndarray
    source: str = ""

    def __post_init__(self) -> None:
        _freeze(self, "reflectance")


@dataclass(frozen=True, eq=False)
class Finish:
    """A surface finish on top of the pigment layer.

    ``specular_reflectance`` (81,) float64: spectral Fresnel reflectance at normal incidence
    (about 0.04 flat for a dielectric lacquer or varnish, gold's reflectance for gilt, 0 for
    matte). ``roughness``: width of a Gaussian/Beckmann-like specular lobe, radians.
    ``diffuse_scale``: factor on the pigment's diffuse reflectance (1 for paints, small for
    gilt, whose colour is mostly specular).
    """

    name: str
    specular_reflectance: np.ndarray
    roughness: float
    diffuse_scale: float = 1.0
    notes: str = field(default="", compare=False)

    def __post_init__(self) -> None:
        _freeze(self, "specular_reflectance")


def _freeze(obj: object, name: str) -> None:
    """Replace ``obj.name`` by a read-only float64 (81,) copy."""
    arr = np.array(getattr(obj, name), dtype=np.float64)
    if arr.shape != (WAVELENGTHS_NM.size,):
        raise ValueError(f"{name} must have shape ({WAVELENGTHS_NM.size},), got {arr.shape}")
    arr.setflags(write=False)
    object.__setattr__(obj, name, arr)


def reflectance_to_lab(reflectance: np.ndarray) -> np.ndarray:
    """CIELab (D65, CIE 1931 2 deg) of reflectances ``(..., 81)`` float64 -> ``(..., 3)``.

    colour-science integration with D65 passed explicitly; XYZ scaled from 0-100 to 0-1.
    """
    r = np.asarray(reflectance, dtype=np.float64)
    flat = r.reshape(-1, r.shape[-1])
    xyz = colour.msds_to_XYZ(flat, _CMFS, _D65, method="Integration", shape=SPECTRAL_SHAPE) / 100.0
    lab = colour.XYZ_to_Lab(xyz, _D65_XY)
    return np.asarray(lab, dtype=np.float64).reshape(r.shape[:-1] + (3,))


def mixture_lab(weights: np.ndarray, pigments: tuple[Pigment, ...]) -> np.ndarray:
    """CIELab of linear pigment mixes: ``weights`` (n, k) -> (n, 3) float64.

    The Lab of the mixed reflectance ``weights @ R`` (mixing is linear in reflectance in this
    simulator), not a mix of Lab values.
    """
    w = np.asarray(weights, dtype=np.float64)
    return reflectance_to_lab(w @ reflectance_matrix(pigments))


def reflectance_matrix(pigments: tuple[Pigment, ...]) -> np.ndarray:
    """Stacked reflectances of ``pigments``, (k, 81) float64."""
    return np.stack([p.reflectance for p in pigments])


@functools.lru_cache(maxsize=1)
def training_patches() -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """The rawtoaces v1 training set: (labels, reflectances (190, 81), Lab (190, 3))."""
    msds = colour.characterisation.read_training_data_rawtoaces_v1()
    refl = np.stack([resampled(sd) for sd in msds.to_sds()])
    refl.setflags(write=False)
    lab = reflectance_to_lab(refl)
    lab.setflags(write=False)
    return tuple(msds.labels), refl, lab


def nearest_patch(target_lab: tuple[float, float, float]) -> tuple[str, float]:
    """Label of the training patch nearest to ``target_lab`` and its Delta E 1976."""
    labels, _, lab = training_patches()
    d = np.linalg.norm(lab - np.asarray(target_lab, dtype=np.float64), axis=1)
    i = int(np.argmin(d))
    return labels[i], float(d[i])


@functools.lru_cache(maxsize=1)
def historic_pigments() -> tuple[Pigment, ...]:
    """The six pigments, in the order of :data:`PIGMENT_TARGETS_LAB`.

    Their reflectances are real measured spectra: for each historic pigment the patch of
    colour-science's RAW to ACES v1 training set (190 measured reflectances,
    ``colour.characterisation.read_training_data_rawtoaces_v1``) nearest in CIELab (D65,
    2 deg) to its target colour. The ColorChecker and the CIE 2017 colour-fidelity samples
    are *not* used here: they are reserved for calibration and held-out tests.

    The darkest neutral patch (patch1, L about 14.4) already matches black lacquer, so no
    scaling is applied.
    """
    labels, refl, _ = training_patches()
    out = []
    for name, target in PIGMENT_TARGETS_LAB.items():
        label, de = nearest_patch(target)
        src = f"rawtoaces_v1 {label} (dE76 {de:.1f} from target {target})"
        out.append(Pigment(name, refl[labels.index(label)], src))
    return tuple(out)


def gold_reflectance() -> np.ndarray:
    """Gold's normal-incidence spectral reflectance on :data:`SPECTRAL_SHAPE`, (81,) float64."""
    return np.asarray(PchipInterpolator(GOLD_NM, GOLD_R)(WAVELENGTHS_NM), dtype=np.float64)


@functools.lru_cache(maxsize=1)
def historic_finishes() -> tuple[Finish, ...]:
    """Finishes ``(matte, lacquer, gilt)``; indices 0, 1, 2 (see :data:`FINISH_INDEX`)."""
    n = WAVELENGTHS_NM.size
    return (
        Finish(
            "matte",
            np.zeros(n),
            roughness=0.5,
            diffuse_scale=1.0,
            notes="distemper/gouache paint: no specular layer",
        ),
        Finish(
            "lacquer",
            np.full(n, 0.04),
            roughness=0.08,
            diffuse_scale=1.0,
            notes="dielectric lacquer/varnish, n about 1.5",
        ),
        Finish(
            "gilt",
            gold_reflectance(),
            roughness=0.2,
            diffuse_scale=0.15,
            notes="water gilding over bole: colour is mostly the metal's specular",
        ),
    )


PIGMENT_INDEX: dict[str, int] = {name: i for i, name in enumerate(PIGMENT_TARGETS_LAB)}
FINISH_INDEX: dict[str, int] = {"matte": 0, "lacquer": 1, "gilt": 2}
