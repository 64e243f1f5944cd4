"""The pose graph: four overlapping relief measurements, each left by the cell off by the
arm's error (a quarter of a millimetre and three hundredths of a degree, independently), are
brought together over their overlapping pairs to within the 0.01 mm the alignment is for,
the first one held where it is. The tie to where the arm put them must not compete with
the pairs: at the arm's own accuracy (1 mm) it left them 0.012-0.059 mm off."""

from __future__ import annotations

import numpy as np

from alignment.cloud import Cloud
from alignment.pose_graph import overlapping_pairs
from alignment.sequence import moved
from alignment.station import graph_corrections, graph_pairs, in_process_edges

from relief import misalignment, relief, rms_error_mm

SPANS = ((0.0, 150.0), (90.0, 240.0), (180.0, 330.0), (270.0, 420.0))


def test_the_arms_errors_are_taken_out_over_the_pairs() -> None:
    truth = [relief(x0, x1, seed=k) for k, (x0, x1) in enumerate(SPANS)]
    arm = [np.eye(4)] + [
        misalignment(30 + k, shift_mm=0.25, angle_deg=0.03) for k in range(1, len(SPANS))
    ]
    believed = [moved(cloud, T) for cloud, T in zip(truth, arm, strict=True)]
    pairs = graph_pairs(believed)
    assert pairs == overlapping_pairs(believed, [np.eye(4)] * 4) == [(0, 1), (1, 2), (2, 3)]
    corrections = graph_corrections(
        believed, [e for e in in_process_edges(believed)(pairs, [np.eye(4)] * 4) if e is not None]
    )
    before = [rms_error_mm(np.eye(4), T, c.points) for T, c in zip(arm, truth, strict=True)]
    after = [rms_error_mm(C, T, c.points) for C, T, c in zip(corrections, arm, truth, strict=True)]
    print(
        "pose graph on synthetic relief: before", np.round(before, 4), "after", np.round(after, 4)
    )
    assert np.sqrt(np.mean(np.square(after))) < 0.01 < 0.1 * np.sqrt(np.mean(np.square(before))), (
        before,
        after,
    )
    assert np.array_equal(corrections[0], np.eye(4))


def _measured_normals(cloud: Cloud, seed: int) -> Cloud:
    """``cloud`` with normals scattered by 0.01 rad, as measured ones are (on exact normals of a
    plane, Open3D's point-to-plane system is singular and its step meaningless)."""
    normals = cloud.normals + np.random.default_rng(seed).normal(0.0, 0.01, cloud.normals.shape)
    return Cloud(
        cloud.points,
        normals / np.linalg.norm(normals, axis=1, keepdims=True),
        spacing_mm=cloud.spacing_mm,
    )


def test_a_flat_pair_gives_the_graph_only_the_motions_it_holds() -> None:
    """Two flat measurements: the second left 0.3 mm off the wall, tilted 0.05 deg and slid
    0.4 mm along it. Their overlap holds only the three motions off the wall, so the pair is
    flagged (held in part); the graph takes out the offset and the tilt, and leaves the slide
    where the cell put it (nothing in the overlap can tell it)."""
    from scipy.spatial.transform import Rotation

    truth = [
        _measured_normals(relief(0.0, 150.0, seed=1, flat=True), 1),
        _measured_normals(relief(90.0, 240.0, seed=2, flat=True), 2),
    ]
    off = np.eye(4)
    off[:3, :3] = Rotation.from_euler("y", 0.05, degrees=True).as_matrix()
    off[:3, 3] = [0.4, 0.0, 0.3]
    believed = [truth[0], moved(truth[1], off)]
    edge = in_process_edges(believed)([(0, 1)], [np.eye(4)] * 2)[0]
    assert edge.result.flagged and edge.result.held_in_part and edge.usable
    correction = graph_corrections(believed, [edge])[1]
    T = correction @ off
    points = truth[1].points
    moved_by = points @ T[:3, :3].T + T[:3, 3] - points
    before = points @ off[:3, :3].T + off[:3, 3] - points
    off_wall_before, off_wall_after = (
        float(np.sqrt(np.mean(d[:, 2] ** 2))) for d in (before, moved_by)
    )
    print(
        f"flat pair: off the wall {off_wall_before:.4f} -> {off_wall_after:.4f} mm, along it "
        f"{np.mean(moved_by[:, 0]):.4f} mm"
    )
    assert (
        off_wall_after < 0.1 * off_wall_before
    )  # off the wall: held (the arm's prior keeps a few per cent)
    assert abs(np.mean(moved_by[:, 0]) - 0.4) < 0.01  # along the wall: the cell's slide, untouched


def test_flat_measurements_the_arm_left_apart_along_the_normal_are_still_paired() -> None:
    """Two flat measurements overlapping by 40 %, the second left 0.3 mm off the wall: their
    boxes are only as deep as the noise (hundredths of a millimetre), so without widening they
    would not touch and the pair would never be registered."""
    truth = [relief(0.0, 150.0, seed=1, flat=True), relief(90.0, 240.0, seed=2, flat=True)]
    off = np.eye(4)
    off[2, 3] = 0.3
    believed = [truth[0], moved(truth[1], off)]
    assert graph_pairs(believed) == [(0, 1)]
    slid = np.eye(4)
    slid[0, 3] = 200.0
    assert (
        graph_pairs([truth[0], moved(truth[1], slid)]) == []
    )  # slid 200 mm along the wall: no longer overlapping
