"""Coverage from measured points on a known patch: the covered fraction and the holes, with
their places and areas, exactly where the points leave them."""

from __future__ import annotations

import numpy as np
import pytest

from planning.coverage import measured_coverage
from planning.footprint import SurfacePatch

PATCH = SurfacePatch(
    np.array([100.0, 2000.0, 300.0]),
    np.array([1.0, 0, 0]),
    np.array([0, 0, 1.0]),
    np.array([0, -1.0, 0]),
    (400.0, 200.0),
)


def _points(
    u0: float, u1: float, v0: float, v1: float, *, spacing: float = 0.5, offset: float = 0.0
) -> np.ndarray:
    u, v = np.meshgrid(np.arange(u0, u1, spacing), np.arange(v0, v1, spacing))
    return (
        PATCH.point(0.0, 0.0)
        + u.reshape(-1, 1) * PATCH.u_axis
        + v.reshape(-1, 1) * PATCH.v_axis
        + offset * PATCH.normal
    )


def test_two_measurements_with_a_gap_leave_one_hole() -> None:
    clouds = [
        _points(0, 200, 0, 200),
        _points(240, 400, 0, 200, offset=12.0),
    ]  # the second on relief 12 mm proud
    coverage = measured_coverage(PATCH, clouds, step_mm=2.0)
    assert coverage.fraction == pytest.approx(360 / 400)
    assert len(coverage.holes) == 1
    hole = coverage.holes[0]
    assert hole.area_mm2 == pytest.approx(40 * 200) and hole.centre_mm == pytest.approx(
        (220.0, 100.0)
    )
    assert hole.box_mm == pytest.approx((200.0, 240.0, 0.0, 200.0))


def test_the_window_limits_what_counts() -> None:
    coverage = measured_coverage(
        PATCH, [_points(0, 200, 0, 200)], window_mm=(0.0, 200.0, 0.0, 200.0)
    )
    assert coverage.fraction == 1.0 and coverage.holes == ()


def test_points_far_off_the_plane_and_outside_do_not_cover() -> None:
    clouds = [
        _points(0, 400, 0, 200, offset=80.0),
        _points(-300, -10, 0, 200),
        _points(100, 140, 50, 90),
    ]
    coverage = measured_coverage(PATCH, clouds, step_mm=2.0, max_offset_mm=50.0)
    assert coverage.fraction == pytest.approx(40 * 40 / (400 * 200))
    assert len(coverage.holes) == 1 and coverage.holes[0].area_mm2 == pytest.approx(
        400 * 200 - 40 * 40
    )


def test_holes_come_largest_first() -> None:
    clouds = [_points(0, 400, 0, 200)]
    full = measured_coverage(PATCH, clouds)
    assert full.fraction == 1.0
    gappy = [_points(0, 100, 0, 200), _points(110, 300, 0, 200), _points(330, 400, 0, 200)]
    holes = measured_coverage(PATCH, gappy).holes
    assert [h.area_mm2 for h in holes] == pytest.approx([30 * 200, 10 * 200])


def test_a_large_hole_is_cut_into_pieces_one_view_can_take() -> None:
    """An L of thin gaps 300 mm along u and 200 mm up v from one corner, cut at 100 x 100 mm
    from that corner: the corner tile, two more along u and one more up v; none larger
    than a tile, with the same area in all."""
    patch = SurfacePatch(
        np.zeros(3),
        np.array([1.0, 0, 0]),
        np.array([0, 1.0, 0]),
        np.array([0, 0, 1.0]),
        (400.0, 300.0),
    )
    u, v = np.meshgrid(np.arange(0.5, 400, 1.0), np.arange(0.5, 300, 1.0))
    gap = ((v >= 50) & (v < 54) & (u >= 50) & (u < 350)) | (
        (u >= 50) & (u < 54) & (v >= 50) & (v < 250)
    )
    cloud = np.column_stack([u[~gap], v[~gap], np.zeros((~gap).sum())])
    whole = measured_coverage(patch, [cloud], step_mm=2.0)
    cut = measured_coverage(patch, [cloud], step_mm=2.0, split_mm=(100.0, 100.0))
    assert len(whole.holes) == 1 and len(cut.holes) == 4
    assert sum(h.area_mm2 for h in cut.holes) == whole.holes[0].area_mm2
    assert all(
        h.box_mm[1] - h.box_mm[0] <= 100 and h.box_mm[3] - h.box_mm[2] <= 100 for h in cut.holes
    )
