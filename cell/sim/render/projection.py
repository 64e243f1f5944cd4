"""What the virtual projector puts on the scene: its 8-bit frames through gamma, pixel
footprint and depth-dependent defocus, with the camera's own blur, sampled at continuous
projector coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from cell.sim.head import ProjectorOptics

OVERSAMPLE = 8
PAD_PX = 24
SIGMA_LEVELS_PX = np.arange(0.3, 6.01, 0.15)
_GENERAL_LEVELS_PX = (0.5, 1.0, 2.0, 4.0)
CAMERA_PSF_PX = 0.58
"""Gaussian sigma, camera pixels, of pixel integration (1/sqrt(12)) and a lens PSF of about
0.5 px (f/8 on 3.7 um pixels), combined."""


def emitted_radiance(image: np.ndarray, optics: ProjectorOptics) -> np.ndarray:
    """Relative radiance of each projector pixel (float32, 0..1): black level plus gamma."""
    level = (image.astype(np.float32) / 255.0) ** optics.gamma
    return optics.black_fraction + (1 - optics.black_fraction) * level


def stripe_axis(image: np.ndarray) -> str | None:
    """'x' if every row is the same (vertical stripes), 'y' if every column is, else None."""
    if (image == image[:1, :]).all():
        return "x"
    if (image == image[:, :1]).all():
        return "y"
    return None


def blurred_profiles(profile: np.ndarray) -> np.ndarray:
    """(levels, (n + 2 PAD_PX) * OVERSAMPLE) float32: box pixels blurred by each of
    SIGMA_LEVELS_PX (analytically, in the Fourier domain).

    Sample k sits at projector coordinate ``(k + 0.5) / OVERSAMPLE - 0.5 - PAD_PX``.
    """
    padded = np.concatenate([np.zeros(PAD_PX), profile, np.zeros(PAD_PX)])
    fine = np.repeat(padded, OVERSAMPLE)
    spectrum = np.fft.rfft(fine)
    freq = np.fft.rfftfreq(len(fine), d=1.0 / OVERSAMPLE)  # cycles per projector pixel
    gains = np.exp(-2.0 * np.pi**2 * np.outer(SIGMA_LEVELS_PX**2, freq**2))
    return np.fft.irfft(spectrum[None, :] * gains, n=len(fine), axis=1).astype(np.float32)


@dataclass(frozen=True)
class PixelProjection:
    """Where each camera pixel's surface point lands in the projector, for one pose.

    ``fine_x`` / ``fine_y`` (h, w) float32: index into a :func:`blurred_profiles` table for
    stripes along x / y (-1e5 where no projector light arrives); ``level_x`` / ``level_y``
    (h, w) float32: fractional index into SIGMA_LEVELS_PX of the blur along x / y; ``u_px``,
    ``v_px``, ``sigma_px`` (isotropic blur) for other images.
    """

    fine_x: np.ndarray
    fine_y: np.ndarray
    level_x: np.ndarray
    level_y: np.ndarray
    u_px: np.ndarray
    v_px: np.ndarray
    sigma_px: np.ndarray


def camera_psf_in_projector_px(
    u_px: np.ndarray, v_px: np.ndarray, lit: np.ndarray, nominal: float
) -> tuple[np.ndarray, np.ndarray]:
    """The camera PSF's sigma along projector x and y (h, w), projector px: CAMERA_PSF_PX times
    the gradient of the projector coordinate over camera pixels. Where a neighbour is unlit or
    the gradient jumps (a depth edge), ``nominal`` projector px per camera pixel stands in."""
    spread = []
    for coord in (u_px, v_px):
        gy, gx = np.gradient(coord.astype(np.float64))
        spread.append(np.hypot(gx, gy))
    smooth = cv2.erode(lit.astype(np.uint8), np.ones((3, 3), np.uint8)).astype(bool)
    smooth &= (spread[0] < 4 * nominal) & (spread[1] < 4 * nominal)
    return tuple(CAMERA_PSF_PX * np.where(smooth, g, nominal) for g in spread)


def _level(sigma_px: np.ndarray) -> np.ndarray:
    step = SIGMA_LEVELS_PX[1] - SIGMA_LEVELS_PX[0]
    return np.clip((sigma_px - SIGMA_LEVELS_PX[0]) / step, 0, len(SIGMA_LEVELS_PX) - 1).astype(
        np.float32
    )


def pixel_projection(
    u_px: np.ndarray, v_px: np.ndarray, sigma_px: np.ndarray, lit: np.ndarray, nominal: float
) -> PixelProjection:
    """Lookup coordinates from projector coordinates (h, w), defocus sigma (h, w) and the
    nominal projector px per camera pixel; ``lit`` False: no light.

    What a camera pixel records is also blurred by the camera's own lens and pixel area
    (``CAMERA_PSF_PX``, in camera pixels). Mapped into the projector through the local
    camera-to-projector Jacobian, that blur adds in quadrature to the defocus, separately
    along each stripe axis; without it the projector's pixel grid would print a ripple into
    the phase that no real camera sees.
    """
    psf_x, psf_y = camera_psf_in_projector_px(u_px, v_px, lit, nominal)
    sigma_x, sigma_y = np.hypot(sigma_px, psf_x), np.hypot(sigma_px, psf_y)

    def fine(coord: np.ndarray) -> np.ndarray:
        index = ((coord + PAD_PX + 0.5) * OVERSAMPLE - 0.5).astype(np.float32)
        index[~lit] = -1e5
        return index

    off = np.where(lit, 0, np.float32(-1e5))
    return PixelProjection(
        fine(u_px),
        fine(v_px),
        _level(sigma_x),
        _level(sigma_y),
        u_px + off,
        v_px + off,
        np.sqrt(sigma_x * sigma_y).astype(np.float32),
    )


class FrameRadiance:
    """Relative radiance (0..1) of one projector frame, blurred: a stripe ``table`` (levels, n)
    looked up along ``axis``, or, for other images, :meth:`sample_general`.

    Stripe patterns (constant along one axis) take an exact fast path: the 1D profile of
    box-shaped pixels is blurred by a ladder of Gaussian defocus levels at 1/OVERSAMPLE px
    (:func:`blurred_profiles`), and each camera pixel looks it up at its projector coordinate
    and blur (linear in both). Any other image is blurred at a few levels and interpolated in
    2D.
    """

    def __init__(self, image: np.ndarray, optics: ProjectorOptics) -> None:
        if image.dtype != np.uint8 or image.ndim != 2:
            raise ValueError("projector frames must be (height, width) uint8")
        self.axis = stripe_axis(image)
        emitted = emitted_radiance(image, optics)
        self.table = np.zeros((2, 2), dtype=np.float32)
        if self.axis == "x":
            self.table = blurred_profiles(emitted[0].astype(np.float64))
        elif self.axis == "y":
            self.table = blurred_profiles(emitted[:, 0].astype(np.float64))
        else:
            self._levels = [cv2.GaussianBlur(emitted, (0, 0), s) for s in _GENERAL_LEVELS_PX]

    def fine(self, projection: PixelProjection) -> np.ndarray:
        """The table coordinate map (h, w) of this frame's stripe axis."""
        return projection.fine_x if self.axis == "x" else projection.fine_y

    def level(self, projection: PixelProjection) -> np.ndarray:
        """The blur-level map (h, w) along this frame's stripe axis."""
        return projection.level_x if self.axis == "x" else projection.level_y

    def sample_table(self, projection: PixelProjection) -> np.ndarray:
        """Radiance (h, w) float32 from the stripe table (numpy; the renderer fuses this)."""
        fine, level = self.fine(projection), self.level(projection)
        i = np.clip(np.floor(fine), 0, self.table.shape[1] - 2).astype(np.intp)
        j = np.clip(np.floor(level), 0, self.table.shape[0] - 2).astype(np.intp)
        a, b = fine - i, level - j
        low = self.table[j, i] * (1 - a) + self.table[j, i + 1] * a
        high = self.table[j + 1, i] * (1 - a) + self.table[j + 1, i + 1] * a
        inside = (fine >= 0) & (fine <= self.table.shape[1] - 1)
        return np.where(inside, low * (1 - b) + high * b, 0.0).astype(np.float32)

    def sample_general(self, projection: PixelProjection) -> np.ndarray:
        """Radiance (h, w) float32 for a frame that is not a stripe pattern."""
        samples = [
            cv2.remap(
                level,
                projection.u_px,
                projection.v_px,
                cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_CONSTANT,
                borderValue=0.0,
            )
            for level in self._levels
        ]
        position = np.interp(projection.sigma_px, _GENERAL_LEVELS_PX, np.arange(4.0)).astype(
            np.float32
        )
        low = np.clip(np.floor(position), 0, 2).astype(np.intp)
        frac = position - low
        stack = np.stack(samples)
        below = np.take_along_axis(stack, low[None], 0)[0]
        above = np.take_along_axis(stack, low[None] + 1, 0)[0]
        return below * (1 - frac) + above * frac
