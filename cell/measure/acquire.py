"""One measurement: the fringe sequence at every exposure, then one colour image with every
light off (the room's ambient light, to subtract) and one per light.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Literal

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
    images: dict[str, np.ndarray] = {}
    records: list[FrameRecord] = []
    started = time.time()
    try:
        devices.lights.all_off()
        devices.projector.load_sequence([f.render(*devices.projector.resolution) for f in frames])
        with ThreadPoolExecutor(max_workers=len(devices.cameras)) as pool:
            done = _fringe_images(pool, devices, settings, frames, images, records, progress, total)
            devices.projector.off()
            _colour_images(pool, devices, settings, lights, images, records, progress, done, total)
    finally:
        devices.lights.all_off()
        devices.projector.off()
    metadata = _metadata(devices, settings, frames, started)
    return RawCapture(metadata, records, images)


def _fringe_images(
    pool: ThreadPoolExecutor,
    devices: CellDevices,
    settings: MeasurementSettings,
    frames: tuple[PatternFrame, ...],
    images: dict[str, np.ndarray],
    records: list[FrameRecord],
    progress: Progress | None,
    total: int,
) -> int:
    done = 0
    for e, exposure in enumerate(settings.exposures_ms):
        for index in range(len(frames)):
            devices.projector.show(index)
            for camera, image in zip(
                devices.cameras, _capture_both(pool, devices, exposure), strict=True
            ):
                file = f"{camera.name}/fringe_e{e}_f{index:02d}.png"
                images[file] = image
                records.append(
                    FrameRecord(file, camera.name, "fringe", exposure, pattern_index=index)
                )
            done += 1
            if progress:
                progress(done, total, f"fringes at {exposure:g} ms")
    return done


def _colour_images(
    pool: ThreadPoolExecutor,
    devices: CellDevices,
    settings: MeasurementSettings,
    lights: tuple[str, ...],
    images: dict[str, np.ndarray],
    records: list[FrameRecord],
    progress: Progress | None,
    done: int,
    total: int,
) -> None:
    for light in ((None,) + tuple(lights)) if lights else ():
        if light is not None:
            devices.lights.switch_on(light)
        for e, exposure in enumerate(settings.colour_exposures_ms):
            for camera, image in zip(
                devices.cameras, _capture_both(pool, devices, exposure), strict=True
            ):
                file = f"{camera.name}/colour_e{e}_{light or 'ambient'}.png"
                images[file] = image
                kind = "colour" if light is not None else "ambient"
                records.append(FrameRecord(file, camera.name, kind, exposure, light=light))
            done += 1
            if progress:
                progress(
                    done,
                    total,
                    f"colour under {light} at {exposure:g} ms"
                    if light
                    else f"ambient light only at {exposure:g} ms",
                )
        devices.lights.all_off()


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
