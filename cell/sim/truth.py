"""The simulator's truth: what real hardware would never tell, for tests, benchmarks and
verification reports only. Nothing on the processing path may hold one of these."""

from __future__ import annotations

import numpy as np

from cell.sim.arm import VirtualArm
from cell.sim.carriers import VirtualLift, VirtualPlatform
from cell.sim.head import VirtualHead
from cell.sim.room.virtual_room import VirtualRoom
from cell.sim.render.view import CameraView, RigPose
from cell.sim.world import VirtualWorld


class SimTruth:
    """True poses, optics, surfaces and per-pixel views of one virtual cell."""

    def __init__(self, world: VirtualWorld, arm: VirtualArm, lift: VirtualLift, platform: VirtualPlatform) -> None:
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

    def pose_chain_report(self, pose_record: dict) -> dict[str, float]:
        """Errors of a capture's believed pose chain against the truth (see cell.sim.scoring.measurement)."""
        from cell.sim.scoring.measurement import pose_chain_report

        return pose_chain_report(self, pose_record)

    def hand_eye_error(self, T_flange_head: np.ndarray) -> tuple[float, float]:
        """(translation mm, rotation deg) of an estimated ``T_flange_head`` from the head as mounted."""
        from cell.sim.scoring.measurement import transform_error

        return transform_error(T_flange_head, self.head.T_flange_head)

    def head_clearance_mm(self, site) -> float:  # type: ignore[no-untyped-def]
        """The head's true clearance from the site's walls and ceilings now (cell.sim.scoring.measurement)."""
        from cell.sim.scoring.measurement import true_head_clearance_mm

        return true_head_clearance_mm(self, site)

    def alignment_scores(self, aligned: dict, true_T_room_head: dict[str, list], section: str) -> dict:
        """An alignment report scored against the heads' true poses, carried to the head frame
        of the measurements' calibration over ``section``'s true surface (cell.sim.scoring.alignment.score_alignment)."""
        from cell.sim.scoring.alignment import score_alignment

        return score_alignment(aligned, true_T_room_head, self.room.sections[section])

    def surface_lab(self, points: np.ndarray) -> np.ndarray:
        """True documentary CIELab (D65, 2 deg) (n, 3) of the surface at room points (n, 3)
        that lie on a decorated section; NaN elsewhere. The body colour, specular reflection
        excluded (docs/decisions/0009): the pigments' mixed spectral reflectance times the
        finish's diffuse scale (1 for paint and lacquer, small for gilding)."""
        from cell.sim.room.pigments import mixture_lab

        lab = np.full((len(points), 3), np.nan)
        for section in self.room.sections.values():
            local = section.to_plane(points)
            inside = (local[:, 0] >= 0) & (local[:, 0] <= section.size_mm[0])
            inside &= (local[:, 1] >= 0) & (local[:, 1] <= section.size_mm[1]) & (np.abs(local[:, 2]) < 20.0)
            if inside.any():
                material = section.materials(points[inside])
                diffuse_scale = np.array([f.diffuse_scale for f in section.finishes])[material.finish]
                lab[inside] = mixture_lab(material.weights * diffuse_scale[:, None], section.pigments)
        return lab

    def lights_in_head(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """Where each measuring light really is now: name -> (position (3,), unit axis (3,)),
        head frame, mm."""
        from cell.sim.render.view import place_sources

        pose = self.rig_pose()
        T_head_room = np.linalg.inv(pose.T_room_head)
        placed = place_sources(self._world.illumination, pose, self._world.head)
        return {name: (T_head_room[:3, :3] @ p.position + T_head_room[:3, 3], T_head_room[:3, :3] @ p.axis)
                for name, p in placed.items() if name != "projector"}

    def place_charuco(self, T_room_board: np.ndarray, spec=None) -> None:  # type: ignore[no-untyped-def]
        """Put the virtual ChArUco board up at ``T_room_board`` (as an operator mounts it)."""
        from cell.calibrate.artefacts import CharucoSpec
        from cell.sim.artefacts import charuco_board

        self.room.place(charuco_board(T_room_board, spec or CharucoSpec()))

    def place_colour_chart(self, T_head_chart: np.ndarray, spec=None) -> None:  # type: ignore[no-untyped-def]
        """Put the virtual ColorChecker (or another chart ``spec``) up in front of the head
        where ``T_head_chart`` (4, 4) asks, as an operator mounts it by the head's laser
        pointers: relative to where the head really is, a few mm and about a degree off."""
        from scipy.spatial.transform import Rotation

        from cell.calibrate.artefacts import colorchecker_spec
        from cell.sim.artefacts import PatchChart

        mounting = np.eye(4)
        mounting[:3, :3] = Rotation.from_euler("xyz", [0.8, -0.6, 1.2], degrees=True).as_matrix()
        mounting[:3, 3] = [3.5, -2.5, 2.0]
        self.room.place(PatchChart(self.rig_pose().T_room_head @ T_head_chart @ mounting, spec or colorchecker_spec()))

    def remove_artefact(self, name: str) -> None:
        self.room.remove(name)

    def relief_report(self, scan, section: str) -> dict[str, float]:  # type: ignore[no-untyped-def]
        """A scan taken at the current pose against the section's true relief (cell.sim.scoring.measurement)."""
        from cell.sim.scoring.measurement import relief_report

        return relief_report(self, scan, section)

    def place_verification_artefact(self, kind: str, T_room_artefact: np.ndarray) -> str:
        """Put a VDI/VDE 2634-2 artefact (``sphere``, ``ball-bar`` or ``plane``, with its
        certified dimensions) at ``T_room_artefact``; returns the name to remove it by."""
        from cell.sim.artefacts import ball_bar, flat_plane, sphere

        surface = {"sphere": sphere, "ball-bar": ball_bar, "plane": flat_plane}[kind](T_room_artefact)
        self.room.place(surface)
        return surface.name

    def glossy_pixels(self, camera: int, section: str) -> np.ndarray:
        """(h, w) bool: pixels of camera ``camera`` that see a glossy (lacquer or gilt) part of
        the section now, lit by the projector (not in its shadow nor outside its image)."""
        finish = self.finish_pixels(camera, section)
        shiny = np.array([f.specular_reflectance.max() > 0 for f in self.room.sections[section].finishes])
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
        inside = (local[:, 0] >= 0) & (local[:, 0] <= surface.size_mm[0]) & (local[:, 1] >= 0) & (local[:, 1] <= surface.size_mm[1])
        rows = rows[inside & (np.abs(local[:, 2]) < 20.0)]
        out[rows] = surface.materials(view.hits.points[rows]).finish
        out[~(view.projection.u_px.ravel() > -1e4)] = -1
        return out.reshape(view.shape)
