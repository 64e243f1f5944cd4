"""Pinhole camera with Brown-Conrady distortion, in OpenCV's convention.

Used for the cameras and, as an inverse camera, for the projector. Pixel (0, 0) is the centre
of the top-left pixel; the camera frame has x right, y down, z forward (mm).
Distortion coefficients are OpenCV's ``(k1, k2, p1, p2, k3)``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import cast

import cv2
import numpy as np
from scipy.interpolate import RectBivariateSpline

Distortion = tuple[float, float, float, float, float]
"""OpenCV's Brown-Conrady coefficients ``(k1, k2, p1, p2, k3)``."""


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of one camera or projector at resolution ``(width, height)``."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float
    distortion: Distortion = (0.0, 0.0, 0.0, 0.0, 0.0)
    _rays: dict = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def matrix(self) -> np.ndarray:
        """The 3x3 intrinsic matrix K, float64."""
        return np.array([[self.fx, 0, self.cx], [0, self.fy, self.cy], [0, 0, 1]], dtype=np.float64)

    def scaled(self, scale: float) -> CameraModel:
        """The same optics sampled by a sensor with ``scale`` times as many pixels per side."""
        return self.resampled(round(self.width * scale), round(self.height * scale))

    def resampled(self, width: int, height: int) -> CameraModel:
        """The same optics and sensor area read out as ``width`` x ``height`` pixels."""
        sx, sy = width / self.width, height / self.height
        return CameraModel(
            width,
            height,
            self.fx * sx,
            self.fy * sy,
            (self.cx + 0.5) * sx - 0.5,
            (self.cy + 0.5) * sy - 0.5,
            self.distortion,
        )

    def distort_normalised(self, xy: np.ndarray) -> np.ndarray:
        """Apply the distortion to ideal normalised coordinates (n, 2) -> (n, 2)."""
        k1, k2, p1, p2, k3 = self.distortion
        x, y = xy[:, 0], xy[:, 1]
        r2 = x * x + y * y
        radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
        xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
        yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
        return np.stack([xd, yd], axis=1)

    def project(self, points_cam: np.ndarray) -> np.ndarray:
        """Pixels (n, 2) float64 of points (n, 3) in the camera frame (z > 0 assumed)."""
        points = np.asarray(points_cam, dtype=np.float64)
        xy = points[:, :2] / points[:, 2:3]
        xyd = self.distort_normalised(xy)
        return np.stack([self.fx * xyd[:, 0] + self.cx, self.fy * xyd[:, 1] + self.cy], axis=1)

    def undistort_normalised(self, pixels: np.ndarray) -> np.ndarray:
        """Ideal normalised coordinates (n, 2) float64 of pixels (n, 2), solved iteratively to
        far below the phase noise."""
        pix = np.ascontiguousarray(np.asarray(pixels, dtype=np.float64).reshape(-1, 1, 2))
        criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 50, 1e-12)
        out = cv2.undistortPointsIter(  # type: ignore[call-overload]  # cv2 stubs lack None for R, P
            pix, self.matrix, np.asarray(self.distortion), None, None, criteria
        )
        return out.reshape(-1, 2)

    def rays(self, pixels: np.ndarray) -> np.ndarray:
        """Unit ray directions (n, 3) float64, camera frame, through pixels (n, 2)."""
        xy = self.undistort_normalised(pixels)
        directions = np.concatenate([xy, np.ones((len(xy), 1))], axis=1)
        return directions / np.linalg.norm(directions, axis=1, keepdims=True)

    def pixel_grid_rays(self) -> np.ndarray:
        """Rays (h*w, 3) float32 through every pixel centre, row-major; cached, read-only.

        The undistortion is solved exactly on every 8th pixel and interpolated with cubic
        splines in between (the distortion is smooth, so the interpolation error is negligible
        against the phase noise).
        """
        if "grid" not in self._rays:
            step = 8
            u = np.unique(np.append(np.arange(0, self.width, step), self.width - 1)).astype(
                np.float64
            )
            v = np.unique(np.append(np.arange(0, self.height, step), self.height - 1)).astype(
                np.float64
            )
            uu, vv = np.meshgrid(u, v)
            xy = self.undistort_normalised(np.stack([uu.ravel(), vv.ravel()], axis=1))
            all_u, all_v = (
                np.arange(self.width, dtype=np.float64),
                np.arange(self.height, dtype=np.float64),
            )
            parts = [
                RectBivariateSpline(v, u, xy[:, k].reshape(uu.shape))(all_v, all_u) for k in (0, 1)
            ]
            rays = np.stack(
                [parts[0].ravel(), parts[1].ravel(), np.ones(self.width * self.height)], axis=1
            )
            rays /= np.linalg.norm(rays, axis=1, keepdims=True)
            rays = rays.astype(np.float32)
            rays.flags.writeable = False
            self._rays["grid"] = rays
        return self._rays["grid"]

    def to_dict(self) -> dict:
        """The model as a JSON-ready dict (:meth:`from_dict` reads it back)."""
        return {
            "width": self.width,
            "height": self.height,
            "fx": self.fx,
            "fy": self.fy,
            "cx": self.cx,
            "cy": self.cy,
            "distortion": list(self.distortion),
        }

    @classmethod
    def from_dict(cls, data: dict) -> CameraModel:
        return cls(
            int(data["width"]),
            int(data["height"]),
            float(data["fx"]),
            float(data["fy"]),
            float(data["cx"]),
            float(data["cy"]),
            cast(Distortion, tuple(float(k) for k in data["distortion"])),
        )
