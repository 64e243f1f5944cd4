"""Alignment's inputs and its truth scoring: a measurement read from the archive into the
room frame as believed, and registration errors that leave the platform's common error out."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.archive.store import ArchiveError, write_measurement
from cell.nightly.inputs import measurement_cloud
from cell.sim.scoring.alignment import (
    overlap_errors_by_direction_mm,
    overlap_registration_errors_mm,
)
from headdriver.scan import Scan

WHEN = datetime(2026, 12, 18, 14, 5, 9, tzinfo=UTC)


def _T(rotvec_deg, shift_mm) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(rotvec_deg)).as_matrix()
    T[:3, 3] = shift_mm
    return T


def _scan(n: int = 400) -> Scan:
    rng = np.random.default_rng(5)
    points = np.column_stack([rng.uniform(-100, 100, (n, 2)), rng.uniform(480, 520, n)]).astype(
        np.float32
    )
    normals = np.tile(np.float32([0, 0, -1]), (n, 1))
    normals[:10] = np.nan  # no normal: left out
    pixel = np.column_stack([np.arange(n) % 20, np.arange(n) // 20]).astype(np.uint16)
    return Scan(
        points,
        normals,
        np.ones(n, np.float32),
        np.full(n, 0.01, np.float32),
        np.zeros(n, np.uint8),
        pixel,
        lab=np.tile(np.float32([50, 20, 10]), (n, 1)),
    )


def test_a_measurement_is_read_into_the_believed_room_frame(tmp_path) -> None:
    T = _T([0, 0, 30], [1500.0, 2700.0, 900.0])
    scan = _scan()
    folder = write_measurement(
        tmp_path, WHEN, "P1", 700.0, "auto", {"pose": {"T_room_head": T.tolist()}}, scan
    )
    cloud, T_read = measurement_cloud(folder)
    assert np.array_equal(T_read, T) and len(cloud.points) == len(scan) - 10
    assert np.allclose(cloud.points, scan.points[10:].astype(float) @ T[:3, :3].T + T[:3, 3])
    assert np.allclose(cloud.normals, -T[:3, 2]) and cloud.feature is not None
    failed = write_measurement(
        tmp_path, WHEN.replace(second=30), "P1", 700.0, "auto", {"failure": "out of reach"}, None
    )
    with pytest.raises(ArchiveError, match="failed measurement"):
        measurement_cloud(failed)


def test_registration_errors_leave_the_common_errors_out() -> None:
    points = np.random.default_rng(1).uniform([-100, -100, 480], [100, 100, 520], (500, 3))
    T_true = [_T([0, 0, 0], [0, 0, 0]), _T([0, 5, 0], [100, 0, 0]), _T([0, 0, 0], [2000, 0, 0])]
    platform, arm = _T([0, 0, 0.2], [30.0, -10.0, 5.0]), _T([0.01, 0, 0], [0.4, 0.2, 0])
    T_believed = [platform @ T_true[0], platform @ arm @ T_true[1], platform @ T_true[2]]
    identity = [np.eye(4)] * 3
    errors = overlap_registration_errors_mm([points] * 3, T_believed, T_true, identity)
    assert (
        len(errors) == 1 and 0.3 < errors[0] < 1.0
    )  # the pair that overlaps; the arm's error shows, the platform's does not
    perfect = [np.eye(4), platform @ np.linalg.inv(platform @ arm), np.eye(4)]
    assert overlap_registration_errors_mm([points] * 3, T_believed, T_true, perfect)[0] < 1e-9
    common = _T([0.1, 0.2, 0], [3.0, 1.0, 0.0])  # a correction shared by all changes nothing
    shared = overlap_registration_errors_mm(
        [points] * 3, T_believed, T_true, [common @ T for T in perfect]
    )
    assert shared[0] < 1e-9


def test_registration_errors_split_off_and_along_the_surface() -> None:
    """A wall facing the head (normals along the head's z): a pair put 0.3 mm apart along the
    wall and 0.04 mm off it is scored 0.3 along and 0.04 off."""
    points = np.column_stack(
        [np.random.default_rng(2).uniform(-100, 100, (500, 2)), np.full(500, 500.0)]
    )
    normals = np.tile([0.0, 0.0, -1.0], (500, 1))
    T_true = [np.eye(4), np.eye(4)]
    slid = _T([0, 0, 0], [0.3, 0.0, 0.04])
    off, along = overlap_errors_by_direction_mm(
        [points] * 2, [normals] * 2, [np.eye(4), slid], T_true, [np.eye(4)] * 2
    )
    assert off[0] == pytest.approx(0.04) and along[0] == pytest.approx(0.3)
    assert np.hypot(off[0], along[0]) == pytest.approx(
        overlap_registration_errors_mm([points] * 2, [np.eye(4), slid], T_true, [np.eye(4)] * 2)[0]
    )
