"""`cell plan SITE --dry-run`: every section shared among its stations and planned; the quote
adds up; a section that no station covers whole is reported, not hidden."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from cell.campaign import CampaignAssumptions, plan_campaign
from cell.cli import main
from cell.site import load_site
from cell.station_planning import head_field
from planning.kinematics import UR10E_DH, UR10E_LIMITS, ArmKinematics
from planning.view_plan import PlanSettings

REPO = Path(__file__).resolve().parents[2]
KINEMATICS = ArmKinematics(UR10E_DH, UR10E_LIMITS)


@pytest.fixture(scope="module")
def campaign(demo_site) -> dict:
    return plan_campaign(demo_site, KINEMATICS)


def test_the_demo_section_is_covered_by_its_two_lift_heights(campaign) -> None:
    section = campaign["sections"][0]
    assert section["lift_heights_mm"] == [700.0, 1300.0] and len(section["stations"]) == 2
    assert section["planned_coverage"] > 0.999
    for station in section["stations"]:
        assert station["poses"] <= 25 and not station["refused"] and station["neighbour_overlap"] >= 0.25


def test_neighbouring_stations_overlap(campaign) -> None:
    low, high = (s["share_mm"] for s in campaign["sections"][0]["stations"])
    shared = low[3] - high[2]
    assert shared == pytest.approx(PlanSettings().min_overlap * head_field().height_mm, abs=0.1)  # the record rounds to 0.1 mm


def test_the_quote_adds_up(campaign) -> None:
    assumptions = CampaignAssumptions()
    stations = campaign["sections"][0]["stations"]
    assert campaign["measurements"] == sum(s["poses"] for s in stations)
    seconds = sum(s["duration_s"] for s in stations) + assumptions.lift_move_s * 2 + assumptions.platform_move_s
    assert campaign["scanning_hours"] == pytest.approx(seconds / 3600, abs=0.006)
    assert campaign["days"] == pytest.approx(campaign["scanning_hours"] / 8, abs=0.006)
    assert campaign["data_gb"] == pytest.approx(campaign["measurements"] * 12e6 * 40 / 1e9, abs=0.06)


def test_a_gap_no_station_covers_is_reported(tmp_path, capsys) -> None:
    site = tmp_path / "one-height.toml"
    site.write_text((REPO / "sites" / "demo-cabinet.toml").read_text().replace("lift_heights_mm = [700, 1300]", "lift_heights_mm = [700]"))
    campaign = plan_campaign(load_site(site), KINEMATICS)
    assert 0.6 < campaign["sections"][0]["planned_coverage"] < 0.75 and campaign["measurements"] == 25
    assert main(["plan", str(site), "--dry-run"]) == 0
    assert "is in no station's window: add a lift height" in capsys.readouterr().out


def test_cli_prints_one_json_line_and_needs_dry_run(capsys) -> None:
    assert main(["plan", "--dry-run", "--json"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and json.loads(lines[0])["stations"] == 2
    assert main(["plan"]) == 2
    assert "--dry-run" in capsys.readouterr().err
