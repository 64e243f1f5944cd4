"""Checking a raw capture from its images alone: complete, intact, well exposed."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from headdriver.capture_io import RawCapture, read_capture
from headdriver.decoding.fringe_stats import fringe_statistics
from headdriver.interfaces import SensorInfo
from headdriver.patterns import sequence_from_list

MIN_MODULATION_TO_NOISE = 5.0
"""Below this B / sigma_I a pixel's phase is too noisy to use (about 0.1 rad at 6 steps).
sigma_I comes from the camera's photon-transfer data (not the sinusoid fit's residual, which
the projector's gamma harmonics dominate)."""


def info_fields(camera: dict) -> dict:
    """The SensorInfo fields of a capture's camera record."""
    return {k: camera[k] for k in SensorInfo.__dataclass_fields__}


def exposure_report(capture: RawCapture, camera: str, exposure_index: int) -> dict[str, float]:
    """Saturation, modulation-to-noise and usable-pixel fraction of one camera at one exposure."""
    info = next(c for c in capture.metadata["cameras"] if c["name"] == camera)
    sequence = sequence_from_list(capture.metadata["sequence"])
    phase_frames = [i for i, f in enumerate(sequence) if f.kind == "phase"]
    exposure = capture.metadata["exposures_ms"][exposure_index]
    records = {
        r.pattern_index: r
        for r in capture.select(camera=camera, kind="fringe", exposure_ms=exposure)
    }
    frames = np.stack([capture.image(records[i].file) for i in phase_frames])
    saturated = (frames >= (1 << info["bit_depth"]) - 1).any(axis=0)
    stats = fringe_statistics(frames, black_level=info["black_level_dn"])
    sensor = SensorInfo(**info_fields(info))
    ratio = stats.modulation / sensor.noise_dn(stats.mean + info["black_level_dn"])
    usable = ~saturated & (ratio > MIN_MODULATION_TO_NOISE)
    return {
        "exposure_ms": exposure,
        "saturated_fraction": round(float(saturated.mean()), 5),
        "usable_fraction": round(float(usable.mean()), 5),
        "median_modulation_to_noise": round(float(np.median(ratio[usable])), 2)
        if usable.any()
        else 0.0,
        "usable": usable,
    }


def check_capture(folder: Path) -> dict:
    """Read the capture back (checksums verified) and report per camera and exposure."""
    capture = read_capture(folder, verify=True)
    report: dict = {
        "path": str(folder),
        "frames": len(capture.frames),
        "checksums_verified": True,
        "bytes": sum(p.stat().st_size for p in Path(folder).rglob("*") if p.is_file()),
        "cameras": {},
    }
    for camera in (c["name"] for c in capture.metadata["cameras"]):
        per_exposure = [
            exposure_report(capture, camera, e)
            for e in range(len(capture.metadata["exposures_ms"]))
        ]
        any_usable = np.logical_or.reduce([r.pop("usable") for r in per_exposure])
        report["cameras"][camera] = {
            "exposures": per_exposure,
            "usable_fraction_any_exposure": round(float(any_usable.mean()), 5),
            "usable_fraction_best_single": max(r["usable_fraction"] for r in per_exposure),
        }
    return report
