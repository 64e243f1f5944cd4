"""How much of a measuring light reaches each point, in the head frame of one measurement, mm.
Dividing camera RGB by :func:`relative_irradiance` makes every image "as if lit from the
reference", so one colour model per camera and light holds throughout the measurement volume.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LightGeometry:
    """One light in the head frame of one measurement.

    ``position_mm`` (3,); ``axis`` (3,) unit vector it faces along; ``emission_exponent``
    of its fall-off off the axis; ``reference_distance_mm`` the distance of its reference.
    A light is a small panel at ``position_mm`` facing along ``axis``; its emission falls off
    as ``cos(angle off the axis) ** emission_exponent`` (1: a Lambertian panel), with the
    inverse square of the distance, and a surface receives it in proportion to the cosine of
    incidence.
    """

    name: str
    position_mm: tuple[float, float, float]
    axis: tuple[float, float, float]
    emission_exponent: float = 1.0
    reference_distance_mm: float = 500.0

    def __post_init__(self) -> None:
        length = float(np.linalg.norm(self.axis))
        if not np.isfinite(length) or abs(length - 1.0) > 1e-6:
            raise ValueError(
                f"light {self.name}: axis must be a unit vector, "
                f"got {self.axis} (length {length:.6g})"
            )
        if self.emission_exponent < 0 or self.reference_distance_mm <= 0:
            raise ValueError(
                f"light {self.name}: emission_exponent must be >= 0 and reference_distance_mm > 0"
            )

    def moved(self, T_new_old: np.ndarray) -> LightGeometry:
        """The same light expressed in another frame: ``T_new_old`` (4, 4) maps this
        light's frame into the new one (e.g. the arm base into the head)."""
        position = T_new_old[:3, :3] @ np.asarray(self.position_mm) + T_new_old[:3, 3]
        axis = T_new_old[:3, :3] @ np.asarray(self.axis)
        return LightGeometry(
            self.name,
            tuple(position),
            tuple(axis / np.linalg.norm(axis)),
            self.emission_exponent,
            self.reference_distance_mm,
        )


def relative_irradiance(
    points: np.ndarray, normals: np.ndarray, light: LightGeometry
) -> np.ndarray:
    """(n,) float64 irradiance at each point relative to the light's reference: a surface
    facing the light on its axis at ``reference_distance_mm``.

    points: (n, 3) head frame, mm; normals: (n, 3) unit surface normals on the side the
    camera sees (a surface facing away from the light gets 0). NaN rows give NaN.
    """
    to_light = np.asarray(light.position_mm, dtype=np.float64) - np.asarray(
        points, dtype=np.float64
    )
    distance = np.linalg.norm(to_light, axis=1)
    direction = to_light / distance[:, None]
    incidence = np.einsum("ij,ij->i", np.asarray(normals, dtype=np.float64), direction)
    off_axis = -direction @ np.asarray(light.axis, dtype=np.float64)
    emission = np.clip(off_axis, 0.0, None) ** light.emission_exponent
    return emission * np.clip(incidence, 0.0, None) * (light.reference_distance_mm / distance) ** 2


def mirror_angle_deg(
    points: np.ndarray, normals: np.ndarray, camera_centre_mm: np.ndarray, light: LightGeometry
) -> np.ndarray:
    """(n,) degrees between each point's normal and the half-way vector of the directions to
    the light and to the camera at ``camera_centre_mm`` (3,): 0 where the camera sees the
    light's mirror image, so a glossy finish shows a highlight at small angles.
    points: (n, 3) head frame, mm; normals: (n, 3) unit."""
    points = np.asarray(points, dtype=np.float64)
    to_light = np.asarray(light.position_mm, dtype=np.float64) - points
    to_camera = np.asarray(camera_centre_mm, dtype=np.float64) - points
    half = to_light / np.linalg.norm(to_light, axis=1, keepdims=True) + to_camera / np.linalg.norm(
        to_camera, axis=1, keepdims=True
    )
    half /= np.linalg.norm(half, axis=1, keepdims=True)
    cosine = np.abs(np.einsum("ij,ij->i", np.asarray(normals, dtype=np.float64), half))
    return np.degrees(np.arccos(np.clip(cosine, 0.0, 1.0)))
