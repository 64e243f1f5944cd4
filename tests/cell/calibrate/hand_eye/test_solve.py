"""Hand-eye solving on synthetic views of a known set-up: the true ``T_flange_head`` comes back,
and pose sets that cannot determine it are refused rather than answered wrongly."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.calibrate.artefacts import CharucoSpec
from cell.calibrate.hand_eye.board import HandEyeView, HeadOptics, board_in_head
from cell.calibrate.hand_eye.motion import HandEyeError, rotation_spans_deg
from cell.calibrate.hand_eye.poses import hand_eye_plan
from cell.calibrate.hand_eye.solve import difference, solve_hand_eye
from cell.calibrate.views import head_looking_at
from headdriver.calibration.board_points import CornerSet
from headdriver.head_design import NOMINAL_HEAD

SPEC = CharucoSpec()
BOARD = SPEC.board()
CORNERS = np.asarray(BOARD.getChessboardCorners(), dtype=np.float64)
OPTICS = HeadOptics(
    (NOMINAL_HEAD.camera_model(),) * 2, (NOMINAL_HEAD.T_head_cam(0), NOMINAL_HEAD.T_head_cam(1))
)
TRUE_X = NOMINAL_HEAD.T_flange_head() @ np.block(
    [
        [
            Rotation.from_euler("xyz", [0.3, -0.2, 0.5], degrees=True).as_matrix(),
            np.array([[1.5], [-2.0], [0.8]]),
        ],
        [np.zeros((1, 3)), np.ones((1, 1))],
    ]
)
T_BASE_BOARD = np.block(
    [
        [
            Rotation.from_euler("xyz", [90, 0, 180], degrees=True).as_matrix(),
            np.array([[300.0], [-1100.0], [400.0]]),
        ],
        [np.zeros((1, 3)), np.ones((1, 1))],
    ]
)


def _view(
    T_base_head: np.ndarray, rng: np.random.Generator, noise_px: float, X: np.ndarray = TRUE_X
) -> HandEyeView:
    """The corners each camera sees (inside its image) with the head at ``T_base_head``."""
    found = []
    for camera, T_head_cam in zip(OPTICS.cameras, OPTICS.T_head_cams, strict=True):
        T_cam_board = np.linalg.inv(T_base_head @ T_head_cam) @ T_BASE_BOARD
        points = CORNERS @ T_cam_board[:3, :3].T + T_cam_board[:3, 3]
        pixels = camera.project(points) + rng.normal(0.0, noise_px, (len(points), 2))
        inside = (
            (pixels[:, 0] > 0)
            & (pixels[:, 0] < camera.width - 1)
            & (pixels[:, 1] > 0)
            & (pixels[:, 1] < camera.height - 1)
        )
        found.append(CornerSet(np.flatnonzero(inside), pixels[inside]))
    return HandEyeView(T_base_head @ np.linalg.inv(X), tuple(found))


def _views(plan: list, *, noise_px: float = 0.1, seed: int = 0) -> list[HandEyeView]:
    rng = np.random.default_rng(seed)
    centre = np.array([*(s / 2 for s in SPEC.size_mm), 0.0])
    return [_view(head_looking_at(T_BASE_BOARD, centre, view), rng, noise_px) for view in plan]


def test_plan_rotates_at_least_30_deg_each_way_about_two_axes() -> None:
    plan = hand_eye_plan(20)
    views = _views(plan)
    assert len(plan) == 20
    spans = rotation_spans_deg([v.T_base_flange for v in views])
    assert spans[1] >= 60.0 and spans[0] >= 60.0, spans


def test_board_pose_from_both_cameras() -> None:
    view = _views(hand_eye_plan(3)[2:], noise_px=0.0)[0]
    T_head_board = board_in_head(view, OPTICS, BOARD, min_corners=12)
    T_true = np.linalg.inv(view.T_base_flange @ TRUE_X) @ T_BASE_BOARD
    mm, deg = difference(T_head_board, T_true)
    assert mm < 1e-6 and deg < 1e-7


def test_recovers_the_true_transform_from_noisy_corners() -> None:
    solution = solve_hand_eye(_views(hand_eye_plan(20), noise_px=0.1), OPTICS, BOARD)
    mm, deg = difference(solution.T_flange_head, TRUE_X)
    assert mm < 0.05 and deg < 0.005, (mm, deg)
    assert difference(solution.T_base_board, T_BASE_BOARD)[0] < 0.05
    report = solution.report
    assert (
        report["poses"] == 20 and 0.13 < report["reprojection_rms_px"] < 0.15
    )  # 0.1 px per axis: 0.141 per corner
    assert report["board_spread_mm"] < 0.05 and len(report["methods_agreeing"]) >= 3
    assert set(report["methods"]) == {"tsai", "park", "horaud", "andreff", "daniilidis"}


def test_arm_error_moves_the_board_not_the_answer_much() -> None:
    """Reported poses off by up to 0.5 mm and 0.02 deg (a UR arm's absolute error): the spread
    of the board in the base frame shows it, the answer stays within the arm's error."""
    rng = np.random.default_rng(3)
    views = []
    for view in _views(hand_eye_plan(20), noise_px=0.1):
        error = np.eye(4)
        error[:3, :3] = Rotation.from_rotvec(rng.normal(0, np.radians(0.01), 3)).as_matrix()
        error[:3, 3] = rng.normal(0, 0.3, 3)
        views.append(HandEyeView(view.T_base_flange @ error, view.corners))
    solution = solve_hand_eye(views, OPTICS, BOARD)
    mm, deg = difference(solution.T_flange_head, TRUE_X)
    assert mm < 0.5 and deg < 0.05, (mm, deg)
    assert 0.1 < solution.report["board_spread_mm"] < 1.0


def _rotated_about(axis: str, angles_deg: np.ndarray) -> list:
    return [(a, 0.0, 0.0, 1.0) if axis == "x" else (0.0, 0.0, a, 1.0) for a in angles_deg]


@pytest.mark.parametrize(
    "plan, message",
    [
        (_rotated_about("x", np.linspace(-30, 30, 12)), "one axis only"),
        ([(0.0, 0.0, 0.0, f) for f in np.linspace(0.9, 1.1, 12)], "translation only"),
        (
            [(5 * np.cos(a), 5 * np.sin(a), 0.0, 1.0) for a in np.linspace(0, 2 * np.pi, 12)],
            "too little rotation",
        ),
        ([(0.0, 0.0, 0.0, 1.0)] * 3, "only 3 usable poses"),
    ],
)
def test_degenerate_pose_sets_are_refused(plan: list, message: str) -> None:
    with pytest.raises(HandEyeError, match=message):
        solve_hand_eye(_views(plan), OPTICS, BOARD)


def _in_metres(T: np.ndarray) -> np.ndarray:
    out = T.copy()
    out[:3, 3] /= 1000.0
    return out


@pytest.mark.parametrize("every", [1, 2])
def test_poses_in_metres_are_refused(every: int) -> None:
    """All poses in metres, or every other one (a mix)."""
    views = [
        HandEyeView(_in_metres(v.T_base_flange), v.corners) if k % every == 0 else v
        for k, v in enumerate(_views(hand_eye_plan(20)))
    ]
    with pytest.raises(HandEyeError, match="metres, not millimetres"):
        solve_hand_eye(views, OPTICS, BOARD)


def test_inverted_robot_poses_are_refused() -> None:
    """T_flange_base passed for T_base_flange: the methods cannot agree on one answer."""
    views = [
        HandEyeView(np.linalg.inv(v.T_base_flange), v.corners) for v in _views(hand_eye_plan(20))
    ]
    with pytest.raises(HandEyeError, match="inconsistent"):
        solve_hand_eye(views, OPTICS, BOARD)


def test_inputs_are_not_modified() -> None:
    views = _views(hand_eye_plan(8))
    before = [v.T_base_flange.copy() for v in views]
    solve_hand_eye(views, OPTICS, BOARD)
    assert all(np.array_equal(a, v.T_base_flange) for a, v in zip(before, views, strict=True))
