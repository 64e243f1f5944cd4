"""Benchmark: decode one full-resolution measurement, compiled decoder vs plain numpy.

A virtual capture (2 x 3376 x 2704, three exposures, the 16-frame sequence) is rendered and
written once to a temporary folder. A fresh process then loads its images into memory (not
timed) and decodes them: HDR, phase filter and triangulation of both cameras, first with the
compiled decoder (after one warm-up on a small capture, as in a running cell): by default
(stereo triangulation, ``decode_s``) and camera-projector only (``decode_projector_s``),
then with the numpy reference of the camera-projector steps (``speedup`` compares those
two). Prints one JSON line:
``{"decode_s", "decode_projector_s", "reference_s", "speedup", "peak_rss_gb", "points"}``.
Targets (2 cores): decode_s <= 5 (the default decode, stereo included); peak_rss_gb < 8 (the
decoding process: images in memory plus decoding).

    .venv/bin/python bench/decode.py [--scale 1.0]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]

CHILD = r"""
import json, resource, sys, time
import numpy as np
from headdriver.calibration import HeadCalibration
from headdriver.capture_io import read_capture
from headdriver.decode import DecodeSettings, _camera_info, decode_capture
from headdriver.decode_reference import decode_hdr_reference, discontinuity_filter_reference, triangulate_reference
from headdriver.patterns import sequence_from_list
from headdriver.sequence_layout import layout_of
folder, calibration_file, warmup = sys.argv[1:4]
calibration = HeadCalibration.load(calibration_file)
decode_capture(read_capture(warmup), calibration)
capture = read_capture(folder)
capture._images = {r.file: capture.image(r.file) for r in capture.frames if r.kind == "fringe"}
for i in range(2):
    calibration.for_sensor(i, capture.metadata["cameras"][i]["width"], capture.metadata["cameras"][i]["height"]).pixel_grid_rays()
started = time.perf_counter()
scan, _ = decode_capture(capture, calibration)
decode_s = time.perf_counter() - started
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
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
print(json.dumps({"decode_s": decode_s, "decode_projector_s": projector_s, "reference_s": reference_s, "peak_rss_gb": peak,
                  "points": len(scan)}))
"""


def _write_capture(scale: float, out: Path, seed: int) -> Path:
    from cell.capture_job import CaptureRequest, take_capture
    from cell.sim.virtual_cell import build_virtual_cell
    from cell.site import load_site
    from headdriver.calibration import HeadCalibration

    site = load_site(REPO / "sites" / "demo-cabinet.toml")
    devices, truth = build_virtual_cell(site, scale=scale, seed=seed)
    devices.connect()
    _, folder = take_capture(devices, site, CaptureRequest("north-panel-A", None, None, out), source="virtual")
    head = truth.head  # the benchmark times decoding, not calibration: use the head as built
    HeadCalibration("virtual-truth", head.cameras, head.T_head_cams, head.projector).save(out.parent / "head.json")
    return folder


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scale", type=float, default=1.0)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="scancell-bench-decode-") as tmp:
        folder = _write_capture(args.scale, Path(tmp) / "capture", seed=5)
        warmup = _write_capture(0.1, Path(tmp) / "warmup" / "capture", seed=5)
        child = subprocess.run([sys.executable, "-c", CHILD, str(folder), str(Path(tmp) / "head.json"), str(warmup)],
                               cwd=REPO, capture_output=True, text=True, check=True)
    result = json.loads(child.stdout.strip().splitlines()[-1])
    result["speedup"] = result["reference_s"] / result["decode_projector_s"]
    print(json.dumps({"decode_s": round(result["decode_s"], 2), "decode_projector_s": round(result["decode_projector_s"], 2),
                      "reference_s": round(result["reference_s"], 2),
                      "speedup": round(result["speedup"], 1), "peak_rss_gb": round(result["peak_rss_gb"], 2),
                      "points": result["points"], "scale": args.scale}))


if __name__ == "__main__":
    main()
