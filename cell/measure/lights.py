"""Where the six measuring lights are in the head frame of one measurement: the head lights are
fixed to the head, the column lights follow the arm pose.
"""

from __future__ import annotations

import numpy as np

from cell.design import NOMINAL_CELL, CellDesign, LightPlacement
from headdriver.head_design import NOMINAL_HEAD, HeadDesign
from scancolour.lighting import LightGeometry

REFERENCE_DISTANCE_MM = 500.0
"""Every light's irradiance is stated relative to a surface facing it on its axis at this
distance (the head's working distance); the colour models absorb each light's strength."""


def _geometry(placement: LightPlacement) -> LightGeometry:
    position, aim = np.asarray(placement.position_mm, float), np.asarray(placement.aim_mm, float)
    axis = (aim - position) / np.linalg.norm(aim - position)
    return LightGeometry(
        placement.name,
        tuple(position),
        tuple(axis),
        placement.emission_exponent,
        REFERENCE_DISTANCE_MM,
    )


def lights_in_head(
    T_base_flange: np.ndarray,
    T_flange_head: np.ndarray,
    *,
    head: HeadDesign = NOMINAL_HEAD,
    cell: CellDesign = NOMINAL_CELL,
) -> dict[str, LightGeometry]:
    """Each light by name, in the head frame, for the arm at ``T_base_flange`` (4, 4) with
    the head mounted at ``T_flange_head`` (4, 4), mm.

    The column lights stand on the lift carriage in the arm base frame:
    ``T_head_base = inv(T_base_flange @ T_flange_head)``. Positions are the design's (cell and
    head design); a light a few millimetres off changes its irradiance at 0.5-2 m by well under
    1 %."""
    T_head_base = np.linalg.inv(T_base_flange @ T_flange_head)
    placements = (
        cell.head_lights(head.head_lights_mm, head.working_distance_mm) + cell.column_lights()
    )
    out = {}
    for placement in placements:
        light = _geometry(placement)
        out[light.name] = light if placement.frame == "head" else light.moved(T_head_base)
    return out
