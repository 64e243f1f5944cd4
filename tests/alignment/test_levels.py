"""A measurement thinned once for its pose-graph edges: the levels keep the measurement's
point spacing and unit normals, and an edge over thinned levels finds the same known
misalignment as one over the whole measurements."""

from __future__ import annotations

import numpy as np
import pytest

from alignment.levels import PAIR_VOXELS_MM, ThinnedCloud, thin
from alignment.pose_graph import pair_edge
from alignment.sequence import moved

from relief import misalignment, relief, rms_error_mm


def test_levels_thin_and_keep_the_spacing() -> None:
    cloud = relief(0.0, 90.0, step_mm=0.15)
    levels = thin(cloud)
    sizes = [len(levels.levels[v].points) for v in sorted(PAIR_VOXELS_MM)]
    assert (
        sorted(levels.levels) == sorted(PAIR_VOXELS_MM)
        and levels.finest is levels.levels[min(PAIR_VOXELS_MM)]
    )
    assert len(cloud.points) >= sizes[0] > sizes[1] > sizes[2]
    assert sizes[2] == pytest.approx(
        90.0 * 120.0 / max(PAIR_VOXELS_MM) ** 2, rel=0.15
    )  # about one point a voxel
    for level in levels.levels.values():
        assert level.spacing_mm == cloud.spacing_mm and np.allclose(
            np.linalg.norm(level.normals, axis=1), 1.0
        )


def test_an_edge_over_levels_finds_what_one_over_the_whole_does() -> None:
    T_off = misalignment(31, shift_mm=0.25, angle_deg=0.03)
    source, target = moved(relief(0.0, 150.0, seed=1), T_off), relief(90.0, 240.0, seed=2)
    whole = pair_edge(source, target, np.eye(4), np.eye(4), 1, 0)
    thinned = pair_edge(thin(source), thin(target), np.eye(4), np.eye(4), 1, 0)
    overlap = relief(95.0, 145.0).points
    errors = [rms_error_mm(e.T_j_i, T_off, overlap) for e in (whole, thinned)]
    print(
        f"edge over the whole measurements {errors[0]:.4f} mm, over their thinned levels "
        f"{errors[1]:.4f} mm"
    )
    assert max(errors) <= 0.01 and not thinned.result.flagged
    assert rms_error_mm(thinned.T_j_i @ np.linalg.inv(whole.T_j_i), np.eye(4), overlap) <= 0.005


def test_levels_crop_to_nothing_outside() -> None:
    levels = thin(relief(0.0, 30.0, step_mm=0.3))
    assert levels.cropped(np.array([100.0, 0.0, -10.0]), np.array([120.0, 10.0, 10.0])) is None
    assert isinstance(
        levels.cropped(np.array([0.0, 0.0, -10.0]), np.array([10.0, 10.0, 10.0])), ThinnedCloud
    )
