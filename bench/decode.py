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

CHILD = r"""
import json, resource, sys, time
import numpy as np
from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import read_capture
from headdriver.decoding.decode import DecodeSettings, _camera_info, decode_capture
from headdriver.decoding.decode_reference import decode_hdr_reference, discontinuity_filter_reference, triangulate_reference
from headdriver.patterns import sequence_from_list
from headdriver.sequence_layout import layout_of
folder, calibration_file, warmup, colour_file = sys.argv[1:5]
from cell.measure.lights import lights_in_head
from cell.measure.point_colour import capture_colour_images, scan_colour
from headdriver.head_design import NOMINAL_HEAD
from scancolour.calibration_file import ColourCalibration
from scancolour.lighting import mirror_angle_deg, relative_irradiance
from scancolour.point_colour_reference import point_colour
calibration = HeadCalibration.load(calibration_file)
colour_calibration = ColourCalibration.load(colour_file)
warm = read_capture(warmup)
warm_scan, _ = decode_capture(warm, calibration)
scan_colour(warm, warm_scan, colour_calibration, calibration, lights_in_head(np.asarray(warm.metadata["pose"]["T_base_flange_reported"]),
            NOMINAL_HEAD.T_flange_head()))  # compiled code loaded, as in a running cell
capture = read_capture(folder)
capture._images = {r.file: capture.image(r.file) for r in capture.frames}  # the whole capture in memory, as just taken
lights = lights_in_head(np.asarray(capture.metadata["pose"]["T_base_flange_reported"]), NOMINAL_HEAD.T_flange_head())
for i in range(2):
    calibration.for_sensor(i, capture.metadata["cameras"][i]["width"], capture.metadata["cameras"][i]["height"]).pixel_grid_rays()
started = time.perf_counter()
scan, _ = decode_capture(capture, calibration)
decode_s = time.perf_counter() - started
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
started = time.perf_counter()  # colour right after decoding, as the cell measures: the process's first full-size colour
colour = scan_colour(capture, scan, colour_calibration, calibration, lights)
colour_first_s = time.perf_counter() - started
del colour
scan, _ = decode_capture(capture, calibration)  # the next measurement of a running cell
started = time.perf_counter()
colour = scan_colour(capture, scan, colour_calibration, calibration, lights)
colour_s = time.perf_counter() - started
colour_peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
started = time.perf_counter()
decode_capture(capture, calibration, DecodeSettings(triangulation="projector"))
projector_s = time.perf_counter() - started
frames = sequence_from_list(capture.metadata["sequence"])
layout, settings = layout_of(frames), DecodeSettings()
started = time.perf_counter()
for i, name in enumerate(c["name"] for c in capture.metadata["cameras"]):
    info = _camera_info(capture, name)
    stack = np.stack([np.stack([capture.image(r.file) for r in sorted(capture.select(camera=name, kind="fringe", exposure_ms=e), key=lambda r: r.pattern_index)]) for e in capture.metadata["exposures_ms"]])
    position = decode_hdr_reference(stack, layout, projector_length=calibration.projector.width, edge_margin=settings.edge_margin_px,
        black_level=info.black_level_dn, saturation_dn=(1 << info.bit_depth) - 1, shot_dn=1 / info.electrons_per_dn,
        read_dn=info.read_noise_e / info.electrons_per_dn, min_ratio=settings.min_modulation_to_noise)[0]
    del stack
    valid = discontinuity_filter_reference(position, settings.filter_threshold_rad * layout.period_px / (2 * np.pi), settings.filter_max_differing)
    points = triangulate_reference(position, valid, calibration.for_sensor(i, info.width, info.height), calibration.T_head_cams[i], calibration.projector)
    points = points[np.isfinite(points[..., 2])]
reference_s = time.perf_counter() - started
started = time.perf_counter()
images = capture_colour_images(capture)
colour_images_s = time.perf_counter() - started
rows = np.flatnonzero(scan.camera == 0)[::max(1, len(scan) // 200_000)]
name = capture.metadata["cameras"][0]["name"]
pairs = [p for p in colour_calibration.pairs if p.camera == name]
by_light = images[0]
started = time.perf_counter()
points = scan.points[rows].astype(np.float64)
normals = scan.normals[rows].astype(np.float64)
missing = ~np.isfinite(normals).all(axis=1)  # unknown normal: towards the head's origin, as the kernel does
normals[missing] = -points[missing] / np.linalg.norm(points[missing], axis=1, keepdims=True)
centre = calibration.T_head_cams[0][:3, 3]
measured = [by_light[p.light].rgb_at(scan.pixel[rows]) for p in pairs]
reference = point_colour(np.stack([m[0] for m in measured], axis=1), np.stack([m[1] for m in measured], axis=1),
                         np.stack([relative_irradiance(points, normals, lights[p.light]) for p in pairs], axis=1),
                         np.stack([mirror_angle_deg(points, normals, centre, lights[p.light]) for p in pairs], axis=1),
                         [p.chart_irradiance for p in pairs], [p.model for p in pairs], illuminant_xy=pairs[0].model.illuminant_xy)
colour_numpy_s_per_mpoint = (time.perf_counter() - started) / len(rows) * 1e6
fast = colour.lab[rows]
agree = bool(np.array_equal(reference.images, colour.images[rows]) and np.allclose(reference.lab, fast, atol=1e-4, rtol=0, equal_nan=True))
print(json.dumps({"decode_s": decode_s, "decode_projector_s": projector_s, "reference_s": reference_s, "peak_rss_gb": peak,
                  "points": len(scan), "colour_s": colour_s, "colour_first_s": colour_first_s, "colour_images_s": colour_images_s,
                  "colour_numpy_s_per_mpoint": colour_numpy_s_per_mpoint, "colour_agrees_with_numpy": agree,
                  "coloured_fraction": float(np.isfinite(colour.lab).all(axis=1).mean()), "colour_peak_rss_gb": colour_peak}))
"""


def _write_capture(scale: float, out: Path, seed: int) -> Path:
    from cell.measure.capture import CaptureRequest, take_capture
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site.parse import load_site
    from headdriver.calibration.file import HeadCalibration

    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=scale, seed=seed)
    devices.connect()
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
    devices.connect()
    head = truth.head
    calibration = HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector)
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
                "-c",
                CHILD,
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
