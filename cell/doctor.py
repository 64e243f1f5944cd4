"""`cell doctor`: what this installation is made of, and whether it works."""

from __future__ import annotations

import ctypes.util
import importlib
import importlib.metadata
import sys
from pathlib import Path

PACKAGES = (
    "numpy",
    "scipy",
    "open3d",
    "opencv-python-headless",
    "colour-science",
    "numba",
    "ur-rtde",
    "pyserial",
    "viser",
    "trimesh",
)


def _version(distribution: str) -> str:
    try:
        return importlib.metadata.version(distribution)
    except importlib.metadata.PackageNotFoundError:
        return "missing"


def diagnose() -> dict:
    """Versions, where `colour` comes from, and whether open3d and OpenCV import."""
    report: dict = {"python": sys.version.split()[0]}
    report.update({name: _version(name) for name in PACKAGES})
    report["libusb-1.0"] = (
        ctypes.util.find_library("usb-1.0") or "missing (apt-get install libusb-1.0-0)"
    )
    colour = importlib.import_module("colour")
    report["colour_module"] = str(Path(str(colour.__file__)).parent)
    report["colour_is_colour_science"] = hasattr(colour, "SDS_COLOURCHECKERS")
    scancolour = importlib.import_module("scancolour")
    report["scancolour_module"] = str(Path(str(scancolour.__file__)).parent)
    try:
        importlib.import_module("open3d")
        report["open3d_imports"] = True
    except ImportError as exc:
        report["open3d_imports"] = f"no: {exc}"
    cv2_version = tuple(int(p) for p in importlib.import_module("cv2").__version__.split(".")[:2])
    report["opencv_hand_eye_ok"] = cv2_version >= (4, 10)
    report["ok"] = bool(
        report["colour_is_colour_science"]
        and report["open3d_imports"] is True
        and report["opencv_hand_eye_ok"]
    )
    return report
