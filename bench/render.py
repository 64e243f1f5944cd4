"""Benchmark: time to render one whole measurement on the virtual cell.

One measurement = both cameras, the 16-frame pattern sequence at three exposures and six
colour images (108 frames), from a fresh virtual cell, nothing written to disk. Measured at
full resolution (3376 x 2704) and at the test scale, in the same run. Prints one JSON line:
``{"render_full_s": ..., "render_test_s": ..., ...}``. Targets (2 cores): full < 60 s,
test scale < 3 s.

    .venv/bin/python bench/render.py [--skip-full]
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from cell.measure.acquire import MeasurementSettings, acquire
from cell.pose.positioning import Station, face_spot, set_up
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.parse import load_site

from record import publish

TEST_SCALE = 0.2
SITE = Path(__file__).resolve().parents[1] / "sites" / "demo-cabinet.toml"


def render_once(scale: float) -> dict[str, float]:
    site = load_site(SITE)
    station = Station.first_of(site, "north-panel-A")
    devices, _ = build_virtual_cell(site, scale=scale)
    with devices:
        set_up(devices, station)
        width, height = station.section.size_mm
        face_spot(devices, station, width / 2, height / 2)
        started = time.perf_counter()
        capture = acquire(devices, MeasurementSettings())
        elapsed = time.perf_counter() - started
    return {"seconds": elapsed, "frames": len(capture.frames)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-full", action="store_true", help="only the test scale")
    args = parser.parse_args()
    render_once(TEST_SCALE)  # warm-up: loads the compiled kernels once, as a running cell has
    test = render_once(TEST_SCALE)
    result = {
        "render_test_s": round(test["seconds"], 2),
        "test_scale": TEST_SCALE,
        "frames": test["frames"],
    }
    if not args.skip_full:
        result["render_full_s"] = round(render_once(1.0)["seconds"], 2)
    publish(
        "render" if not args.skip_full else "render_test_scale",
        result,
        scale=TEST_SCALE if args.skip_full else 1.0,
    )


if __name__ == "__main__":
    main()
