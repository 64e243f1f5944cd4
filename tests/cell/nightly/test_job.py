"""The nightly job (`cell align`) on a small archive of synthetic relief measurements with
known misalignments of the arm's size, on a local Dask cluster of one worker: new aligned
nodes whose poses put the measurements at least twice closer to where they belong (the pose
graph weighs each overlap as knowing the two to 0.03 mm against the arm's prior of 1 mm: it
need not reach the sequence's 0.01 mm on clean relief, docs/decisions/0016), the originals
untouched, a second
run that does nothing, a job interrupted after its alignment that resumes without aligning
again, a day that gained a measurement aligned into a second revision, and a second
platform position centimetres off joined into the model."""

from __future__ import annotations

import hashlib
import sys
from datetime import UTC, datetime, timedelta
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from cell.archive.export import read_ply_export
from cell.archive.store import read_record, verify_measurement, write_measurement
from cell.nightly.job import align_day
from cell.nightly.schedule import AlignmentCluster
from headdriver.scan import Scan

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "alignment"))
from relief import misalignment, painted_panel, relief  # noqa: E402

DAY = "20261218"
START = datetime(2026, 12, 18, 9, 0, 0, tzinfo=UTC)
SPANS = ((0.0, 150.0), (90.0, 240.0), (180.0, 330.0))


def _scan(x0: float, x1: float, seed: int) -> Scan:
    """A relief patch on a 0.5 mm pixel grid (head frame = where it truly is in the room)."""
    cloud = relief(x0, x1, step_mm=0.5, seed=seed)
    n = len(cloud.points)
    columns = round((x1 - x0) / 0.5)
    pixel = np.column_stack([np.arange(n) % columns, np.arange(n) // columns]).astype(np.uint16)
    return Scan(
        cloud.points.astype(np.float32),
        cloud.normals.astype(np.float32),
        np.ones(n, np.float32),
        np.full(n, 0.01, np.float32),
        np.zeros(n, np.uint8),
        pixel,
    )


def _write(
    archive: Path, k: int, x0: float, x1: float, kind: str = "auto"
) -> tuple[Path, np.ndarray]:
    off = (
        np.eye(4) if k == 0 else misalignment(20 + k, shift_mm=0.25, angle_deg=0.03)
    )  # the arm's size of error
    folder = write_measurement(
        archive,
        START + timedelta(seconds=10 * k),
        "P1",
        700.0,
        kind,
        {"pose": {"T_room_head": off.tolist()}},
        _scan(x0, x1, k),
    )
    return folder, off


@pytest.fixture(scope="module")
def cluster():
    with AlignmentCluster(workers=1) as running:
        yield running


def _checksums(archive: Path) -> dict[str, str]:
    return {
        str(p.relative_to(archive)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted((archive / DAY).rglob("*"))
        if p.is_file()
    }


def _error_mm(record: dict, off: np.ndarray, points: np.ndarray) -> float:
    """RMS distance of the measurement's points (as aligned) from where they truly are."""
    T = np.asarray(record["pose"]["T_room_head"])
    return float(np.sqrt(np.mean(np.sum((points @ T[:3, :3].T + T[:3, 3] - points) ** 2, axis=1))))


def _rms(values: list[float]) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def test_a_day_is_aligned_into_new_nodes_once(tmp_path: Path, cluster) -> None:
    archive = tmp_path / "archive"
    written = [_write(archive, k, *span) for k, span in enumerate(SPANS)]
    before = _checksums(archive)
    report = align_day(archive, DAY, cluster=cluster)
    out = archive / "aligned" / DAY
    assert (
        report["output"] == str(out)
        and (out / "alignment.json").is_file()
        and _checksums(archive) == before
    )
    errors, starts = [], []
    for (folder, off), span in zip(written, SPANS, strict=True):
        aligned = out / "P1" / "lift-0700mm" / "auto" / folder.name
        record = verify_measurement(aligned)  # its points are the original's, checksum and all
        assert record["alignment"]["original"] == str(folder.relative_to(archive))
        assert np.allclose(record["pose"]["T_room_head_as_measured"], off)
        errors.append(_error_mm(record, off, relief(*span, step_mm=0.5).points))
        starts.append(
            _error_mm({"pose": {"T_room_head": off}}, off, relief(*span, step_mm=0.5).points)
        )
    print("job on synthetic relief: start", np.round(starts, 4), "aligned", np.round(errors, 4))
    assert _rms(errors) < 0.5 * _rms(starts) and not report["stations"][0]["flagged"], (
        starts,
        errors,
    )
    table, poses = read_ply_export(Path(report["model"]["ply"]))
    assert len(poses) == 3 and np.allclose(
        poses[1][1],
        read_record(out / "P1" / "lift-0700mm" / "auto" / written[1][0].name)["pose"][
            "T_room_head"
        ],
    )

    again = align_day(archive, DAY, cluster=cluster)
    assert again["already_aligned"] and again["aligned_utc"] == report["aligned_utc"]

    _write(
        archive, 3, 270.0, 420.0, kind="manual"
    )  # the day gained a measurement: a second revision, the first kept
    revised = align_day(archive, DAY, cluster=cluster, export=False)
    assert (
        revised["output"] == str(archive / "aligned" / f"{DAY}-2")
        and (out / "alignment.json").is_file()
    )
    assert revised["stations"][0]["manual"] == 1 and not revised["stations"][0]["flagged"]


P2_SPANS = ((240.0, 390.0), (300.0, 450.0))
"""Two measurements from a second platform position, overlapping the first's last one by 90 mm."""


def _platform_error() -> np.ndarray:
    """Where P2 really stood against where it was entered: 21 mm along the wall, 0.6 deg about
    it."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("z", 0.6, degrees=True).as_matrix()
    T[:3, 3] = [21.0, -9.0, 2.0]
    return T


def test_a_second_platform_position_centimetres_off_is_joined_into_the_model(
    tmp_path: Path, cluster
) -> None:
    """P2 stood 21 mm and 0.6 deg off where it was entered: the plane search places it, the
    model's graph meets P1 and P2 measurement by measurement, and P2's manual measurement
    moves with its station."""
    archive = tmp_path / "archive"
    written = [_write(archive, k, *span) for k, span in enumerate(SPANS)]
    platform = _platform_error()
    for k, span in enumerate(P2_SPANS, start=len(SPANS)):
        off = platform @ misalignment(20 + k, shift_mm=0.25, angle_deg=0.03)
        written.append(
            (
                write_measurement(
                    archive,
                    START + timedelta(seconds=10 * k),
                    "P2",
                    700.0,
                    "auto",
                    {"pose": {"T_room_head": off.tolist()}},
                    _scan(*span, k),
                ),
                off,
            )
        )
    manual_off = platform @ misalignment(40, shift_mm=0.25, angle_deg=0.03)
    written.append(
        (
            write_measurement(
                archive,
                START + timedelta(seconds=60),
                "P2",
                700.0,
                "manual",
                {"pose": {"T_room_head": manual_off.tolist()}},
                _scan(380.0, 450.0, 9),
            ),
            manual_off,
        )
    )
    report = align_day(archive, DAY, cluster=cluster, export=False)
    join = report["stations"][1]["join"]
    assert report["stations"][1]["node"] == "P2/lift-0700mm" and not join["result"]["flagged"], join
    out = archive / "aligned" / DAY
    poses = [
        np.asarray(read_record(next(out.rglob(folder.name)))["pose"]["T_room_head"])
        for folder, _ in written
    ]
    overlap = relief(
        P2_SPANS[0][0], SPANS[-1][1], step_mm=0.5
    ).points  # the surface both stations measured
    within = _apart_mm(poses[1], poses[2], relief(SPANS[2][0], SPANS[1][1], step_mm=0.5).points)
    across_start, across = (
        _apart_mm(np.eye(4), platform, overlap),
        _apart_mm(poses[2], poses[3], overlap),
    )
    print(
        f"P1's neighbours {within:.4f} mm apart; P1 and P2 {across_start:.2f} mm apart as entered, "
        f"{across:.4f} mm once joined"
    )
    assert across_start > 15.0 and across < 0.05
    manual = _apart_mm(
        poses[4], poses[5], relief(380.0, 450.0, step_mm=0.5).points
    )  # moved with its station's nearest
    print(f"P2's manual measurement {manual:.4f} mm from its automatic neighbour")
    assert manual < 0.05, manual


def _apart_mm(T_a: np.ndarray, T_b: np.ndarray, points: np.ndarray) -> float:
    """RMS distance (mm) between where two measurements, posed ``T_a`` and ``T_b``, put the same
    surface ``points`` (true, room frame)."""
    return float(
        np.sqrt(
            np.mean(
                np.sum(
                    (points @ (T_a[:3, :3] - T_b[:3, :3]).T + (T_a[:3, 3] - T_b[:3, 3])) ** 2,
                    axis=1,
                )
            )
        )
    )


PANELS = ((0.0, 50.0), (30.0, 80.0), (55.0, 90.0))


def _panel_scan(x0: float, x1: float, seed: int) -> Scan:
    """A flat painted panel (relief.painted_panel) on a 0.15 mm pixel grid, with its colour."""
    points, normals, lab, pixel = painted_panel(
        x0, x1, step_mm=0.15, seed=seed, normal_scatter_rad=0.01
    )
    n = len(points)
    return Scan(
        points.astype(np.float32),
        normals.astype(np.float32),
        np.ones(n, np.float32),
        np.full(n, 0.01, np.float32),
        np.zeros(n, np.uint8),
        pixel,
        lab=lab.astype(np.float32),
    )


SLIDES = ((0.12, 0.08, 0.02), (-0.05, 0.13, -0.01))
"""(x, y mm, degrees about the panel's normal) each panel after the first is off along it:
the arm's size, the two apart by 0.18 mm and 0.03°."""


def _slid(k: int) -> np.ndarray:
    """Panel ``k``'s misalignment: :data:`SLIDES` along the panel and 0.04 mm off it."""
    x, y, degrees = SLIDES[k - 1]
    angle = np.radians(degrees)
    T = np.eye(4)
    T[:2, :2] = [[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]]
    T[:3, 3] = [x, y, 0.04]
    return T


def test_a_flat_painted_panel_is_registered_along_it_by_its_texture(
    tmp_path: Path, cluster
) -> None:
    """Flat lacquer: geometry alone cannot hold the slides along it; through the nightly job
    the data layer's texture stage puts the panels where they truly are."""
    archive = tmp_path / "archive"
    offs = [np.eye(4)] + [_slid(k) for k in (1, 2)]
    folders = [
        write_measurement(
            archive,
            START + timedelta(seconds=10 * k),
            "P1",
            700.0,
            "auto",
            {"pose": {"T_room_head": off.tolist()}},
            _panel_scan(*span, seed=k),
        )
        for k, (span, off) in enumerate(zip(PANELS, offs, strict=True))
    ]
    report = align_day(archive, DAY, cluster=cluster, export=False)
    out = archive / "aligned" / DAY / "P1" / "lift-0700mm" / "auto"
    starts, errors = [], []
    for folder, off, span in zip(folders, offs, PANELS, strict=True):
        points = painted_panel(*span)[0]
        starts.append(_error_mm({"pose": {"T_room_head": off}}, off, points))
        errors.append(_error_mm(read_record(out / folder.name), off, points))
    stages = [m["result"]["stage"] for m in report["stations"][0]["measurements"][1:]]
    print(
        "job on a flat painted panel: start",
        np.round(starts, 4),
        "aligned",
        np.round(errors, 4),
        stages,
    )
    assert (
        min(starts[1:]) > 0.1 and max(errors) <= 0.02 and stages == ["data_layer", "data_layer"]
    ), (starts, errors, stages)


def test_an_interrupted_job_resumes_from_its_last_finished_step(tmp_path: Path, cluster) -> None:
    archive = tmp_path / "archive"
    for k, span in enumerate(SPANS[:2]):
        _write(archive, k, *span)
    stages: list[str] = []

    def stop_while_writing(stage: str, done: int, total: int, label: str) -> None:
        stages.append(stage)
        if stage == "write":
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        align_day(archive, DAY, cluster=cluster, progress=stop_while_writing)
    assert (
        not (archive / "aligned" / DAY).exists()
        and (archive / "aligned" / f".{DAY}.partial" / ".work").is_dir()
    )
    stages.clear()
    report = align_day(
        archive,
        DAY,
        cluster=cluster,
        export=False,
        progress=lambda stage, *rest: stages.append(stage),
    )
    assert "align" not in stages and "write" in stages  # the finished station was not aligned again
    assert (archive / "aligned" / DAY / "alignment.json").is_file() and not (
        archive / "aligned" / f".{DAY}.partial"
    ).exists()
    assert len(report["stations"][0]["measurements"]) == 2
