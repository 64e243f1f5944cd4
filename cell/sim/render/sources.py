"""The light sources of the virtual cell and how bright they are: design exposure levels, in
electrons per ms on the 18 % grey reference of :mod:`cell.sim.render.radiometry`, green channel.
"""

from __future__ import annotations

import numpy as np

from cell.design import COLUMN_LIGHTS, HEAD_LIGHTS
from cell.sim.render.radiometry import SourceSpec, led_spectrum, named_spectrum

PROJECTOR_E_PER_MS = 22.5
"""Projector white at 500 mm: 30 % of the 15 ke- full well at the nominal 200 ms exposure. A
mid-grey matte surface then shows a fringe modulation-to-noise ratio B / sigma_I in the
design's 20-60 range (tests/cell/sim/render/test_render_physics.py checks it); white pigments
saturate at a 500 ms exposure."""
LIGHT_E_PER_MS = 12.0
"""Each measuring light on its axis at its reference distance: 12 % of full well at 150 ms, so
that white pigments stay below saturation in the colour images."""
AMBIENT_E_PER_MS = 0.2
"""The room's dimmed ambient light: about 1 % of the projector."""
HEAD_LIGHT_DISTANCE_MM = 520.0
COLUMN_LIGHT_DISTANCE_MM = 2100.0
LIGHT_MIX_B5 = {  # each panel's own blend of LED-B4 and LED-B5 (about 5500-5900 K)
    "head-left": 0.36,
    "head-right": 0.42,
    "column-upper-left": 0.33,
    "column-upper-right": 0.40,
    "column-lower-left": 0.45,
    "column-lower-right": 0.50,
}


def projector_source() -> SourceSpec:
    """The projector: a white-LED DLP engine; vignetting roughly cos^4 off its axis."""
    return SourceSpec(
        "projector", led_spectrum(0.0), PROJECTOR_E_PER_MS, 500.0, emission_exponent=4.0
    )


def light_sources() -> dict[str, SourceSpec]:
    """The six measuring lights, Lambertian panels."""
    out = {}
    for name in HEAD_LIGHTS + COLUMN_LIGHTS:
        distance = HEAD_LIGHT_DISTANCE_MM if name in HEAD_LIGHTS else COLUMN_LIGHT_DISTANCE_MM
        out[name] = SourceSpec(
            name, led_spectrum(LIGHT_MIX_B5[name]), LIGHT_E_PER_MS, distance, emission_exponent=1.0
        )
    return out


def ambient_source() -> SourceSpec:
    """The room's dimmed ambient light: a warm LED-B1."""
    return SourceSpec("ambient", named_spectrum("LED-B1"), AMBIENT_E_PER_MS, 1.0)


def unit(vector: np.ndarray) -> np.ndarray:
    vector = np.asarray(vector, dtype=np.float64)
    return vector / np.linalg.norm(vector)
