"""ur-rtde pose vectors (m, rotation vector) <-> T_base_flange (mm)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.devices.ur_pose import T_from_ur_pose, ur_pose_from_T


def test_known_rotation_vectors_and_units() -> None:
    T = T_from_ur_pose([0.6, -0.2, 0.4, 0.0, 0.0, np.pi / 2])
    np.testing.assert_allclose(T[:3, 3], [600.0, -200.0, 400.0])
    np.testing.assert_allclose(T[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-12)
    np.testing.assert_allclose(T[3], [0, 0, 0, 1])
    # UR's usual "tool pointing down": rotation of pi about y
    down = T_from_ur_pose([0.5, 0.0, 0.3, 0.0, np.pi, 0.0])
    np.testing.assert_allclose(down[:3, :3], np.diag([-1.0, 1.0, -1.0]), atol=1e-12)
    # a flange pose back to ur-rtde: 90 deg about x
    T_x = np.eye(4)
    T_x[:3, :3] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    T_x[:3, 3] = (100.0, 200.0, 300.0)
    np.testing.assert_allclose(ur_pose_from_T(T_x), [0.1, 0.2, 0.3, np.pi / 2, 0, 0], atol=1e-12)


def test_round_trip_random_poses() -> None:
    rng = np.random.default_rng(5)
    rotations = Rotation.random(100, random_state=rng)
    for rotation, position in zip(rotations, rng.uniform(-1200, 1200, size=(100, 3)), strict=True):
        T = np.eye(4)
        T[:3, :3] = rotation.as_matrix()
        T[:3, 3] = position
        ur = ur_pose_from_T(T)
        assert len(ur) == 6 and all(isinstance(v, float) for v in ur)
        assert np.linalg.norm(ur[3:]) <= np.pi + 1e-12
        np.testing.assert_allclose(T_from_ur_pose(ur), T, atol=1e-9)


def test_input_is_not_modified() -> None:
    T = np.eye(4)
    T[:3, 3] = (600.0, 0.0, 400.0)
    before = T.copy()
    ur_pose_from_T(T)
    np.testing.assert_array_equal(T, before)


def test_millimetres_in_a_ur_pose_are_rejected() -> None:
    with pytest.raises(ValueError, match="millimetres"):
        T_from_ur_pose([600.0, -200.0, 400.0, 0.0, 0.0, 0.0])


def test_metres_in_a_transform_are_rejected() -> None:
    T = np.eye(4)
    T[:3, 3] = (0.6, -0.2, 0.4)
    with pytest.raises(ValueError, match="metres"):
        ur_pose_from_T(T)


def test_malformed_inputs_are_rejected() -> None:
    with pytest.raises(ValueError, match="6 finite"):
        T_from_ur_pose([0.1, 0.2, 0.3])
    not_rigid = np.eye(4)
    not_rigid[0, 0] = 2.0
    with pytest.raises(ValueError, match="rotation"):
        ur_pose_from_T(not_rigid)
