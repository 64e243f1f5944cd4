"""The shared state of the virtual cell: where everything really is, what the projector
shows, which light is on, and the frames the cameras would see."""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import numpy as np

from cell.sim.head import VirtualHead
from cell.sim.render.kernels import expose_view
from cell.sim.render.projection import FrameRadiance
from cell.sim.render.sensor import FixedPattern, SensorModel, fixed_pattern
from cell.sim.render.view import CameraView, Illumination, RigPose, render_views
from cell.sim.room.virtual_room import VirtualRoom


class VirtualWorld:
    """What the virtual devices share. ``rig_pose`` gives the true pose of head and base."""

    def __init__(
        self,
        room: VirtualRoom,
        head: VirtualHead,
        illumination: Illumination,
        rig_pose: Callable[[], RigPose],
        *,
        scale: float,
        seed: int,
        sensor: SensorModel,
        bayer_pattern: str,
    ) -> None:
        if not 0.05 <= scale <= 1.0:
            raise ValueError(f"scale must be between 0.05 and 1 (1 = full resolution), got {scale}")
        self.room, self.head, self.illumination, self.rig_pose = room, head, illumination, rig_pose
        self.scale, self.seed, self.sensor, self.bayer_pattern = scale, seed, sensor, bayer_pattern
        self.frames: list[np.ndarray] = []
        self.projector_frame: int | None = None
        self.lit: str | None = None
        self._radiance: dict[int, FrameRadiance] = {}
        self._views: tuple[bytes, tuple[CameraView, ...]] | None = None
        self._lock = threading.Lock()
        self._captures = [0, 0]
        self._patterns: list[FixedPattern | None] = [None, None]
        self.cameras = tuple(c.scaled(scale) for c in head.cameras)
        """The true cameras at the rendering scale (their pixel rays are cached on them)."""
        self.camera_shapes = tuple((c.height, c.width) for c in self.cameras)

    def load_frames(self, frames: Sequence[np.ndarray]) -> None:
        with self._lock:
            self.frames = [np.array(f, dtype=np.uint8, copy=True) for f in frames]
            self._radiance.clear()
            self.projector_frame = None

    def views(self) -> tuple[CameraView, ...]:
        """Per-pixel maps of both cameras for the current true pose (cached per pose)."""
        pose = self.rig_pose()
        key = (
            pose.T_room_head.tobytes()
            + pose.T_room_base.tobytes()
            + str(self.room.revision).encode()
        )
        with self._lock:
            if self._views is None or self._views[0] != key:
                views = render_views(
                    self.room.surfaces,
                    self.head,
                    self.cameras,
                    pose,
                    self.illumination,
                    self.bayer_pattern,
                )
                self._views = (key, views)
            return self._views[1]

    def _frame_radiance(self, index: int) -> FrameRadiance:
        with self._lock:
            if index not in self._radiance:
                self._radiance[index] = FrameRadiance(
                    self.frames[index], self.head.projector_optics
                )
            return self._radiance[index]

    def capture(self, camera: int, serial: str, exposure_ms: float) -> np.ndarray:
        """A raw frame (h, w) uint16 with noise; deterministic for the seed and call order."""
        view = self.views()[camera]
        with self._lock:
            count = self._captures[camera]
            self._captures[camera] += 1
            if self._patterns[camera] is None:
                self._patterns[camera] = fixed_pattern(
                    self.sensor, self.camera_shapes[camera], serial
                )
            pattern = self._patterns[camera]
            assert pattern is not None  # set just above
        frame, lit = self.projector_frame, self.lit
        mode, table, fine, level, radiance = (
            0,
            _DUMMY_TABLE,
            _DUMMY_IMAGE,
            _DUMMY_IMAGE,
            _DUMMY_IMAGE,
        )
        if frame is not None:
            frame_radiance = self._frame_radiance(frame)
            if frame_radiance.axis is not None:
                mode, table, fine, level = (
                    1,
                    frame_radiance.table,
                    frame_radiance.fine(view.projection),
                    frame_radiance.level(view.projection),
                )
            else:
                mode, radiance = 2, frame_radiance.sample_general(view.projection)
        light = view.lights_e_per_ms[lit] if lit is not None else _DUMMY_IMAGE
        key = np.random.SeedSequence([self.seed, 0xCA, camera, count]).generate_state(1, np.uint64)[
            0
        ]
        out = np.empty(view.shape, dtype=np.uint16)
        s = self.sensor
        expose_view(
            mode,
            table,
            fine,
            level,
            radiance,
            view.projector_e_per_ms,
            view.ambient_e_per_ms,
            light,
            lit is not None,
            np.float32(exposure_ms),
            pattern.gain,
            pattern.offset_e,
            np.float32(s.dark_current_e_per_s * exposure_ms / 1000.0),
            np.float32(s.read_noise_e),
            np.float32(s.full_well_e),
            np.float32(s.gain_dn_per_e),
            np.float32(s.black_level_dn),
            np.float32(s.max_dn),
            key,
            out,
        )
        return out


_DUMMY_TABLE = np.zeros((2, 2), dtype=np.float32)
_DUMMY_IMAGE = np.zeros((1, 1), dtype=np.float32)
