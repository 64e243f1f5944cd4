"""The simulator's truth: what real hardware would never tell, for tests, benchmarks and
verification reports only. Nothing on the processing path may hold one of these; jobs see
it only through the stagehand (:mod:`cell.sim.stagehand`) and the referee
(:mod:`cell.sim.scoring.referee`)."""

from __future__ import annotations

import numpy as np

from cell.sim.arm import VirtualArm
from cell.sim.carriers import VirtualLift, VirtualPlatform
from cell.sim.head import VirtualHead
from cell.sim.render.view import CameraView, RigPose
from cell.sim.room.virtual_room import VirtualRoom
from cell.sim.world import VirtualWorld


class SimTruth:
    """True poses, optics, surfaces and per-pixel views of one virtual cell."""

    def __init__(
        self, world: VirtualWorld, arm: VirtualArm, lift: VirtualLift, platform: VirtualPlatform
    ) -> None:
        self._world, self._arm, self._lift, self._platform = world, arm, lift, platform

    @property
    def head(self) -> VirtualHead:
        """The head as built (intrinsics, distortion, extrinsics, T_flange_head)."""
        return self._world.head

    @property
    def room(self) -> VirtualRoom:
        return self._world.room

    @property
    def scale(self) -> float:
        return self._world.scale

    def T_base_flange(self) -> np.ndarray:
        return self._arm.true_T_base_flange()

    def T_platform_base(self) -> np.ndarray:
        return self._lift.true_T_platform_base()

    def T_room_platform(self) -> np.ndarray:
        return self._platform.true_T_room_platform()

    def rig_pose(self) -> RigPose:
        """True ``T_room_head`` and ``T_room_base`` now."""
        T_room_base = self.T_room_platform() @ self.T_platform_base()
        T_room_head = T_room_base @ self.T_base_flange() @ self.head.T_flange_head
        return RigPose(T_room_head, T_room_base)

    def views(self) -> tuple[CameraView, ...]:
        """Both cameras' per-pixel views (true surface points, normals, shading) now."""
        return self._world.views()

    def surface_lab(self, points: np.ndarray) -> np.ndarray:
        """True documentary CIELab (D65, 2 deg) (n, 3) of the surface at room points (n, 3)
        that lie on a decorated section; NaN elsewhere. The body colour, specular reflection
        excluded (docs/decisions/0009-documentary-colour.md): the pigments' mixed spectral
        reflectance times the finish's diffuse scale (1 for paint and lacquer, small for
        gilding)."""
        from cell.sim.room.pigments import mixture_lab

        lab = np.full((len(points), 3), np.nan)
        for section in self.room.sections.values():
            local = section.to_plane(points)
            inside = (local[:, 0] >= 0) & (local[:, 0] <= section.size_mm[0])
            inside &= (
                (local[:, 1] >= 0)
                & (local[:, 1] <= section.size_mm[1])
                & (np.abs(local[:, 2]) < 20.0)
            )
            if inside.any():
                material = section.materials(points[inside])
                diffuse_scale = np.array([f.diffuse_scale for f in section.finishes])[
                    material.finish
                ]
                lab[inside] = mixture_lab(
                    material.weights * diffuse_scale[:, None], section.pigments
                )
        return lab

    def lights_in_head(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Where each measuring light really is now: name -> (position (3,), unit axis (3,)),
        head frame, mm."""
        from cell.sim.render.view import place_sources

        pose = self.rig_pose()
        T_head_room = np.linalg.inv(pose.T_room_head)
        placed = place_sources(self._world.illumination, pose, self._world.head)
        return {
            name: (
                T_head_room[:3, :3] @ p.position + T_head_room[:3, 3],
                T_head_room[:3, :3] @ p.axis,
            )
            for name, p in placed.items()
            if name != "projector"
        }

    def glossy_pixels(self, camera: int, section: str) -> np.ndarray:
        """(h, w) bool: pixels of camera ``camera`` that see a glossy (lacquer or gilt) part of
        the section now, lit by the projector (not in its shadow nor outside its image)."""
        finish = self.finish_pixels(camera, section)
        shiny = np.array(
            [f.specular_reflectance.max() > 0 for f in self.room.sections[section].finishes]
        )
        return (finish >= 0) & shiny[np.maximum(finish, 0)]

    def finish_names(self, section: str) -> tuple[str, ...]:
        """The names of the section's finishes, by the index :meth:`finish_pixels` gives."""
        return tuple(f.name for f in self.room.sections[section].finishes)

    def finish_pixels(self, camera: int, section: str) -> np.ndarray:
        """(h, w) int8: the finish index (see :meth:`finish_names`) each pixel of camera
        ``camera`` sees on the section now, lit by the projector; -1 elsewhere."""
        view = self.views()[camera]
        surface = self.room.sections[section]
        out = np.full(len(view.hits.points), -1, dtype=np.int8)
        rows = np.flatnonzero(view.hits.surface >= 0)
        local = surface.to_plane(view.hits.points[rows])
        inside = (
            (local[:, 0] >= 0)
            & (local[:, 0] <= surface.size_mm[0])
            & (local[:, 1] >= 0)
            & (local[:, 1] <= surface.size_mm[1])
        )
        rows = rows[inside & (np.abs(local[:, 2]) < 20.0)]
        out[rows] = surface.materials(view.hits.points[rows]).finish
        out[~(view.projection.u_px.ravel() > -1e4)] = -1
        return out.reshape(view.shape)
