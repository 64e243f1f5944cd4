"""Benchmark: decode and colour one full-resolution measurement, compiled vs plain numpy.

A virtual capture (2 x 3376 x 2704, three exposures, the 16-frame sequence, the ambient
frames and six lights' colour images at each colour exposure) is rendered and written once
to a temporary folder, and a colour calibration is made on a quarter-scale virtual cell. A
fresh process first decodes and colours a small capture (compiled code loaded, as in a
running cell), then loads the whole capture's images into memory (not timed), as a cell
holds a capture it has just taken. It decodes them (HDR, phase filter and triangulation of
both cameras, stereo by default: ``decode_s``) and at once colours the decoded scan as the
cell does (:func:`cell.measure.point_colour.scan_colour`, making the colour frames included):
``colour_first_s`` is that first full-size colour of the process, which pays for touching
its memory for the first time (on this virtual machine about 0.6 s per GB); ``colour_s``
decodes and colours once more and times the colour, as every later measurement of a
running cell pays it. Then it decodes camera-projector only (``decode_projector_s``) and with the
numpy reference of the camera-projector steps (``speedup`` compares those two), times
making the colour frames alone (``colour_images_s``: each light less the ambient frame, and
the chroma windows, docs/decisions/0012) and the numpy reference of per-point colour on a
subsample (``colour_numpy_s_per_mpoint``, seconds per million points;
``colour_agrees_with_numpy``: the subsample's colour is the same). Prints one JSON line:
``{"decode_s", "decode_projector_s", "reference_s", "speedup", "colour_s",
"colour_first_s", "colour_images_s", "colour_numpy_s_per_mpoint", "colour_agrees_with_numpy",
"coloured_fraction", "peak_rss_gb", "colour_peak_rss_gb", "points"}``. Targets (2 cores):
decode_s <= 5 (the default decode, stereo included); colour_s <= 2; peak_rss_gb < 8 (after
decoding: the capture's images in memory plus decoding; ``colour_peak_rss_gb`` after
colouring).

    .venv/bin/python bench/decode.py [--scale 1.0]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from record import publish

REPO = Path(__file__).resolve().parents[1]

CHILD = Path(__file__).with_name("decode_child.py")


def _write_capture(scale: float, out: Path, seed: int) -> Path:
    from cell.measure.capture import CaptureRequest, take_capture
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site
    from headdriver.calibration.file import HeadCalibration

    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=scale, seed=seed)
    with devices:
        _, folder = take_capture(
            devices, site, CaptureRequest("north-panel-A", None, None, out), source="virtual"
        )
    head = truth.head  # the benchmark times decoding, not calibration: use the head as built
    HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector).save(
        out.parent / "head.json"
    )
    return folder


def _write_colour_calibration(out: Path) -> Path:
    """A colour calibration made on a quarter-scale virtual cell (its models hold at any scale)."""
    from cell.calibrate.colour import calibrate_colour_job
    from cell.sim.stagehand import VirtualStagehand
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site
    from headdriver.calibration.file import HeadCalibration

    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=0.25, seed=5)
    head = truth.head
    calibration = HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector)
    with devices:
        colour = calibrate_colour_job(
            devices,
            site,
            calibration,
            section="north-panel-A",
            place_chart=VirtualStagehand(truth).place_colour_chart,
        )
    VirtualStagehand(truth).remove_artefact(colour.chart)
    colour.save(out)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=1.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="scancell-bench-decode-") as tmp:
        folder = _write_capture(args.scale, Path(tmp) / "capture", seed=5)
        warmup = _write_capture(0.1, Path(tmp) / "warmup" / "capture", seed=5)
        colour = _write_colour_calibration(Path(tmp) / "colour.json")
        child = subprocess.run(
            [
                sys.executable,
                str(CHILD),
                str(folder),
                str(Path(tmp) / "head.json"),
                str(warmup),
                str(colour),
            ],
            cwd=REPO,
            capture_output=True,
            text=True,
            check=True,
        )
    result = json.loads(child.stdout.strip().splitlines()[-1])
    result["speedup"] = result["reference_s"] / result["decode_projector_s"]
    name = "decode" if args.scale == 1.0 else f"decode-scale{args.scale:g}"
    publish(
        name,
        {
            "decode_s": round(result["decode_s"], 2),
            "decode_projector_s": round(result["decode_projector_s"], 2),
            "reference_s": round(result["reference_s"], 2),
            "speedup": round(result["speedup"], 1),
            "colour_s": round(result["colour_s"], 2),
            "colour_first_s": round(result["colour_first_s"], 2),
            "colour_images_s": round(result["colour_images_s"], 2),
            "colour_numpy_s_per_mpoint": round(result["colour_numpy_s_per_mpoint"], 2),
            "colour_agrees_with_numpy": result["colour_agrees_with_numpy"],
            "coloured_fraction": round(result["coloured_fraction"], 4),
            "peak_rss_gb": round(result["peak_rss_gb"], 2),
            "colour_peak_rss_gb": round(result["colour_peak_rss_gb"], 2),
            "points": result["points"],
            "scale": args.scale,
        },
        scale=args.scale,
    )


if __name__ == "__main__":
    main()
