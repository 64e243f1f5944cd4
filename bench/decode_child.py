"""The timed part of bench/decode.py, in a process of its own so that its peak memory is its
own: decode a capture (stereo, then camera-projector only, then the numpy reference), colour it,
and check the compiled colour against the numpy reference on a subsample. Prints one JSON line.

Usage: decode_child.py CAPTURE HEAD_CALIBRATION WARMUP_CAPTURE COLOUR_CALIBRATION
"""

import json
import resource
import sys
import time

import numpy as np

from cell.measure.lights import lights_in_head
from cell.measure.point_colour import capture_colour_images, scan_colour
from headdriver.calibration.file import HeadCalibration
from headdriver.capture_io import read_capture
from headdriver.decoding.decode import DecodeSettings, _camera_info, decode_capture
from headdriver.decoding.decode_reference import (
    decode_hdr_reference,
    discontinuity_filter_reference,
    triangulate_reference,
)
from headdriver.head_design import NOMINAL_HEAD
from headdriver.patterns import sequence_from_list
from headdriver.sequence_layout import layout_of
from scancolour.calibration_file import ColourCalibration
from scancolour.lighting import mirror_angle_deg, relative_irradiance
from scancolour.point_colour_reference import point_colour


def main() -> None:
    folder, calibration_file, warmup, colour_file = sys.argv[1:5]
    calibration = HeadCalibration.load(calibration_file)
    colour_calibration = ColourCalibration.load(colour_file)
    warm = read_capture(warmup)
    warm_scan, _ = decode_capture(warm, calibration)
    scan_colour(
        warm,
        warm_scan,
        colour_calibration,
        calibration,
        lights_in_head(
            np.asarray(warm.metadata["pose"]["T_base_flange_reported"]),
            NOMINAL_HEAD.T_flange_head(),
        ),
    )  # compiled code loaded, as in a running cell
    capture = read_capture(folder)
    capture._images = {
        r.file: capture.image(r.file) for r in capture.frames
    }  # the whole capture in memory, as just taken
    lights = lights_in_head(
        np.asarray(capture.metadata["pose"]["T_base_flange_reported"]), NOMINAL_HEAD.T_flange_head()
    )
    for i in range(2):
        calibration.for_sensor(
            i, capture.metadata["cameras"][i]["width"], capture.metadata["cameras"][i]["height"]
        ).pixel_grid_rays()
    started = time.perf_counter()
    scan, _ = decode_capture(capture, calibration)
    decode_s = time.perf_counter() - started
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    started = (
        time.perf_counter()
    )  # colour right after decoding, as the cell measures: the process's first full-size colour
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
        stack = np.stack(
            [
                np.stack(
                    [
                        capture.image(r.file)
                        for r in sorted(
                            capture.select(camera=name, kind="fringe", exposure_ms=e),
                            key=lambda r: r.pattern_index,
                        )
                    ]
                )
                for e in capture.metadata["exposures_ms"]
            ]
        )
        position = decode_hdr_reference(
            stack,
            layout,
            projector_length=calibration.projector.width,
            edge_margin=settings.edge_margin_px,
            black_level=info.black_level_dn,
            saturation_dn=(1 << info.bit_depth) - 1,
            shot_dn=1 / info.electrons_per_dn,
            read_dn=info.read_noise_e / info.electrons_per_dn,
            min_ratio=settings.min_modulation_to_noise,
        )[0]
        del stack
        valid = discontinuity_filter_reference(
            position,
            settings.filter_threshold_rad * layout.period_px / (2 * np.pi),
            settings.filter_max_differing,
        )
        points = triangulate_reference(
            position,
            valid,
            calibration.for_sensor(i, info.width, info.height),
            calibration.T_head_cams[i],
            calibration.projector,
        )
        points = points[np.isfinite(points[..., 2])]
    reference_s = time.perf_counter() - started
    started = time.perf_counter()
    images = capture_colour_images(capture)
    colour_images_s = time.perf_counter() - started
    rows = np.flatnonzero(scan.camera == 0)[:: max(1, len(scan) // 200_000)]
    name = capture.metadata["cameras"][0]["name"]
    pairs = [p for p in colour_calibration.pairs if p.camera == name]
    by_light = images[0]
    started = time.perf_counter()
    points = scan.points[rows].astype(np.float64)
    normals = scan.normals[rows].astype(np.float64)
    missing = ~np.isfinite(normals).all(
        axis=1
    )  # unknown normal: towards the head's origin, as the kernel does
    normals[missing] = -points[missing] / np.linalg.norm(points[missing], axis=1, keepdims=True)
    centre = calibration.T_head_cams[0][:3, 3]
    measured = [by_light[p.light].rgb_at(scan.pixel[rows]) for p in pairs]
    reference = point_colour(
        np.stack([m[0] for m in measured], axis=1),
        np.stack([m[1] for m in measured], axis=1),
        np.stack([relative_irradiance(points, normals, lights[p.light]) for p in pairs], axis=1),
        np.stack(
            [mirror_angle_deg(points, normals, centre, lights[p.light]) for p in pairs], axis=1
        ),
        [p.chart_irradiance for p in pairs],
        [p.model for p in pairs],
        illuminant_xy=pairs[0].model.illuminant_xy,
    )
    colour_numpy_s_per_mpoint = (time.perf_counter() - started) / len(rows) * 1e6
    fast = colour.lab[rows]
    agree = bool(
        np.array_equal(reference.images, colour.images[rows])
        and np.allclose(reference.lab, fast, atol=1e-4, rtol=0, equal_nan=True)
    )
    print(
        json.dumps(
            {
                "decode_s": decode_s,
                "decode_projector_s": projector_s,
                "reference_s": reference_s,
                "peak_rss_gb": peak,
                "points": len(scan),
                "colour_s": colour_s,
                "colour_first_s": colour_first_s,
                "colour_images_s": colour_images_s,
                "colour_numpy_s_per_mpoint": colour_numpy_s_per_mpoint,
                "colour_agrees_with_numpy": agree,
                "coloured_fraction": float(np.isfinite(colour.lab).all(axis=1).mean()),
                "colour_peak_rss_gb": colour_peak,
            }
        )
    )


if __name__ == "__main__":
    main()
