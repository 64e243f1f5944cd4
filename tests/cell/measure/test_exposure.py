"""Auto-exposure against a camera whose signal is known: a linear sensor over a gradient."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from cell.measure.exposure import BRIGHT_PERCENTILE, TARGET_FRACTION, auto_exposures
from headdriver.interfaces import SensorInfo

INFO = SensorInfo(64, 48, 12, "RGGB", 64.0, 3.69, "linear test camera", "T-1", 3.6, 10.0)


class LinearCamera:
    """DN = black + rate (DN/ms) x exposure, clipped; ``rate`` (48, 64) per pixel."""

    info = INFO

    def __init__(self, rate: np.ndarray) -> None:
        self.rate = rate
        self.exposures: list[float] = []

    def capture(self, exposure_ms: float) -> np.ndarray:
        self.exposures.append(exposure_ms)
        return np.clip(INFO.black_level_dn + self.rate * exposure_ms, 0, 4095).astype(np.uint16)


class Projector:
    resolution = (32, 16)

    def __init__(self) -> None:
        self.shown: int | None = None

    def load_sequence(self, frames) -> None:  # type: ignore[no-untyped-def]
        assert frames[0].min() == 255, "auto-exposure probes under full white"

    def show(self, index: int) -> None:
        self.shown = index

    def off(self) -> None:
        self.shown = None


def _devices(rates: list[np.ndarray]) -> SimpleNamespace:
    return SimpleNamespace(
        projector=Projector(),
        cameras=tuple(LinearCamera(r) for r in rates),
        lights=SimpleNamespace(all_off=lambda: None),
    )


def test_shortest_exposure_brings_the_bright_pixels_to_the_target() -> None:
    rate = np.linspace(1.0, 20.0, 64 * 48).reshape(48, 64)  # DN per ms over the white image
    devices = _devices([rate, 0.5 * rate])
    exposures = auto_exposures(devices)
    bright = np.percentile(rate, BRIGHT_PERCENTILE)
    expected = TARGET_FRACTION * (4095 - 64) / bright  # the brighter camera decides
    assert exposures[0] == pytest.approx(expected, abs=0.1)
    assert exposures[1:] == pytest.approx(
        (2 * exposures[0], 4 * exposures[0]), abs=0.2
    )  # each rounded to 0.1 ms
    assert devices.projector.shown is None, "the projector is off afterwards"


def test_a_region_exposes_for_the_object_not_the_background() -> None:
    rate = np.full((48, 64), 40.0)
    rate[10:20, 30:40] = 4.0  # a dark object before a bright wall
    region = (slice(10, 20), slice(30, 40))
    whole = auto_exposures(_devices([rate, rate]))
    on_object = auto_exposures(_devices([rate, rate]), regions=[region, region])
    assert on_object[0] == pytest.approx(10 * whole[0], rel=0.01)


def test_the_projector_goes_off_when_a_camera_fails() -> None:
    devices = _devices([np.ones((48, 64)), np.ones((48, 64))])

    def broken(exposure_ms: float) -> np.ndarray:
        raise TimeoutError("camera T-1 stopped answering")

    devices.cameras[1].capture = broken
    with pytest.raises(TimeoutError):
        auto_exposures(devices)
    assert devices.projector.shown is None
