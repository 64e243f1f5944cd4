"""The dated archive: the design's tree, whole-or-absent writes, nothing overwritten, and
checksums that catch a changed file."""

from __future__ import annotations

from datetime import UTC, datetime

import numpy as np
import pytest

from cell.archive.store import (
    ArchiveError,
    measurements,
    read_record,
    verify_measurement,
    write_measurement,
)
from headdriver.scan import Scan

WHEN = datetime(2026, 12, 18, 14, 5, 9, tzinfo=UTC)


def _scan(n: int = 1000, seed: int = 0) -> Scan:
    rng = np.random.default_rng(seed)
    normals = rng.normal(size=(n, 3)).astype(np.float32)
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return Scan(
        rng.uniform(-100, 100, (n, 3)).astype(np.float32) + np.float32([0, 0, 500]),
        normals,
        rng.uniform(10, 100, n).astype(np.float32),
        rng.uniform(0.005, 0.02, n).astype(np.float32),
        rng.integers(0, 2, n).astype(np.uint8),
        rng.integers(0, 3000, (n, 2)).astype(np.uint16),
        lab=rng.uniform(0, 80, (n, 3)).astype(np.float32),
    )


def test_a_measurement_lands_in_the_designs_tree_and_reads_back(tmp_path) -> None:
    scan = _scan()
    folder = write_measurement(
        tmp_path,
        WHEN,
        "P1",
        700.0,
        "auto",
        {"section": "north-panel-A", "pose": {"T_room_head": np.eye(4).tolist()}},
        scan,
    )
    assert folder == tmp_path / "20261218" / "P1" / "lift-0700mm" / "auto" / "20261218_140509"
    record = verify_measurement(folder)
    assert (
        record["status"] == "ok"
        and record["points"] == 1000
        and record["section"] == "north-panel-A"
    )
    loaded = Scan.load_ply(folder / "points.ply")
    assert np.array_equal(loaded.points, scan.points) and np.array_equal(loaded.lab, scan.lab)
    assert not [
        p for p in folder.parent.iterdir() if p.name.startswith(".")
    ]  # no partial folder left


def test_nothing_is_overwritten(tmp_path) -> None:
    folder = write_measurement(tmp_path, WHEN, "P1", 700.0, "auto", {}, _scan())
    before = (folder / "points.ply").read_bytes()
    with pytest.raises(ArchiveError, match="never overwritten"):
        write_measurement(tmp_path, WHEN, "P1", 700.0, "auto", {}, _scan(seed=1))
    assert (folder / "points.ply").read_bytes() == before


def test_a_failed_pose_is_recorded_without_points(tmp_path) -> None:
    folder = write_measurement(
        tmp_path, WHEN, "P1", 1300.0, "manual", {"reason": "pose 3 refused: clearance"}, None
    )
    record = read_record(folder)
    assert (
        record["status"] == "failed"
        and record["reason"].startswith("pose 3")
        and not (folder / "points.ply").exists()
    )


def test_a_changed_file_fails_its_checksum(tmp_path) -> None:
    folder = write_measurement(tmp_path, WHEN, "P1", 700.0, "auto", {}, _scan())
    data = bytearray((folder / "points.ply").read_bytes())
    data[-5] ^= 0xFF
    (folder / "points.ply").write_bytes(bytes(data))
    with pytest.raises(ArchiveError, match="checksum mismatch"):
        verify_measurement(folder)


def test_listing_skips_partial_folders_and_keeps_time_order(tmp_path) -> None:
    later = WHEN.replace(second=40)
    write_measurement(tmp_path, later, "P1", 700.0, "manual", {}, _scan())
    write_measurement(tmp_path, WHEN, "P2", 700.0, "auto", {}, _scan())
    (tmp_path / "20261218" / "P1" / "lift-0700mm" / "auto" / ".20261218_140600.partial").mkdir(
        parents=True
    )  # a crash's leftover
    found = measurements(tmp_path)
    assert [p.name for p in found] == ["20261218_140509", "20261218_140540"]
    assert [p.name for p in measurements(tmp_path, "20261218")] == [
        "20261218_140509",
        "20261218_140540",
    ]
    assert measurements(tmp_path, "20261219") == []  # a day with nothing


def test_unknown_folders_are_errors(tmp_path) -> None:
    with pytest.raises(ArchiveError, match="not a measurement folder"):
        read_record(tmp_path)
    with pytest.raises(ValueError, match="'auto' or 'manual'"):
        write_measurement(tmp_path, WHEN, "P1", 700.0, "other", {}, None)


def test_cli_lists_and_shows(tmp_path, capsys) -> None:
    from cell.cli.main import main

    run = {"id": "r1", "section": "north-panel-A", "label": "P1 lift 700 auto 1"}
    folder = write_measurement(tmp_path, WHEN, "P1", 700.0, "auto", {"run": run}, _scan())
    write_measurement(
        tmp_path,
        WHEN.replace(second=30),
        "P1",
        700.0,
        "auto",
        {"run": {**run, "label": "P1 lift 700 auto 2"}, "failure": "no answer"},
        None,
    )
    assert main(["archive", "ls", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert (
        "20261218/P1/lift-0700mm/auto/20261218_140509  north-panel-A  P1 lift 700 auto 1  ok  1000 "
        "points" in out
    )
    assert "failed: no answer" in out and "2 measurements" in out
    assert main(["archive", "show", str(folder), "--verify"]) == 0
    assert "checksums verified: points.ply" in capsys.readouterr().out
    assert main(["archive", "ls", str(tmp_path / "none")]) == 2
    assert "no archive there" in capsys.readouterr().err
