"""Joint refinement of a head calibration: both cameras, the projector and every board pose
together, minimising the reprojection error of all corner observations (scipy's sparse
trust-region least squares). Frames: head (= projector); board poses are ``T_head_board``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import cv2
import numpy as np
from scipy.optimize import least_squares
from scipy.sparse import lil_matrix
from scipy.spatial.transform import Rotation

from headdriver.camera_model import CameraModel, Distortion

INTRINSICS = 9  # fx, fy, cx, cy, k1, k2, p1, p2, k3
UNDISTORT = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 30, 1e-12)
POSE = 6  # rotation vector, translation (mm)


@dataclass(frozen=True)
class Observations:
    """Corner observations: ``device`` (m,) 0/1 cameras, 2 projector; ``view`` (m,) index;
    ``board_points`` (m, 3) board frame mm; ``pixels`` (m, 2)."""

    device: np.ndarray
    view: np.ndarray
    board_points: np.ndarray
    pixels: np.ndarray


@dataclass(frozen=True)
class DenseObservations:
    """Decoded board pixels: ``camera`` (m,) 0/1, ``view`` (m,), camera ``pixels`` (m, 2) and
    the decoded ``projector`` coordinates (m, 2) px."""

    camera: np.ndarray
    view: np.ndarray
    pixels: np.ndarray
    projector: np.ndarray


def _pack_model(model: CameraModel) -> np.ndarray:
    return np.array([model.fx, model.fy, model.cx, model.cy, *model.distortion], dtype=np.float64)


def _unpack_model(values: np.ndarray, like: CameraModel) -> CameraModel:
    fx, fy, cx, cy = map(float, values[:4])
    return CameraModel(
        like.width, like.height, fx, fy, cx, cy, cast(Distortion, tuple(map(float, values[4:9])))
    )


def _pack_pose(T: np.ndarray) -> np.ndarray:
    return np.concatenate([Rotation.from_matrix(T[:3, :3]).as_rotvec(), T[:3, 3]])


def _unpack_pose(values: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(values[:3]).as_matrix()
    T[:3, 3] = values[3:6]
    return T


def _matrix(intrinsics: np.ndarray) -> np.ndarray:
    return np.array(
        [[intrinsics[0], 0, intrinsics[2]], [0, intrinsics[1], intrinsics[3]], [0, 0, 1.0]]
    )


def _project(
    intrinsics: np.ndarray, rvec: np.ndarray, tvec: np.ndarray, points: np.ndarray
) -> np.ndarray:
    image, _ = cv2.projectPoints(points, rvec, tvec, _matrix(intrinsics), intrinsics[4:9])
    return image.reshape(-1, 2)


class HeadBundle:
    """The parameter vector: 3 x intrinsics, 2 x camera pose in head, views x board pose."""

    def __init__(
        self,
        devices: tuple[CameraModel, CameraModel, CameraModel],
        T_head_cams: tuple[np.ndarray, np.ndarray],
        T_head_boards: list[np.ndarray],
        observations: Observations,
        dense: DenseObservations | None = None,
    ) -> None:
        self.devices, self.observations, self.views = devices, observations, len(T_head_boards)
        self.dense = (
            dense
            if dense is not None
            else DenseObservations(
                np.zeros(0, int), np.zeros(0, int), np.zeros((0, 2)), np.zeros((0, 2))
            )
        )
        self.x0 = np.concatenate(
            [
                *[_pack_model(d) for d in devices],
                *[_pack_pose(np.linalg.inv(T)) for T in T_head_cams],
                *[_pack_pose(T) for T in T_head_boards],
            ]
        )

    def _split(self, x: np.ndarray) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
        intrinsics = [x[i * INTRINSICS : (i + 1) * INTRINSICS] for i in range(3)]
        base = 3 * INTRINSICS
        cams = [x[base + i * POSE : base + (i + 1) * POSE] for i in range(2)]
        boards = x[base + 2 * POSE :].reshape(self.views, POSE)
        return intrinsics, cams, boards

    def residuals(self, x: np.ndarray) -> np.ndarray:
        """Corner reprojection misfits, then dense projector-coordinate misfits, px."""
        return np.concatenate([self._corner_residuals(x), self._dense_residuals(x)])

    def _dense_residuals(self, x: np.ndarray) -> np.ndarray:
        """Projector-coordinate misfit of decoded board pixels: camera ray, board plane,
        projector."""
        intrinsics, cams, boards = self._split(x)
        dense = self.dense
        out = np.zeros((len(dense.camera), 2))
        for v in range(self.views):
            T_head_board = _unpack_pose(boards[v])
            normal, point = T_head_board[:3, 2], T_head_board[:3, 3]
            for c in range(2):
                rows = np.flatnonzero((dense.view == v) & (dense.camera == c))
                if rows.size == 0:
                    continue
                K, dist = _matrix(intrinsics[c]), intrinsics[c][4:9]
                xy = cv2.undistortPointsIter(  # type: ignore[call-overload]  # cv2 stubs lack None for R, P
                    dense.pixels[rows].reshape(-1, 1, 2), K, dist, None, None, UNDISTORT
                ).reshape(-1, 2)
                T_head_cam = np.linalg.inv(_unpack_pose(cams[c]))
                rays = np.concatenate([xy, np.ones((len(xy), 1))], axis=1) @ T_head_cam[:3, :3].T
                origin = T_head_cam[:3, 3]
                t = ((point - origin) @ normal) / (rays @ normal)
                hits = origin + t[:, None] * rays
                out[rows] = (
                    _project(intrinsics[2], np.zeros(3), np.zeros(3), hits) - dense.projector[rows]
                )
        return out.ravel()

    def _corner_residuals(self, x: np.ndarray) -> np.ndarray:
        intrinsics, cams, boards = self._split(x)
        obs = self.observations
        out = np.empty((len(obs.device), 2))
        for v in range(self.views):
            T_head_board = _unpack_pose(boards[v])
            for device in range(3):
                rows = np.flatnonzero((obs.view == v) & (obs.device == device))
                if rows.size == 0:
                    continue
                T = T_head_board if device == 2 else _unpack_pose(cams[device]) @ T_head_board
                rvec, tvec = cv2.Rodrigues(T[:3, :3])[0], T[:3, 3].copy()
                out[rows] = (
                    _project(intrinsics[device], rvec, tvec, obs.board_points[rows])
                    - obs.pixels[rows]
                )
        return out.ravel()

    def sparsity(self) -> lil_matrix:
        """The Jacobian's pattern: which parameters each residual depends on."""
        obs, dense = self.observations, self.dense
        corners = len(obs.device)
        pattern = lil_matrix((2 * (corners + len(dense.camera)), len(self.x0)), dtype=np.int8)
        base = 3 * INTRINSICS
        for row, (device, view) in enumerate(zip(obs.device, obs.view, strict=True)):
            for k in (2 * row, 2 * row + 1):
                pattern[k, device * INTRINSICS : (device + 1) * INTRINSICS] = 1
                if device < 2:
                    pattern[k, base + device * POSE : base + (device + 1) * POSE] = 1
                start = base + 2 * POSE + view * POSE
                pattern[k, start : start + POSE] = 1
        for row, (camera, view) in enumerate(zip(dense.camera, dense.view, strict=True)):
            for k in (2 * (corners + row), 2 * (corners + row) + 1):
                pattern[k, camera * INTRINSICS : (camera + 1) * INTRINSICS] = 1
                pattern[k, 2 * INTRINSICS : 3 * INTRINSICS] = 1
                pattern[k, base + camera * POSE : base + (camera + 1) * POSE] = 1
                start = base + 2 * POSE + view * POSE
                pattern[k, start : start + POSE] = 1
        return pattern

    def solve(
        self,
    ) -> tuple[tuple[CameraModel, CameraModel, CameraModel], tuple[np.ndarray, np.ndarray], float]:
        """Refined (cam0, cam1, projector), (T_head_cam0, T_head_cam1), RMS px."""
        result = least_squares(
            self.residuals,
            self.x0,
            jac_sparsity=self.sparsity(),
            method="trf",
            x_scale="jac",
            loss="soft_l1",
            f_scale=0.5,
            max_nfev=60,
        )
        intrinsics, cams, _ = self._split(result.x)
        models = cast(
            "tuple[CameraModel, CameraModel, CameraModel]",
            tuple(
                _unpack_model(values, like)
                for values, like in zip(intrinsics, self.devices, strict=True)
            ),
        )
        T_head_cams = cast(
            "tuple[np.ndarray, np.ndarray]", tuple(np.linalg.inv(_unpack_pose(c)) for c in cams)
        )
        rms = float(np.sqrt(np.mean(self._corner_residuals(result.x) ** 2)))
        return models, T_head_cams, rms
