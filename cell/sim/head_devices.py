"""Virtual projector, cameras and lights: the head's device interfaces over the world."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cell.sim.faults import FaultPlan
from cell.sim.world import VirtualWorld
from headdriver.interfaces import Camera, Lights, Projector, SensorInfo


class VirtualProjector(Projector):
    def __init__(self, world: VirtualWorld, name: str = "projector") -> None:
        super().__init__(name)
        self._world = world
        self.faults = FaultPlan(name)

    @property
    def resolution(self) -> tuple[int, int]:
        return self._world.head.projector.width, self._world.head.projector.height

    def _connect(self, timeout_s: float) -> None:
        self._world.projector_frame = None

    def _close(self) -> None:
        self._world.projector_frame = None

    def load_sequence(self, frames: Sequence[np.ndarray]) -> None:
        self._require_connected()
        self.faults.tick()
        width, height = self.resolution
        for i, frame in enumerate(frames):
            if frame.shape != (height, width) or frame.dtype != np.uint8:
                raise ValueError(
                    f"{self.name}: frame {i} must be ({height}, {width}) uint8, "
                    f"got {frame.shape} {frame.dtype}"
                )
        self._world.load_frames(frames)

    def show(self, index: int) -> None:
        self._require_connected()
        self.faults.tick()
        if not 0 <= index < len(self._world.frames):
            raise IndexError(f"{self.name}: no frame {index}; {len(self._world.frames)} loaded")
        self._world.projector_frame = index

    def off(self) -> None:
        self._world.projector_frame = None


class VirtualCamera(Camera):
    def __init__(self, world: VirtualWorld, index: int, name: str) -> None:
        super().__init__(name)
        self._world, self._index = world, index
        self.faults = FaultPlan(name)
        height, width = world.camera_shapes[index]
        design_pitch_um = 3.69
        self._info = SensorInfo(
            width=width,
            height=height,
            bit_depth=world.sensor.bit_depth,
            bayer_pattern=world.bayer_pattern,
            black_level_dn=world.sensor.black_level_dn,
            pixel_pitch_um=design_pitch_um / world.scale,
            model="scancell virtual 9MP colour camera",
            serial=world.head.serials[index],
            electrons_per_dn=1.0 / world.sensor.gain_dn_per_e,
            read_noise_e=world.sensor.read_noise_e,
        )

    @property
    def info(self) -> SensorInfo:
        return self._info

    def _connect(self, timeout_s: float) -> None:
        pass

    def _close(self) -> None:
        pass

    def capture(self, exposure_ms: float) -> np.ndarray:
        self._require_connected()
        self.faults.tick()
        if not 0.01 <= exposure_ms <= 10000.0:
            raise ValueError(
                f"{self.name}: exposure_ms must be within 0.01..10000, got {exposure_ms}"
            )
        return self._world.capture(self._index, self._info.serial, exposure_ms)


class VirtualLights(Lights):
    def __init__(self, world: VirtualWorld, names: Sequence[str], name: str = "lights") -> None:
        super().__init__(name)
        self._world, self._names = world, tuple(names)
        self.faults = FaultPlan(name)

    @property
    def names(self) -> tuple[str, ...]:
        return self._names

    def _connect(self, timeout_s: float) -> None:
        self._world.lit = None

    def _close(self) -> None:
        self._world.lit = None

    def switch_on(self, name: str) -> None:
        self._require_connected()
        self.faults.tick()
        if name not in self._names:
            raise ValueError(f"{self.name}: no light {name!r}; lights are {', '.join(self._names)}")
        self._world.lit = name

    def all_off(self) -> None:
        self._world.lit = None

    def lit(self) -> str | None:
        return self._world.lit
