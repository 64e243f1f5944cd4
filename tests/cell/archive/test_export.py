"""Exporting an archive node: E57 (per-scan poses, sRGB from CIELab) and PLY (room frame,
CIELab floats, poses in the header), read back and checked against the measurements."""

from __future__ import annotations

from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import cell.archive.export as cell_export
from cell.archive.export import export_e57, export_ply, read_ply_export
from cell.archive.store import ArchiveError, write_measurement
from cell.cli.main import main
from headdriver.scan import Scan
from scancolour.srgb import lab_to_srgb8

WHEN = datetime(2026, 12, 18, 14, 5, 9, tzinfo=UTC)


def _scan(n: int, seed: int) -> Scan:
    rng = np.random.default_rng(seed)
    normals = np.tile(np.float32([0, 0, -1]), (n, 1))
    lab = np.column_stack(
        [rng.uniform(20, 90, n), rng.uniform(-40, 40, n), rng.uniform(-40, 40, n)]
    ).astype(np.float32)
    return Scan(
        np.column_stack([rng.uniform(-150, 150, (n, 2)), rng.uniform(480, 520, n)]).astype(
            np.float32
        ),
        normals,
        rng.uniform(10, 100, n).astype(np.float32),
        rng.uniform(0.005, 0.02, n).astype(np.float32),
        np.zeros(n, np.uint8),
        np.zeros((n, 2), np.uint16),
        lab=lab,
    )


def _pose(seed: int) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(np.random.default_rng(seed).normal(size=3) * 0.5).as_matrix()
    T[:3, 3] = [1500.0 + 100 * seed, 2700.0, 900.0 - 50 * seed]
    return T


@pytest.fixture()
def node(tmp_path: Path) -> tuple[Path, list[Scan], list[np.ndarray]]:
    scans, poses = [_scan(500 + 100 * k, k) for k in range(3)], [_pose(k) for k in range(3)]
    for k, (scan, T) in enumerate(zip(scans, poses, strict=True)):
        write_measurement(
            tmp_path / "archive",
            WHEN + timedelta(seconds=k),
            "P1",
            700.0,
            "auto",
            {"pose": {"T_room_head": T.tolist()}},
            scan,
        )
    write_measurement(
        tmp_path / "archive",
        WHEN + timedelta(seconds=9),
        "P1",
        700.0,
        "auto",
        {"failure": "out of reach"},
        None,
    )
    return tmp_path / "archive" / "20261218" / "P1" / "lift-0700mm" / "auto", scans, poses


def test_e57_holds_each_scan_with_its_pose_and_srgb_colour(node, tmp_path: Path) -> None:
    import pye57

    folder, scans, poses = node
    e57 = pye57.E57(str(export_e57(folder, tmp_path / "node.e57")))
    assert e57.scan_count == 3  # the failed pose has no points and is not exported
    for k, (scan, T) in enumerate(zip(scans, poses, strict=True)):
        header, raw = e57.get_header(k), e57.read_scan_raw(k)
        w, x, y, z = header.rotation
        assert np.allclose(Rotation.from_quat([x, y, z, w]).as_matrix(), T[:3, :3], atol=1e-12)
        assert np.allclose(header.translation, T[:3, 3], atol=1e-9)
        points = np.column_stack([raw["cartesianX"], raw["cartesianY"], raw["cartesianZ"]])
        assert np.allclose(points, scan.points, atol=1e-4)  # head frame, as measured
        rgb = np.column_stack([raw["colorRed"], raw["colorGreen"], raw["colorBlue"]])
        assert np.array_equal(rgb, lab_to_srgb8(scan.lab))


def test_ply_holds_the_room_frame_points_cielab_and_poses(node, tmp_path: Path) -> None:
    folder, scans, poses = node
    table, header_poses = read_ply_export(export_ply(folder, tmp_path / "node.ply"))
    assert len(table) == sum(len(s) for s in scans) and sorted(header_poses) == [0, 1, 2]
    for k, (scan, T) in enumerate(zip(scans, poses, strict=True)):
        rows = table[table["scan"] == k]
        assert np.array_equal(header_poses[k][1], T) and header_poses[k][0] == (
            WHEN + timedelta(seconds=k)
        ).strftime("%Y%m%d_%H%M%S")
        room = np.column_stack([rows["x"], rows["y"], rows["z"]])
        assert np.allclose(room, scan.points.astype(np.float64) @ T[:3, :3].T + T[:3, 3], atol=1e-9)
        assert np.array_equal(
            np.column_stack([rows["cielab_l"], rows["cielab_a"], rows["cielab_b"]]), scan.lab
        )
        assert np.allclose(
            np.column_stack([rows["nx"], rows["ny"], rows["nz"]]), -T[:3, 2], atol=1e-6
        )


def test_exports_are_never_overwritten_and_need_a_measurement(node, tmp_path: Path, capsys) -> None:
    folder, _, _ = node
    assert main(["archive", "export", str(folder), "--out", str(tmp_path / "a.ply")]) == 0
    assert "3 measurements" in capsys.readouterr().out
    assert main(["archive", "export", str(folder), "--out", str(tmp_path / "a.ply")]) == 2
    assert "never overwritten" in capsys.readouterr().err
    (tmp_path / "empty").mkdir()
    with pytest.raises(ArchiveError, match="no valid measurement"):
        export_e57(tmp_path / "empty", tmp_path / "b.e57")


@pytest.mark.parametrize("export", [export_ply, export_e57])
def test_a_points_file_that_disagrees_with_its_record_stops_the_export_and_leaves_nothing(
    node, tmp_path: Path, export
) -> None:
    """A measurement whose points file holds other points than its record counts (replaced
    or damaged since) stops the export with the folder and the fix named; no file is left."""
    folder, _, _ = node
    second = sorted(p for p in folder.iterdir() if p.is_dir())[1]
    _scan(50, 9).save_ply(second / "points.ply")
    out = tmp_path / "out" / ("node" + (".ply" if export is export_ply else ".e57"))
    with pytest.raises(ArchiveError, match=r"holds 50 points, its record says 600.*--verify"):
        export(folder, out)
    assert not out.parent.exists() or not any(out.parent.iterdir())


@pytest.mark.parametrize("export", [export_ply, export_e57])
def test_a_disk_that_fills_up_stops_the_export_with_the_fix_and_leaves_nothing(
    node, tmp_path: Path, export, monkeypatch
) -> None:
    """The file system refuses the second measurement's points (no space left): the export
    says so, names the folder to free and to run again, and leaves no partial file."""
    import pye57

    folder, _, _ = node
    calls = {"n": 0}

    def refuse(*args, **kwargs):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 2:
            raise OSError(28, "No space left on device")
        return original(*args, **kwargs)

    target = (cell_export, "_ply_rows") if export is export_ply else (pye57.E57, "write_scan_raw")
    original = getattr(*target)
    monkeypatch.setattr(*target, refuse)
    out = tmp_path / "out" / ("node" + (".ply" if export is export_ply else ".e57"))
    with pytest.raises(
        ArchiveError, match=r"No space left on device.*df -h .*run the same command again"
    ):
        export(folder, out)
    assert calls["n"] == 2 and not any(out.parent.iterdir())
