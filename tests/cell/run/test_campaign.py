"""`cell plan SITE --dry-run`: every section shared among its stations and planned; the quote
adds up; a section that no station covers whole is reported, not hidden."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cell.cli.main import main
from cell.pose.stations import head_field
from cell.run.campaign import CampaignAssumptions, plan_campaign
from cell.site.parse import load_site
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics
from planning.view_plan import PlanSettings

REPO = Path(__file__).resolve().parents[3]
KINEMATICS = ArmKinematics(UR10E_DH, UR10E_LIMITS)


@pytest.fixture(scope="module")
def campaign(demo_site) -> dict:
    return plan_campaign(demo_site, KINEMATICS)


def test_the_demo_section_is_covered_by_its_two_lift_heights(campaign) -> None:
    section = campaign["sections"][0]
    assert section["lift_heights_mm"] == [700.0, 1300.0] and len(section["stations"]) == 2
    assert section["planned_coverage"] > 0.999
    for station in section["stations"]:
        assert (
            station["poses"] <= 25
            and not station["refused"]
            and station["neighbour_overlap"] >= 0.25
        )


def test_the_ceiling_section_is_planned_from_its_two_floor_positions(campaign) -> None:
    """Scanned looking up from the extended lift; its two platform positions split it across
    the room (where their reach differs), each station's poses checked."""
    ceiling = next(s for s in campaign["sections"] if s["wall"] == "ceiling")
    assert [s["platform_position"] for s in ceiling["stations"]] == ["C1", "C2"]
    assert ceiling["planned_coverage"] > 0.9
    first, second = (s["share_mm"] for s in ceiling["stations"])
    assert first[0] == second[0] == 0.0 and first[1] == second[1] == 1200.0  # split across v, not u
    assert all(s["poses"] >= 20 and s["neighbour_overlap"] >= 0.25 for s in ceiling["stations"])


def test_neighbouring_stations_overlap(campaign) -> None:
    low, high = (s["share_mm"] for s in campaign["sections"][0]["stations"])
    shared = low[3] - high[2]
    assert shared == pytest.approx(
        PlanSettings().min_overlap * head_field().height_mm, abs=0.1
    )  # the record rounds to 0.1 mm


def test_the_quote_adds_up(campaign) -> None:
    assumptions = CampaignAssumptions()
    stations = campaign["sections"][0]["stations"]
    assert campaign["measurements"] == sum(
        s["poses"] for section in campaign["sections"] for s in section["stations"]
    )
    assert len(stations) == 2
    all_stations = [s for section in campaign["sections"] for s in section["stations"]]
    seconds = (
        sum(s["duration_s"] for s in all_stations)
        + assumptions.lift_move_s * len(all_stations)
        + assumptions.platform_move_s * 3
    )
    assert campaign["scanning_hours"] == pytest.approx(seconds / 3600, abs=0.006)
    assert campaign["days"] == pytest.approx(campaign["scanning_hours"] / 8, abs=0.006)
    assert campaign["data_gb"] == pytest.approx(
        campaign["measurements"] * 12e6 * 40 / 1e9, abs=0.06
    )


def test_a_gap_no_station_covers_is_reported(tmp_path, capsys) -> None:
    site = tmp_path / "one-height.toml"
    site.write_text(
        (REPO / "sites" / "demo-cabinet.toml")
        .read_text()
        .replace("lift_heights_mm = [700, 1300]", "lift_heights_mm = [700]")
    )
    campaign = plan_campaign(load_site(site), KINEMATICS)
    assert (
        0.6 < campaign["sections"][0]["planned_coverage"] < 0.75
        and len(campaign["sections"][0]["stations"]) == 1
    )
    assert main(["plan", str(site), "--dry-run"]) == 0
    assert "is in no station's window: add a lift height" in capsys.readouterr().out


def test_cli_prints_one_json_line_and_needs_dry_run(capsys) -> None:
    assert main(["plan", "--dry-run", "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["stations"] == 4
    assert main(["plan"]) == 2
    assert "--dry-run" in capsys.readouterr().err


def test_a_platform_position_out_of_reach_is_reported_and_the_rest_planned(tmp_path) -> None:
    site = tmp_path / "far.toml"
    far = (
        "distance_mm = 1050             # wall plane to the arm base axis\n\n"
        '[[walls.sections.platform_positions]]\nname = "P9"\nalong_mm = 3900\ndistance_mm = 2900'
    )
    text = (REPO / "sites" / "demo-cabinet.toml").read_text()
    assert "distance_mm = 1050" in text
    site.write_text(
        text.replace(
            text[
                text.index("distance_mm = 1050") : text.index(
                    "\n", text.index("distance_mm = 1050")
                )
            ],
            far,
            1,
        )
    )
    campaign = plan_campaign(load_site(site), KINEMATICS)
    stations = campaign["sections"][0]["stations"]
    unreachable = [s for s in stations if "unreachable" in s]
    assert {s["platform_position"] for s in unreachable} == {"P9"} and len(unreachable) == 2
    assert campaign["sections"][0]["planned_coverage"] > 0.999  # P1 still covers the section
