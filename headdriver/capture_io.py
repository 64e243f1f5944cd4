"""Raw captures on disk: the images of one measurement exactly as the hardware gave them
(``scancell-raw-capture`` version 1, laid out as docs/raw-capture-format.md describes).

A folder without the ``.partial`` suffix is always a whole capture (:func:`write_capture`).
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

FORMAT_NAME = "scancell-raw-capture"
FORMAT_VERSION = 1
PNG_COMPRESSION = 1


class CaptureFormatError(ValueError):
    """A capture folder is missing, incomplete or corrupt; the message says what and how to fix."""

    def __init__(self, path: Path | str, problem: str, fix: str) -> None:
        super().__init__(f"{path}: {problem}. {fix}")
        self.path = str(path)


@dataclass(frozen=True)
class FrameRecord:
    """One image of a capture: ``kind`` is ``fringe`` (with ``pattern_index``), ``colour``
    (with ``light``) or ``ambient`` (every light and the projector off, at the colour
    exposure: what the room's own light adds to the colour images)."""

    file: str
    camera: str
    kind: str
    exposure_ms: float
    pattern_index: int | None = None
    light: str | None = None
    sha256: str = ""

    def to_dict(self) -> dict[str, Any]:
        return {k: v for k, v in self.__dict__.items() if v is not None}


@dataclass
class RawCapture:
    """A capture's metadata and its images (held in memory, or loaded from disk on demand)."""

    metadata: dict[str, Any]
    frames: list[FrameRecord]
    _images: dict[str, np.ndarray] = field(default_factory=dict, repr=False)
    _folder: Path | None = None

    def image(self, file: str) -> np.ndarray:
        """The raw image (h, w) uint16 of frame ``file``."""
        if file in self._images:
            return self._images[file]
        if self._folder is None:
            raise KeyError(f"no image {file!r} in this capture")
        return _read_png(self._folder, file)

    def select(self, **criteria: Any) -> list[FrameRecord]:
        """Frames whose fields equal ``criteria`` (e.g. camera="cam0", kind="colour")."""
        return [f for f in self.frames if all(getattr(f, k) == v for k, v in criteria.items())]


def _read_png(folder: Path, file: str) -> np.ndarray:
    path = folder / file
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    if image is None:
        raise CaptureFormatError(
            path, "image is missing or unreadable", "Copy the capture again from its source."
        )
    if image.dtype not in (np.uint8, np.uint16) or image.ndim != 2:
        raise CaptureFormatError(
            path,
            f"expected a single-channel 8- or 16-bit image, got {image.dtype} {image.shape}",
            "Raw frames must be saved unprocessed as 8- or 16-bit greyscale.",
        )
    return image.astype(np.uint16, copy=False)


def _encode(image: np.ndarray) -> bytes:
    ok, buffer = cv2.imencode(".png", image, [cv2.IMWRITE_PNG_COMPRESSION, PNG_COMPRESSION])
    if not ok:
        raise RuntimeError("PNG encoding failed")
    return buffer.tobytes()


def _write_file(path: Path, data: bytes) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as handle:
        handle.write(data)
        handle.flush()
        os.fsync(handle.fileno())
    return hashlib.sha256(data).hexdigest()


def write_capture(
    capture: RawCapture, folder: Path | str, *, progress: Callable[[int, int], None] | None = None
) -> Path:
    """Write ``capture`` to ``folder`` atomically; refuse to overwrite. Returns the folder.

    The capture is written into ``folder.partial`` (``capture.json`` last, with every frame's
    SHA-256) and renamed when complete, so a folder without that suffix is always whole; an
    existing capture is never overwritten.
    """
    folder = Path(folder)
    if folder.exists():
        raise FileExistsError(
            f"{folder} already exists; captures are never overwritten. Choose another --out."
        )
    partial = folder.with_name(folder.name + ".partial")
    if partial.exists():
        shutil.rmtree(partial)
    records = []
    with ThreadPoolExecutor(max_workers=2) as pool:

        def save(record: FrameRecord) -> FrameRecord:
            digest = _write_file(partial / record.file, _encode(capture.image(record.file)))
            return FrameRecord(**{**record.__dict__, "sha256": digest})

        for i, record in enumerate(pool.map(save, capture.frames)):
            records.append(record)
            if progress:
                progress(i + 1, len(capture.frames))
    document = {
        "format": FORMAT_NAME,
        "version": FORMAT_VERSION,
        **capture.metadata,
        "frames": [r.to_dict() for r in records],
    }
    _write_file(partial / "capture.json", json.dumps(document, indent=1).encode())
    os.replace(partial, folder)
    return folder


def read_capture(folder: Path | str, *, verify: bool = True) -> RawCapture:
    """Open a capture folder; with ``verify`` check every file's SHA-256."""
    folder = Path(folder)
    document = _read_document(folder)
    frames = [FrameRecord(**item) for item in document.pop("frames")]
    document.pop("format"), document.pop("version")
    if verify:
        for record in frames:
            _check_file(folder, record)
    return RawCapture(document, frames, _folder=folder)


def _read_document(folder: Path) -> dict[str, Any]:
    if folder.with_name(folder.name + ".partial").exists() and not folder.exists():
        raise CaptureFormatError(
            folder,
            "only an unfinished copy (.partial) exists",
            "The capture was interrupted; take it again.",
        )
    meta = folder / "capture.json"
    if not meta.is_file():
        raise CaptureFormatError(
            folder, "has no capture.json", "Point to a folder written by `cell capture`."
        )
    try:
        document = json.loads(meta.read_text())
    except json.JSONDecodeError as exc:
        raise CaptureFormatError(
            meta, f"is not valid JSON ({exc})", "The file is damaged; restore it from a copy."
        ) from None
    if document.get("format") != FORMAT_NAME:
        raise CaptureFormatError(
            meta,
            f"format is {document.get('format')!r}, not {FORMAT_NAME!r}",
            "This is not a scancell raw capture.",
        )
    if document.get("version") != FORMAT_VERSION:
        raise CaptureFormatError(
            meta,
            f"version {document.get('version')} is not supported "
            f"(this scancell reads {FORMAT_VERSION})",
            "Use the scancell version that wrote it, or convert the capture.",
        )
    return document


def _check_file(folder: Path, record: FrameRecord) -> None:
    path = folder / record.file
    if not path.is_file():
        raise CaptureFormatError(
            path, "is listed in capture.json but missing", "Copy the capture again from its source."
        )
    digest = hashlib.sha256(path.read_bytes()).hexdigest()
    if record.sha256 and digest != record.sha256:
        raise CaptureFormatError(
            path,
            "checksum does not match capture.json (the file is corrupt)",
            "Copy the capture again from its source.",
        )
