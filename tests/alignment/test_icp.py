"""The ICP stages on synthetic relief with a known misalignment: two overlapping patches of
carved-like relief (Gaussian bosses, 0.01 mm noise), the source moved 1.2 mm and 0.5 deg off;
the correction must put the source back within 0.01 mm RMS over the overlap."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from alignment.icp import Cloud, align, is_flat

BOSSES = np.random.default_rng(3).uniform([0, 0, 1.0, 4.0], [240, 120, 4.0, 12.0], (40, 4))
"""(x, y, height, width) mm of the relief's bosses."""


def _relief(x0: float, x1: float, *, step_mm: float = 0.3, noise_mm: float = 0.01, seed: int = 0, flat: bool = False) -> Cloud:
    """Points of z = f(x, y) over [x0, x1] x [0, 120] mm with analytic normals."""
    x, y = np.meshgrid(np.arange(x0, x1, step_mm), np.arange(0.0, 120.0, step_mm))
    x, y = x.ravel(), y.ravel()
    z, dzdx, dzdy = np.zeros_like(x), np.zeros_like(x), np.zeros_like(x)
    for bx, by, height, width in ([] if flat else BOSSES):
        g = height * np.exp(-((x - bx) ** 2 + (y - by) ** 2) / (2 * width**2))
        z, dzdx, dzdy = z + g, dzdx - g * (x - bx) / width**2, dzdy - g * (y - by) / width**2
    normals = np.column_stack([-dzdx, -dzdy, np.ones_like(x)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    z = z + np.random.default_rng(seed).normal(0.0, noise_mm, len(z))
    return Cloud(np.column_stack([x, y, z]), normals)


def _moved(cloud: Cloud, T: np.ndarray) -> Cloud:
    return Cloud(cloud.points @ T[:3, :3].T + T[:3, 3], cloud.normals @ T[:3, :3].T, cloud.feature)


def _misalignment() -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(0.5) * np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])).as_matrix()
    T[:3, 3] = [0.8, -0.7, 0.5]  # 1.2 mm
    return T


def _rms_error_mm(T_estimate: np.ndarray, T_true: np.ndarray, points: np.ndarray) -> float:
    moved = points @ (T_estimate @ T_true)[:3, :3].T + (T_estimate @ T_true)[:3, 3]
    return float(np.sqrt(np.mean(np.sum((moved - points) ** 2, axis=1))))


@pytest.fixture(scope="module")
def patches() -> tuple[Cloud, Cloud]:
    return _relief(0.0, 150.0, seed=1), _relief(90.0, 240.0, seed=2)  # 60 mm of 150 overlap


def test_relief_registers_to_a_hundredth_of_a_millimetre(patches) -> None:
    source, target = patches
    T_off = _misalignment()
    result = align(_moved(source, T_off), target)
    overlap = source.points[source.points[:, 0] >= 90.0]
    before = _rms_error_mm(np.eye(4), T_off, overlap)
    after = _rms_error_mm(result.T_target_source, T_off, overlap)
    assert before > 1.0 and after <= 0.01, (before, after)
    assert result.converged and not result.flagged and result.stage == "detailed"
    assert [s.name for s in result.stages][0] == "initial" and result.stages[-1].rmse_mm < 0.03
    assert 0.3 < result.fitness <= 1.0


def test_no_overlap_is_flagged_not_trusted(patches) -> None:
    source, _ = patches
    far = _relief(400.0, 450.0, seed=5)
    result = align(source, far)
    assert result.flagged and "overlap" in result.flagged


def test_flat_surfaces_are_told_from_relief(patches) -> None:
    assert not is_flat(patches[0])
    assert is_flat(_relief(0.0, 150.0, flat=True))


def test_inputs_are_not_modified(patches) -> None:
    source, target = patches
    points = source.points.copy()
    align(source, target)
    assert np.array_equal(source.points, points) and not source.points.flags.writeable
