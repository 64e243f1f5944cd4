"""Raw captures: written atomically, read back bit-exact, and damage is named, not hidden."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from headdriver.capture_io import (
    CaptureFormatError,
    FrameRecord,
    RawCapture,
    read_capture,
    write_capture,
)


def _capture() -> RawCapture:
    rng = np.random.default_rng(5)
    images = {
        f"cam0/fringe_e0_f{i:02d}.png": rng.integers(0, 4096, (30, 40), dtype=np.uint16)
        for i in range(3)
    }
    records = [
        FrameRecord(f, "cam0", "fringe", 50.0, pattern_index=i) for i, f in enumerate(images)
    ]
    return RawCapture({"cameras": [{"name": "cam0"}], "exposures_ms": [50.0]}, records, images)


def test_round_trip_is_bit_exact(tmp_path: Path) -> None:
    original = _capture()
    folder = write_capture(original, tmp_path / "c1")
    back = read_capture(folder)
    assert back.metadata["exposures_ms"] == [50.0] and len(back.frames) == 3
    for record in original.frames:
        np.testing.assert_array_equal(back.image(record.file), original.image(record.file))
    assert all(len(r.sha256) == 64 for r in back.frames)
    assert not (tmp_path / "c1.partial").exists()


def test_existing_capture_is_never_overwritten(tmp_path: Path) -> None:
    folder = write_capture(_capture(), tmp_path / "c1")
    before = {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()}
    with pytest.raises(FileExistsError, match="never overwritten"):
        write_capture(_capture(), folder)
    assert {p: p.read_bytes() for p in folder.rglob("*") if p.is_file()} == before


def test_corrupt_image_is_detected(tmp_path: Path) -> None:
    folder = write_capture(_capture(), tmp_path / "c1")
    target = folder / "cam0" / "fringe_e0_f01.png"
    data = bytearray(target.read_bytes())
    data[-20] ^= 0xFF
    target.write_bytes(bytes(data))
    with pytest.raises(CaptureFormatError, match="checksum does not match"):
        read_capture(folder)


def test_missing_file_wrong_version_and_interrupted_capture(tmp_path: Path) -> None:
    folder = write_capture(_capture(), tmp_path / "c1")
    (folder / "cam0" / "fringe_e0_f02.png").unlink()
    with pytest.raises(CaptureFormatError, match="missing"):
        read_capture(folder)
    meta = folder / "capture.json"
    document = json.loads(meta.read_text())
    meta.write_text(json.dumps({**document, "version": 99}))
    with pytest.raises(CaptureFormatError, match="version 99 is not supported"):
        read_capture(folder, verify=False)
    (tmp_path / "c2.partial").mkdir()
    with pytest.raises(CaptureFormatError, match="interrupted"):
        read_capture(tmp_path / "c2")
