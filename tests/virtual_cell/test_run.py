"""`cell run` on the virtual cell (scale 0.1, four automatic poses): a run killed with
SIGKILL mid-measurement resumes without losing or repeating a measurement; a protective stop
and a silent camera pause it safely; a pose that can no longer be reached is recorded as
failed and skipped."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cell.archive.store import measurements, verify_measurement
from cell.devices.arm import ArmState
from cell.run.engine import RunHooks, RunPaused, recorded_poses
from cell.run.job import events, unfinished_runs
from cell.run.plan import RunPlan
from cell.run.session import RunSession, load_processing
from cell.sim.stagehand import VirtualStagehand
from cell.sim.virtual_cell import build_virtual_cell
from planning.view_plan import PlanSettings

REPO = Path(__file__).resolve().parents[2]
SECTION, STATION = "north-panel-A", ("P1", 700.0)
RUN = [
    "run",
    "--section",
    SECTION,
    "--sim",
    "--yes",
    "--scale",
    "0.1",
    "--seed",
    "4",
    "--station",
    "P1:700",
    "--poses",
    "4",
    "--fill-holes",
    "0",
]


def _cell_run(archive: Path, calibrations: Path, *extra: str) -> subprocess.Popen:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cell",
            *RUN,
            "--archive",
            str(archive),
            "--calibration",
            str(calibrations / "head-calibration.json"),
            *extra,
        ],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _files(archive: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(archive)): p.read_bytes()
        for p in sorted(archive.rglob("*"))
        if p.is_file() and "runs" not in p.parts
    }


def test_a_run_killed_mid_measurement_resumes_without_loss_or_duplicates(
    tmp_path: Path, run_calibrations: Path
) -> None:
    archive = tmp_path / "archive"
    process = _cell_run(archive, run_calibrations)
    deadline = time.monotonic() + 240
    while not (archive.is_dir() and measurements(archive)):
        assert process.poll() is None and time.monotonic() < deadline, process.communicate()
        time.sleep(0.05)
    time.sleep(0.6)  # into the second measurement (about 1.5 s each at this scale)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    before = _files(archive)
    done_before = recorded_poses(archive, unfinished_runs(archive, SECTION)[0].name)
    assert 1 <= len(done_before) < 4, "the kill must land mid-run"

    resumed = _cell_run(archive, run_calibrations, "--resume")
    out, err = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, err
    folders = measurements(archive)
    run_id = next((archive / "runs").iterdir()).name
    done = recorded_poses(archive, run_id)
    assert sorted(done) == [0, 1, 2, 3] and len(folders) == 4  # every pose once, none twice
    assert all(verify_measurement(f)["status"] == "ok" for f in folders)
    after = _files(archive)
    assert all(
        after[name] == content for name, content in before.items() if ".partial" not in name
    )  # nothing rewritten
    assert [e["event"] for e in events(archive / "runs" / run_id)] == [
        "started",
        "resumed",
        "finished",
    ]
    assert "4 measurements, 0 failed" in out and not unfinished_runs(archive, SECTION)


def _session(tmp_path: Path, demo_site) -> tuple[RunSession, object, object]:  # type: ignore[no-untyped-def]
    session = RunSession.start(
        demo_site,
        SECTION,
        tmp_path / "archive",
        None,
        stations=[STATION],
        settings=PlanSettings(max_poses=4),
    )
    devices, truth = build_virtual_cell(demo_site, scale=0.1, seed=4)
    devices.connect()
    return session, devices, truth


def _processing(demo_site, calibrations: Path):  # type: ignore[no-untyped-def]
    return load_processing(
        demo_site, calibrations / "head-calibration.json", None, None, source="virtual"
    )


def _assert_safe(devices) -> None:  # type: ignore[no-untyped-def]
    assert devices.lights.lit() is None and devices.projector._world.projector_frame is None
    assert devices.arm.state() in (ArmState.STOPPED, ArmState.PROTECTIVE_STOP)


def test_a_protective_stop_pauses_the_run_safely_and_resume_finishes_it(
    tmp_path: Path, demo_site, run_calibrations: Path
) -> None:
    session, devices, _ = _session(tmp_path, demo_site)
    devices.arm.inject_fault("protective_stop", on_move=3)  # the third pose's move
    hooks = RunHooks(confirm_platform=lambda name, where: True)
    with pytest.raises(RunPaused, match="auto 3: .*protective stop during the move") as paused:
        session.execute_on(devices, _processing(demo_site, run_calibrations), hooks)
    assert "--resume" in str(paused.value)
    _assert_safe(devices)
    assert sorted(recorded_poses(session.archive, session.plan.run_id)) == [
        0,
        1,
    ]  # the stopped pose wrote nothing
    devices.arm.clear_protective_stop()
    again = RunSession.start(demo_site, SECTION, session.archive, None, resume=True)
    report = again.execute_on(
        devices,
        _processing(demo_site, run_calibrations),
        RunHooks(confirm_platform=lambda name, where: True),
    )
    assert report["measurements"] == 4 and report["failed"] == 0 and report["pending"] == 0
    assert [e["event"] for e in events(session.folder)] == [
        "started",
        "paused",
        "resumed",
        "finished",
    ]


def test_a_camera_that_stops_answering_pauses_the_run_with_lights_and_projector_off(
    tmp_path: Path, demo_site, run_calibrations: Path
) -> None:
    session, devices, _ = _session(tmp_path, demo_site)
    devices.cameras[1].faults.inject(
        "no_answer", on_call=80
    )  # within the second measurement (62 frames each)
    with pytest.raises(RunPaused, match="cam1.*did not answer") as paused:
        session.execute_on(
            devices,
            _processing(demo_site, run_calibrations),
            RunHooks(confirm_platform=lambda name, where: True),
        )
    assert "auto 2" in str(paused.value)
    _assert_safe(devices)
    assert sorted(recorded_poses(session.archive, session.plan.run_id)) == [0]


def test_a_pose_out_of_reach_at_run_time_is_recorded_as_failed_and_skipped(
    tmp_path: Path, demo_site, run_calibrations: Path
) -> None:
    """The second pose's target is moved 3 m back from the wall (as if the plan no longer
    matched where the cell stands): the check before the move refuses it, the run records
    why and goes on."""
    session, devices, _ = _session(tmp_path, demo_site)
    poses = list(session.plan.poses)
    T = np.array(poses[1].T_room_head)
    T[:3, 3] += 3000.0 * demo_site.wall("north").normal
    from dataclasses import replace

    poses[1] = replace(poses[1], T_room_head=T)
    session.plan = replace(session.plan, poses=tuple(poses))
    moves = devices.arm.moves_started
    report = session.execute_on(
        devices,
        _processing(demo_site, run_calibrations),
        RunHooks(confirm_platform=lambda name, where: True),
    )
    assert report["measurements"] == 3 and report["failed"] == 1 and report["ik_failures"] == 1
    assert "out of the arm's reach" in report["failures"]["1"]
    assert devices.arm.moves_started - moves == 3  # the refused pose never reached the arm
    failed = recorded_poses(session.archive, session.plan.run_id)[1]
    assert verify_measurement(failed)["status"] == "failed" and not (failed / "points.ply").exists()
    assert RunPlan.load(session.folder).poses[1].index == 1


def test_without_an_operator_the_run_refuses_to_start(
    tmp_path: Path, run_calibrations: Path
) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "cell",
            "run",
            "--section",
            SECTION,
            "--sim",
            "--archive",
            str(tmp_path),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        stdin=subprocess.DEVNULL,
        timeout=120,
    )
    assert result.returncode == 2 and "--yes" in result.stderr
    assert not (tmp_path / "runs").exists()


def test_a_calibration_of_other_cameras_is_refused_before_anything_moves(
    tmp_path: Path, run_calibrations: Path, capsys
) -> None:
    from cell.cli.main import main

    archive = tmp_path / "archive"
    assert (
        main(
            [
                *RUN[:8],
                "5",
                *RUN[9:],
                "--archive",
                str(archive),
                "--calibration",
                str(run_calibrations / "head-calibration.json"),
            ]
        )
        == 2
    )
    assert "run `cell calibrate head`" in capsys.readouterr().err
    assert not archive.exists()


def test_the_next_lift_height_at_the_same_platform_position_does_not_ask_for_the_platform_again(
    tmp_path: Path, demo_site, run_calibrations: Path
) -> None:
    """P1 at both lift heights: the operator confirms the platform once, and the (virtual)
    platform stands where it stood for both stations, since nobody moved it."""
    session = RunSession.start(
        demo_site,
        SECTION,
        tmp_path / "archive",
        None,
        stations=[("P1", 700.0), ("P1", 1300.0)],
        settings=PlanSettings(max_poses=1),
    )
    devices, _ = build_virtual_cell(demo_site, scale=0.1, seed=4)
    devices.connect()
    asked, platforms = [], []
    hooks = RunHooks(
        confirm_platform=lambda name, where: asked.append(name) or True,
        after_pose=lambda pose, folder, record: platforms.append(
            devices.platform.true_T_room_platform()
        ),
    )
    report = session.execute_on(devices, _processing(demo_site, run_calibrations), hooks)
    assert report["measurements"] == 2 and asked == ["P1"]
    assert np.array_equal(platforms[0], platforms[1])


def test_a_site_with_four_colour_lights_calibrates_and_colours_with_those(
    tmp_path: Path, demo_site, run_calibrations: Path
) -> None:
    """Two lights left out in the site file: colour is calibrated for the other four (8
    camera-light pairs) and a run's points get colour from them."""
    from dataclasses import replace

    from cell.calibrate.colour import calibrate_colour_job
    from cell.measure.capture import settings_for
    from cell.run.measurement import Processing
    from cell.site.model import LightSettings
    from headdriver.calibration.file import HeadCalibration
    from headdriver.scan import Scan

    four = ("head-left", "head-right", "column-upper-left", "column-lower-right")
    site = replace(demo_site, lights=LightSettings(four))
    devices, truth = build_virtual_cell(site, scale=0.1, seed=4)
    devices.connect()
    head = HeadCalibration.load(run_calibrations / "head-calibration.json")
    colour = calibrate_colour_job(
        devices, site, head, section=SECTION, place_chart=VirtualStagehand(truth).place_colour_chart
    )
    VirtualStagehand(truth).remove_artefact(colour.chart)
    assert sorted({p.light for p in colour.pairs}) == sorted(four) and len(colour.pairs) == 8
    session = RunSession.start(
        site,
        SECTION,
        tmp_path / "archive",
        None,
        stations=[STATION],
        settings=PlanSettings(max_poses=1),
    )
    report = session.execute_on(
        devices,
        Processing(head, colour, None, settings_for(site)),
        RunHooks(confirm_platform=lambda n, w: True),
    )
    assert report["measurements"] == 1
    scan = Scan.load_ply(
        next(iter(recorded_poses(session.archive, session.plan.run_id).values())) / "points.ply"
    )
    assert np.isfinite(scan.lab).all(axis=1).mean() > 0.95
