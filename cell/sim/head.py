"""The virtual head as built: the nominal design perturbed the way a manufactured head is.

Calibration must find these values from images; only the simulator and its scoring read them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy.spatial.transform import Rotation

from headdriver.camera_model import CameraModel
from headdriver.head_design import HeadDesign


@dataclass(frozen=True)
class ProjectorOptics:
    """The projector's non-idealities: gamma, black level and depth-dependent defocus.

    Blur is a Gaussian of ``sigma = base_sigma_px + coc_px_per_inv_mm * |1/z - 1/focus|`` in
    projector pixels (thin lens: the circle of confusion grows with the defocus in dioptres).
    """

    gamma: float = 2.2
    black_fraction: float = 0.001
    focus_mm: float = 500.0
    base_sigma_px: float = 0.4
    coc_px_per_inv_mm: float = 3600.0

    def blur_sigma_px(self, depth_mm: np.ndarray) -> np.ndarray:
        return self.base_sigma_px + self.coc_px_per_inv_mm * np.abs(
            1.0 / depth_mm - 1.0 / self.focus_mm
        )


@dataclass(frozen=True)
class VirtualHead:
    """Full-resolution optics and mounting of one virtual head, mm."""

    cameras: tuple[CameraModel, CameraModel]
    T_head_cams: tuple[np.ndarray, np.ndarray]
    projector: CameraModel
    projector_optics: ProjectorOptics
    T_flange_head: np.ndarray
    head_lights_mm: tuple[tuple[float, float, float], ...]
    serials: tuple[str, str]


def _perturbed_pose(
    T: np.ndarray, rng: np.random.Generator, shift_mm: float, angle_deg: float
) -> np.ndarray:
    delta = np.eye(4)
    delta[:3, :3] = Rotation.from_rotvec(np.radians(angle_deg) * rng.standard_normal(3)).as_matrix()
    delta[:3, 3] = shift_mm * rng.standard_normal(3)
    return T @ delta


def _perturbed_intrinsics(
    model: CameraModel,
    rng: np.random.Generator,
    centre_px: float,
    distortion: tuple[float, float, float, float, float],
) -> CameraModel:
    f = model.fx * (1 + 0.004 * rng.standard_normal())
    aspect = 1 + 0.0005 * rng.standard_normal()
    cx, cy = (
        model.cx + centre_px * rng.standard_normal(),
        model.cy + centre_px * rng.standard_normal(),
    )
    spread = np.array([0.01, 0.02, 0.0002, 0.0002, 0.01])
    dist = cast(
        tuple[float, float, float, float, float],
        tuple(float(d) for d in np.asarray(distortion) + spread * rng.standard_normal(5)),
    )
    return CameraModel(model.width, model.height, f, f * aspect, cx, cy, dist)


def build_virtual_head(design: HeadDesign, seed: int) -> VirtualHead:
    """A head built to ``design`` with manufacturing scatter drawn from ``seed``.

    Perturbations (1 sigma): focal length 0.4 %, principal point 15 px (cameras) / 8 px
    (projector), lens distortion around typical values for a 22 mm lens on a 12.5 mm sensor,
    camera mounting 0.5 mm and 0.15 deg, head-on-flange mounting 2 mm and 0.4 deg.
    """
    rng = np.random.default_rng(np.random.SeedSequence([seed, 0x4EAD]))
    cameras = cast(
        tuple[CameraModel, CameraModel],
        tuple(
            _perturbed_intrinsics(design.camera_model(), rng, 15.0, (-0.08, 0.12, 0, 0, -0.05))
            for _ in range(2)
        ),
    )
    T_head_cams = cast(
        tuple[np.ndarray, np.ndarray],
        tuple(_perturbed_pose(design.T_head_cam(i), rng, 0.5, 0.15) for i in range(2)),
    )
    projector = _perturbed_intrinsics(design.projector_model(), rng, 8.0, (0.03, -0.02, 0, 0, 0))
    return VirtualHead(
        cameras=cameras,
        T_head_cams=T_head_cams,
        projector=projector,
        projector_optics=ProjectorOptics(),
        T_flange_head=_perturbed_pose(design.T_flange_head(), rng, 2.0, 0.4),
        head_lights_mm=design.head_lights_mm,
        serials=(f"VCAM-{seed:04d}-0", f"VCAM-{seed:04d}-1"),
    )
