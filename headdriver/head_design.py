"""The nominal head: design values of the measurement head, in one place.

What the head was built to, not what a particular head is: calibration measures the real
values; processing code may use these only as starting guesses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from headdriver.camera_model import CameraModel


@dataclass(frozen=True)
class HeadDesign:
    """Design values (docs/design.md, "Nominal head"); a virtual head differs from them as a
    manufactured one would.

    Frames: ``head`` has its origin at the projector's optical centre, z along the projector's
    optical axis towards the wall, x towards camera 1, y down (OpenCV-like). ``cam0`` sits at
    -x, ``cam1`` at +x, both turned in to meet the projector axis at the working distance.
    """

    camera_width_px: int = 3376
    camera_height_px: int = 2704
    camera_pixel_pitch_um: float = 3.69
    camera_focal_mm: float = 22.0  # 0.090 mm per pixel on the wall at 539 mm (along the ray)
    camera_bit_depth: int = 12
    camera_bayer_pattern: str = "RGGB"
    projector_width_px: int = 1280
    projector_height_px: int = 800
    projector_focal_px: float = 2174.0  # 0.23 mm per projector pixel at 500 mm
    working_distance_mm: float = 500.0
    triangulation_angle_deg: float = 22.0  # between each camera's axis and the projector's
    head_lights_mm: tuple[tuple[float, float, float], ...] = (
        (-90.0, -110.0, 0.0),
        (90.0, -110.0, 0.0),
    )
    flange_to_head_mm: tuple[float, float, float] = (
        0.0,
        -70.0,
        140.0,
    )  # head origin in flange frame

    @property
    def camera_focal_px(self) -> float:
        """The cameras' focal length in pixels."""
        return self.camera_focal_mm * 1000.0 / self.camera_pixel_pitch_um

    @property
    def camera_baseline_mm(self) -> float:
        """Distance of each camera from the projector along head x."""
        return self.working_distance_mm * math.tan(math.radians(self.triangulation_angle_deg))

    def camera_model(self) -> CameraModel:
        """Ideal intrinsics of either camera (no distortion, centred principal point)."""
        w, h, f = self.camera_width_px, self.camera_height_px, self.camera_focal_px
        return CameraModel(w, h, f, f, (w - 1) / 2, (h - 1) / 2)

    def projector_model(self) -> CameraModel:
        """Ideal intrinsics of the projector as an inverse camera."""
        w, h, f = self.projector_width_px, self.projector_height_px, self.projector_focal_px
        return CameraModel(w, h, f, f, (w - 1) / 2, (h - 1) / 2)

    def T_head_cam(self, index: int) -> np.ndarray:
        """(4, 4) camera ``index`` (0 or 1) to head frame, mm."""
        if index not in (0, 1):
            raise ValueError(f"camera index must be 0 or 1, got {index}")
        sign = -1.0 if index == 0 else 1.0
        T = np.eye(4)
        T[:3, :3] = Rotation.from_euler(
            "y", -sign * math.radians(self.triangulation_angle_deg)
        ).as_matrix()
        T[0, 3] = sign * self.camera_baseline_mm
        return T

    def T_flange_head(self) -> np.ndarray:
        """(4, 4) head to flange frame: head axes parallel to the flange's, offset by a bracket."""
        T = np.eye(4)
        T[:3, 3] = self.flange_to_head_mm
        return T


NOMINAL_HEAD = HeadDesign()
