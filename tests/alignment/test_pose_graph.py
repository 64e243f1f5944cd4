"""The pose graph: a sequence whose corrections drifted (0.06 mm and 0.01 deg more at every
step, as errors accumulate along a chain) is brought back within 0.01 mm of the truth by the
overlapping pairs; the first measurement stays put."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from alignment.pose_graph import overlapping_pairs, refine
from relief import relief, rms_error_mm

SPANS = ((0.0, 150.0), (90.0, 240.0), (180.0, 330.0), (270.0, 420.0))


def _drift(step: int) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.radians(0.01 * step) * np.array([0.0, 0.0, 1.0])).as_matrix()
    T[:3, 3] = [0.06 * step, 0.03 * step, 0.0]
    return T


def test_accumulated_drift_is_spread_back_out() -> None:
    truth = [relief(x0, x1, seed=k) for k, (x0, x1) in enumerate(SPANS)]
    drifted = [_drift(k) for k in range(len(SPANS))]  # corrections that carry the drift
    assert overlapping_pairs(truth, drifted) == [(0, 1), (1, 2), (2, 3)]
    refined = refine(truth, drifted)
    before = [rms_error_mm(T, np.eye(4), c.points) for T, c in zip(drifted, truth)]
    after = [rms_error_mm(T, np.eye(4), c.points) for T, c in zip(refined, truth)]
    assert max(before) > 0.15 and max(after) <= 0.01, (before, after)
    assert np.allclose(refined[0], drifted[0], atol=1e-12)
