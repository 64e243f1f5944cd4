"""The few lines an operator reads at the end of `cell demo`, from its report."""

from __future__ import annotations


def summary_lines(report: dict) -> list[str]:
    """A few lines an operator reads at the end of the demo."""
    capture = report["stages"]["capture"]
    lines = [
        f"capture      {capture['capture']}  ({capture['check']['frames']} frames, "
        f"{capture['check']['bytes'] / 1e6:.0f} MB, checksums verified)"
    ]
    for name, camera in capture["check"]["cameras"].items():
        parts = ", ".join(
            f"{e['exposure_ms']:g} ms: B/sigma {e['median_modulation_to_noise']:.0f}, "
            f"{100 * e['saturated_fraction']:.1f}% saturated"
            for e in camera["exposures"]
        )
        lines.append(f"{name}         {parts}")
        lines.append(
            f"             usable pixels: {100 * camera['usable_fraction_any_exposure']:.1f}% with "
            f"HDR, {100 * camera['usable_fraction_best_single']:.1f}% best single exposure"
        )
    calibration = report["stages"]["calibrate_head"]
    lines.insert(
        0,
        f"calibration  {calibration['calibration']}  ({calibration['views']} board views, "
        f"reprojection RMS {calibration['bundle_rms_px']:.3f} px)",
    )
    lines[1:1] = _hand_eye_lines(report["stages"]["calibrate_hand_eye"])
    decoded = report["stages"]["decode"]
    relief = decoded["virtual_cell_relief"]
    lines.append(
        f"scan         {decoded['scan']}  ({decoded['points']} points in "
        f"{decoded['duration_s']:.1f} s)"
    )
    lines.append(
        f"             against the true relief: RMS {1000 * relief['relief_rms_mm']:.0f} um, bias "
        f"{1000 * relief['relief_mean_mm']:.0f} um, {relief['outlier_fraction']:.1e} beyond 0.2 "
        f"mm; after a rigid fit of {1000 * relief['fit_shift_mm']:.0f} um / "
        f"{relief['fit_rotation_deg']:.3f} deg (the head-frame datum): RMS "
        f"{1000 * relief['relief_rms_fitted_mm']:.0f} um"
    )
    colour = report["stages"]["colour_check"]
    lines.append(
        f"colour       held-out CIE 2017 samples {colour['heldout_mean_de2000']:.2f} mean / "
        f"{colour['heldout_max_de2000']:.2f} max dE2000 (camera floor "
        f"{colour['floor_mean_de2000']:.2f}); highlights {colour['specular_mean_de2000']:.2f}; "
        f"overlap consistency {colour['consistency_median_de2000']:.2f}"
    )
    lines.append(
        f"             by finish (highlights / consistency): {_finish_figures(colour)}"
        + (
            f"; at scale {report['scale']:g}, where the chroma window mixes edges"
            if report.get("scale", 1.0) < 1.0
            else ""
        )
    )
    errors = capture["virtual_cell_pose_errors"]
    lines.append(
        f"pose chain   head off its believed pose by {errors['head_in_room_error_mm']:.1f} mm "
        f"(platform {errors['platform_error_mm']:.1f} mm, arm {errors['arm_flange_error_mm']:.2f} "
        f"mm, hand-eye {errors['hand_eye_error_mm']:.2f} mm; the platform's error is common to a "
        "platform position)"
    )
    lines += _run_lines(report) + _align_lines(report)
    lines.append(f"report       {report['report']}  (in {report['duration_s']:.0f} s)")
    return lines


def _run_lines(report: dict) -> list[str]:
    """The section run's lines of the summary."""
    run = report["stages"]["run_section"]
    return [
        f"run          {run['run_id']}: {run['automatic_poses']} automatic + {run['manual_poses']} "
        f"manual poses, {report['measurements']} measurements in {run['duration_s']:.0f} s; "
        f"coverage {100 * report['coverage_auto']:.1f} % after the automatic poses, "
        f"{100 * report['coverage']:.1f} % after the manual ones",
        f"             {report['ik_failures']} IK failures, {report['clearance_violations']} "
        "clearance violations; the head's true clearance at least "
        f"{run['virtual_cell_min_clearance_mm']:.0f} mm ({run['clearance_required_mm']:.0f} mm "
        "required)",
    ]


def _align_lines(report: dict) -> list[str]:
    """The alignment's lines of the summary."""
    align = report["stages"]["align"]
    flagged, left = (sum(s[key] for s in align["stations"]) for key in ("flagged", "left_in_place"))
    return [
        f"alignment    {align['output']}: overlapping measurements "
        f"{1000 * report['rms_before_mm']:.0f} um RMS apart before, "
        f"{1000 * report['rms_after_mm']:.0f} um after "
        f"({1000 * align['rms_after_off_surface_mm']:.0f} off the surface, "
        f"{1000 * align['rms_after_along_surface_mm']:.0f} along it; {align['pairs']} pairs, "
        f"virtual truth, in the frame of the head calibration, {1000 * align['head_datum_mm']:.0f} "
        f"um / {align['head_datum_deg']:.3f} deg off the mechanical head's); {flagged} flagged, "
        f"{left} of them left where the cell put them; in {align['duration_s']:.0f} s",
        f"model        {report['model']['ply']}, {report['model']['e57']}",
    ]


def _hand_eye_lines(hand_eye: dict) -> list[str]:
    """The hand-eye stage's lines of the summary."""
    neighbours = hand_eye["virtual_cell_neighbours"]
    return [
        f"hand-eye     {hand_eye['calibration']}  ({hand_eye['poses']} poses, board spread "
        f"{hand_eye['board_spread_mm']:.2f} mm, reprojection RMS "
        f"{hand_eye['reprojection_rms_px']:.3f} px; against the truth "
        f"{hand_eye['virtual_cell_translation_error_mm']:.2f} mm / "
        f"{hand_eye['virtual_cell_rotation_error_deg']:.3f} deg)",
        "             neighbouring measurements before ICP: "
        f"{neighbours['pre_icp_misalignment_rms_mm']:.2f} mm RMS (nominal hand-eye "
        f"{neighbours['pre_icp_misalignment_nominal_hand_eye_rms_mm']:.2f} mm; the arm alone, with "
        f"the true hand-eye, {neighbours['pre_icp_misalignment_true_hand_eye_rms_mm']:.2f} mm)",
    ]


def _finish_figures(colour: dict) -> str:
    """Each finish's highlight and consistency figures from the colour check, e.g.
    "lacquer 1.38 / 0.59, matte - / 0.42" (- where a finish has no highlight figure)."""
    names = [
        key[len("consistency_") : -len("_median_de2000")]
        for key in colour
        if key.startswith("consistency_")
        and key.endswith("_median_de2000")
        and key != "consistency_median_de2000"
    ]

    def specular(name: str) -> str:
        value = colour.get(f"specular_{name}_mean_de2000")
        return "-" if value is None or value != value else f"{value:.2f}"

    return ", ".join(
        f"{name} {specular(name)} / {colour[f'consistency_{name}_median_de2000']:.2f}"
        for name in names
    )
