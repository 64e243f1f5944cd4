"""One measurement: the fringe sequence at every exposure, then one colour image with every
light off (the room's ambient light, to subtract) and one per light.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from cell.devices.bundle import CellDevices
from headdriver.capture_io import FrameRecord, RawCapture
from headdriver.patterns import PatternFrame, SequenceSpec, sequence_to_list, standard_sequence

logger = logging.getLogger("scancell.cell")

Progress = Callable[[int, int, str], None]


@dataclass(frozen=True)
class MeasurementSettings:
    """What one measurement takes: exposures, the pattern sequence (stripes along each of
    ``axes``), colour exposures (an empty ``colour_lights`` takes no colour images).

    ``colour_exposures_ms``: every light's image (and the ambient frame) is taken at each of
    these, shortest first; the shortest is the colour reference, at which white stays below
    saturation, the longer ones give dark surfaces the photons their a* and b* need
    (docs/decisions/0010). Each point takes, per light, the longest exposure that did not
    saturate there."""

    exposures_ms: tuple[float, ...] = (50.0, 200.0, 500.0)
    sequence: SequenceSpec = SequenceSpec()
    colour_exposures_ms: tuple[float, ...] = (150.0, 600.0)
    colour_lights: tuple[str, ...] | None = None
    axes: tuple[Literal["x", "y"], ...] = ("x",)

    def frames(self, projector_size: tuple[int, int]) -> tuple[PatternFrame, ...]:
        """The projected sequence: each axis's phase and Gray frames, one white, one black."""
        out: list[PatternFrame] = []
        for axis in self.axes:
            spec = SequenceSpec(
                self.sequence.steps, self.sequence.period_px, self.sequence.complementary, axis
            )
            out += [
                f for f in standard_sequence(spec, projector_size) if f.kind in ("phase", "gray")
            ]
        return tuple(out) + (PatternFrame("white"), PatternFrame("black"))


def _capture_both(
    pool: ThreadPoolExecutor, devices: CellDevices, exposure_ms: float
) -> list[np.ndarray]:
    return list(pool.map(lambda camera: camera.capture(exposure_ms), devices.cameras))


@dataclass
class _Shots:
    """The frames of one measurement as they are taken: both cameras at once, each frame kept
    with its record, progress after each shot of ``total``."""

    pool: ThreadPoolExecutor
    devices: CellDevices
    progress: Progress | None
    total: int
    images: dict[str, np.ndarray] = field(default_factory=dict)
    records: list[FrameRecord] = field(default_factory=list)
    done: int = 0

    def take(self, exposure_ms: float, name: str, kind: str, label: str, **record: Any) -> None:
        """Both cameras at ``exposure_ms``, each frame kept as ``<camera>/<name>.png``."""
        images = _capture_both(self.pool, self.devices, exposure_ms)
        for camera, image in zip(self.devices.cameras, images, strict=True):
            file = f"{camera.name}/{name}.png"
            self.images[file] = image
            self.records.append(FrameRecord(file, camera.name, kind, exposure_ms, **record))
        self.done += 1
        if self.progress:
            self.progress(self.done, self.total, label)


def acquire(
    devices: CellDevices, settings: MeasurementSettings, *, progress: Progress | None = None
) -> RawCapture:
    """Run one measurement on ``devices`` (real or virtual) and return it in memory (not yet
    written). Both cameras are triggered together (two threads, as two real cameras expose at
    once). However it ends, the projector and every light are switched off."""
    frames = settings.frames(devices.projector.resolution)
    lights = devices.lights.names if settings.colour_lights is None else settings.colour_lights
    total = len(frames) * len(settings.exposures_ms) + (
        (len(lights) + 1) * len(settings.colour_exposures_ms) if lights else 0
    )
    started = time.time()
    try:
        devices.lights.all_off()
        devices.projector.load_sequence([f.render(*devices.projector.resolution) for f in frames])
        with ThreadPoolExecutor(max_workers=len(devices.cameras)) as pool:
            shots = _Shots(pool, devices, progress, total)
            _fringe_images(shots, settings, len(frames))
            devices.projector.off()
            _colour_images(shots, settings, tuple(lights))
    finally:
        devices.lights.all_off()
        devices.projector.off()
    metadata = _metadata(devices, settings, frames, started)
    return RawCapture(metadata, shots.records, shots.images)


def _fringe_images(shots: _Shots, settings: MeasurementSettings, frame_count: int) -> None:
    for e, exposure in enumerate(settings.exposures_ms):
        for index in range(frame_count):
            shots.devices.projector.show(index)
            label = f"fringes at {exposure:g} ms"
            shots.take(exposure, f"fringe_e{e}_f{index:02d}", "fringe", label, pattern_index=index)


def _colour_images(shots: _Shots, settings: MeasurementSettings, lights: tuple[str, ...]) -> None:
    for light in ((None,) + lights) if lights else ():
        if light is not None:
            shots.devices.lights.switch_on(light)
        for e, exposure in enumerate(settings.colour_exposures_ms):
            label = (
                f"colour under {light} at {exposure:g} ms"
                if light
                else f"ambient light only at {exposure:g} ms"
            )
            kind = "colour" if light is not None else "ambient"
            shots.take(exposure, f"colour_e{e}_{light or 'ambient'}", kind, label, light=light)
        shots.devices.lights.all_off()


def _metadata(
    devices: CellDevices,
    settings: MeasurementSettings,
    frames: tuple[PatternFrame, ...],
    started: float,
) -> dict:
    width, height = devices.projector.resolution
    return {
        "cameras": [{"name": c.name, **c.info.__dict__} for c in devices.cameras],
        "projector": {"name": devices.projector.name, "width": width, "height": height},
        "sequence": sequence_to_list(frames),
        "exposures_ms": list(settings.exposures_ms),
        "colour_exposures_ms": list(settings.colour_exposures_ms),
        "timings": {"started_unix": started, "acquisition_s": round(time.time() - started, 3)},
    }
