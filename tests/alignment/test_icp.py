"""The ICP stages on synthetic relief with a known misalignment: two overlapping patches of
carved-like relief (Gaussian bosses, 0.01 mm noise), the source moved 1.2 mm and 0.5 deg off;
the correction must put the source back within 0.01 mm RMS over the overlap."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from alignment import tolerances as tol
from alignment.cloud import Cloud
from alignment.icp import align, is_flat

from relief import misalignment
from relief import relief as _relief
from relief import rms_error_mm as _rms_error_mm


def _moved(cloud: Cloud, T: np.ndarray) -> Cloud:
    return Cloud(cloud.points @ T[:3, :3].T + T[:3, 3], cloud.normals @ T[:3, :3].T, cloud.feature)


def _misalignment() -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(
        np.radians(0.5) * np.array([0.3, -0.5, 0.81]) / np.linalg.norm([0.3, -0.5, 0.81])
    ).as_matrix()
    T[:3, 3] = [0.8, -0.7, 0.5]  # 1.2 mm
    return T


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
    assert (
        result.stages[0].name == "main" and result.stages[-1].rmse_mm < 0.03
    )  # 1.2 mm off: the main stage reaches it
    assert 0.3 < result.fitness <= 1.0


def test_a_measurement_far_off_starts_with_the_initial_stage(patches) -> None:
    source, target = patches
    T_off = _misalignment()
    T_off[:3, 3] *= 5.0  # 6 mm off: beyond the main stage's 1.5 mm radius
    result = align(_moved(source, T_off), target)
    overlap = source.points[source.points[:, 0] >= 90.0]
    assert result.stages[0].name == "initial" and not result.flagged
    assert _rms_error_mm(result.T_target_source, T_off, overlap) <= 0.01


def _with_a_second_sheet(target: Cloud, height_mm: float) -> Cloud:
    """``target`` that also sees, over half the points of one corner of the overlap, a surface
    ``height_mm`` above its own (what a moulding's edge or an undercut gives one view only)."""
    corner = np.flatnonzero((target.points[:, 0] < 120.0) & (target.points[:, 1] < 60.0))
    sheet = corner[np.random.default_rng(5).random(len(corner)) < 0.5]
    return Cloud(
        np.concatenate([target.points, target.points[sheet] + height_mm * target.normals[sheet]]),
        np.concatenate([target.normals, target.normals[sheet]]),
        spacing_mm=target.spacing_mm,
    )


def test_matches_the_source_cannot_see_do_not_pull_it_off(patches, monkeypatch) -> None:
    source, target = patches
    target = _with_a_second_sheet(target, 0.3)
    T_off = misalignment(4, shift_mm=0.4, angle_deg=0.1)  # the arm's tenths of a millimetre
    overlap = source.points[source.points[:, 0] >= 90.0]
    result = align(_moved(source, T_off), target)
    assert _rms_error_mm(result.T_target_source, T_off, overlap) <= 0.01 and not result.flagged
    monkeypatch.setattr(tol, "DETAILED_ROBUST_MM", None)  # every match counted in full
    unweighed = align(_moved(source, T_off), target)
    assert _rms_error_mm(unweighed.T_target_source, T_off, overlap) > 0.1


def test_no_overlap_is_flagged_not_trusted(patches) -> None:
    source, _ = patches
    far = _relief(600.0, 650.0, seed=5)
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
