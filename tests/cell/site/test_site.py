"""Site files: the demo loads with the right geometry; bad files name file, field and rule."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from cell.site.parse import load_site
from cell.site.schema import SiteFileError

REPO = Path(__file__).resolve().parents[3]
DEMO = REPO / "sites" / "demo-cabinet.toml"


def test_demo_site_geometry() -> None:
    site = load_site(DEMO)
    wall, section = site.section("north-panel-A")
    assert section.size_mm == (1200.0, 1000.0)
    np.testing.assert_allclose(wall.normal, [0, -1, 0])  # the north wall faces south, into the room
    T = wall.T_room_platform(section.platform_positions[0])
    # the platform stands 1050 mm in front of the wall, opposite the section centre, y towards the
    # wall
    np.testing.assert_allclose(T[:3, 3], [1600.0, 3200.0 - 1050.0, 0.0])
    np.testing.assert_allclose(T[:3, 1], [0, 1, 0])
    corner = wall.T_room_section(section) @ np.array([0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(corner[:3], [1000.0, 3200.0, 700.0])


def _write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "site.toml"
    path.write_text(text)
    return path


def _demo_with(old: str, new: str) -> str:
    text = DEMO.read_text()
    assert old in text
    return text.replace(old, new, 1)


@pytest.mark.parametrize(
    ("old", "new", "field", "words"),
    [
        ("width_mm = 4000", 'width_mm = "wide"', "walls[0].width_mm", "must be a number"),
        ("u_mm = [1000, 2200]", "u_mm = [2200, 1000]", "walls[0].sections[0].u_mm", "start < stop"),
        ("u_axis = [1, 0, 0]", "u_axis = [1, 1, 0]", "walls[0].u_axis", "unit vector"),
        ("schema = 1", "schema = 2", "schema", "must be 1"),
        ("clearance_mm = 150", "clearance_mm = 10", "safety.clearance_mm", "between"),
        ("seed = 7", 'seed = 7\ncolour = "red"', "walls[0].sections[0].colour", "unknown field"),
        (
            "distance_mm = 1050",
            'distance_mm = 1050\n[[walls.sections.platform_positions]]\nname = "P1"\nalong_mm = '
            "100\ndistance_mm = 1000",
            "walls[0].sections[0].platform_positions",
            "repeated: P1",
        ),
        (
            "colour_exposures_ms = [150, 600]",
            "colour_exposure_ms = 150",
            "head.colour_exposure_ms",
            "replaced by colour_exposures_ms",
        ),
        (
            "colour_exposures_ms = [150, 600]",
            "colour_exposures_ms = [600, 150]",
            "head.colour_exposures_ms",
            "shortest first",
        ),
        (
            'colour = ["head-left", "head-right", "column-upper-left", "column-upper-right", '
            '"column-lower-left", "column-lower-right"]',
            'colour = ["head-left", "head-middle", "column-upper-left"]',
            "lights.colour",
            "at least three distinct lights of the cell",
        ),
        (
            'colour = ["head-left", "head-right", "column-upper-left", "column-upper-right", '
            '"column-lower-left", "column-lower-right"]',
            'colour = ["head-left", "head-right"]',
            "lights.colour",
            "at least three",
        ),
        (
            "v_axis = [0, -1, 0]          # south",
            "v_axis = [0, 1, 0]           # north",
            "ceilings[0].v_axis",
            "pointing down",
        ),
        (
            "lift_heights_mm = [1900]",
            "seed = 3",
            "ceilings[0].sections[0].lift_heights_mm",
            "required for a ceiling",
        ),
        (
            "lift_heights_mm = [1900]",
            "lift_heights_mm = [6000]",
            "ceilings[0].sections[0].lift_heights_mm",
            "at most 5500",
        ),
        (
            "floor_mm = [2000, 1000]",
            "along_mm = 100",
            "ceilings[0].sections[0].platform_positions[0].floor_mm",
            "missing",
        ),
    ],
)
def test_bad_field_is_named(tmp_path: Path, old: str, new: str, field: str, words: str) -> None:
    path = _write(tmp_path, _demo_with(old, new))
    with pytest.raises(SiteFileError) as error:
        load_site(path)
    message = str(error.value)
    assert str(path) in message and field in message and words in message, message


def test_missing_field_and_syntax_and_file(tmp_path: Path) -> None:
    with pytest.raises(SiteFileError, match=r"walls\[0\]\.height_mm: is missing"):
        load_site(_write(tmp_path, _demo_with("height_mm = 3400\n", "")))
    with pytest.raises(SiteFileError, match="not valid TOML"):
        load_site(_write(tmp_path, "schema = = 1"))
    with pytest.raises(SiteFileError, match="does not exist"):
        load_site(tmp_path / "nowhere.toml")


def test_unknown_section_lists_the_known_ones() -> None:
    with pytest.raises(KeyError, match="north-panel-A"):
        load_site(DEMO).section("south-door")


def test_the_sites_colour_lights_reach_every_measurement(tmp_path: Path) -> None:
    """A site that leaves two lights out: its lights in the design's order, and the
    measurement settings of runs and captures take colour under those only."""
    from cell.calibrate.colour import colour_settings
    from cell.measure.capture import settings_for

    site = load_site(
        _write(
            tmp_path,
            _demo_with(
                'colour = ["head-left", "head-right", "column-upper-left", "column-upper-right", '
                '"column-lower-left", "column-lower-right"]',
                'colour = ["column-lower-right", "head-left", "head-right", "column-upper-left"]',
            ),
        )
    )
    assert site.lights.colour == (
        "head-left",
        "head-right",
        "column-upper-left",
        "column-lower-right",
    )
    assert (
        settings_for(site).colour_lights
        == colour_settings(site).colour_lights
        == site.lights.colour
    )
