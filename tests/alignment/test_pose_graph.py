"""The pose graph: four overlapping relief measurements, each left by the cell off by the
arm's error (a quarter of a millimetre and three hundredths of a degree, independently), are
brought together over their overlapping pairs: at least twice closer to where they belong,
the first one held where it is, each pair weighed against the arm's accuracy."""

from __future__ import annotations

import numpy as np

from alignment.pose_graph import overlapping_pairs
from alignment.sequence import moved
from alignment.station import graph_corrections, graph_pairs, in_process_edges
from relief import misalignment, relief, rms_error_mm

SPANS = ((0.0, 150.0), (90.0, 240.0), (180.0, 330.0), (270.0, 420.0))


def test_the_arms_errors_are_taken_out_over_the_pairs() -> None:
    truth = [relief(x0, x1, seed=k) for k, (x0, x1) in enumerate(SPANS)]
    arm = [np.eye(4)] + [misalignment(30 + k, shift_mm=0.25, angle_deg=0.03) for k in range(1, len(SPANS))]
    believed = [moved(cloud, T) for cloud, T in zip(truth, arm)]
    pairs = graph_pairs(believed)
    assert pairs == overlapping_pairs(believed, [np.eye(4)] * 4) == [(0, 1), (1, 2), (2, 3)]
    corrections = graph_corrections(believed, [e for e in in_process_edges(believed)(pairs, [np.eye(4)] * 4) if e is not None])
    before = [rms_error_mm(np.eye(4), T, c.points) for T, c in zip(arm, truth)]
    after = [rms_error_mm(C, T, c.points) for C, T, c in zip(corrections, arm, truth)]
    print("pose graph on synthetic relief: before", np.round(before, 4), "after", np.round(after, 4))
    assert np.sqrt(np.mean(np.square(after))) < 0.5 * np.sqrt(np.mean(np.square(before))), (before, after)
    assert np.array_equal(corrections[0], np.eye(4))
