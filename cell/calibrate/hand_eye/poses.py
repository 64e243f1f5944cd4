"""The poses the arm takes for hand-eye calibration: the head looking at the board's centre from
tilted directions all round, with rolls about its axis. Each pose is checked for reach and
clearance like any other before the arm moves (:func:`cell.pose.positioning.move_head`).
"""

from __future__ import annotations

import math

TILT_DEG = (34.0, 22.0)
"""Tilt of the viewing direction from the board's normal, alternating (deg)."""
ROLL_DEG = 32.0
"""Largest roll about the head's axis (deg); alternating sign, full and half."""
GOLDEN_ANGLE = math.pi * (3.0 - math.sqrt(5.0))
"""Azimuth step from one tilted view to the next (spreads any count evenly round)."""
DEFAULT_POSES = 20


def hand_eye_plan(count: int = DEFAULT_POSES) -> list[tuple[float, float, float, float]]:
    """(tilt about x, tilt about y, roll, distance factor) of ``count`` views for
    :func:`cell.calibrate.views.head_looking_at`: the frontal view first, then tilted ones.

    The rotations turn about three non-parallel axes, ±30 deg or more about two of them; the
    working distances span 0.95-1.05 of the nominal."""
    if count < 1:
        raise ValueError(f"a hand-eye plan needs at least one pose, not {count}")
    views = [(0.0, 0.0, 0.0, 1.0)]
    for k in range(1, count):
        tilt, azimuth = TILT_DEG[k % 2], k * GOLDEN_ANGLE
        roll = ROLL_DEG * (-1) ** k * (1.0 if k % 4 < 2 else 0.5)
        views.append(
            (tilt * math.cos(azimuth), tilt * math.sin(azimuth), roll, 0.95 + 0.025 * (k * 3 % 5))
        )
    return views
