"""Physics of the virtual cell's renderer, checked against ground truth computed here.

Every expected value below is derived in this file from first principles (ray-plane
intersection, pinhole + Brown-Conrady projection, box pixels convolved with a Gaussian,
inverse-square irradiance, Lambertian response, photon-transfer statistics, ray marching
over the section's exact height function), never by calling the renderer's own code path.
Scenes are seeded; camera scale 0.15 keeps the whole file to a few tens of seconds.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from scipy.special import ndtr

from cell.design import NOMINAL_CELL
from cell.devices.bundle import CellDevices
from cell.pose.positioning import Station, face_spot, set_up
from cell.sim.artefacts import Plate, flat_pigment
from cell.sim.render.projection import CAMERA_PSF_PX, FrameRadiance
from cell.sim.render.radiometry import camera_sensitivities
from cell.sim.render.sensor import SensorModel
from cell.sim.render.sources import PROJECTOR_E_PER_MS, projector_source
from cell.sim.truth import SimTruth
from cell.sim.virtual_cell import build_virtual_cell
from cell.site.parse import load_site
from headdriver.camera_model import CameraModel
from headdriver.head_design import NOMINAL_HEAD
from headdriver.patterns import SequenceSpec, standard_sequence

SITE = Path(__file__).resolve().parents[4] / "sites" / "demo-cabinet.toml"
SECTION = "north-panel-A"
CENTRE_UV_MM = (600.0, 500.0)  # section centre: the pilaster's middle rosette (15 mm boss)
SCALE = 0.15
SEED = 11
PROJECTOR_SIZE = (NOMINAL_HEAD.projector_width_px, NOMINAL_HEAD.projector_height_px)
SEQUENCE = standard_sequence(SequenceSpec(), PROJECTOR_SIZE)  # 6 phase, 8 code, white, black
PHASE = [i for i, f in enumerate(SEQUENCE) if f.kind == "phase"]
FINEST_CODE = [i for i, f in enumerate(SEQUENCE) if f.kind == "gray"][
    -2:
]  # sharpest edges: defocus shows
WHITE = next(i for i, f in enumerate(SEQUENCE) if f.kind == "white")
PLATE_DISTANCE_MM = 500.0
GREY = 0.18
BAYER = NOMINAL_HEAD.camera_bayer_pattern


@dataclass
class Cell:
    devices: CellDevices
    truth: SimTruth


def _cell(seed: int, scale: float, *, distance_mm: float = 500.0) -> Cell:
    """A connected virtual cell at the section's first station, head facing its centre."""
    site = load_site(SITE)
    station = Station.first_of(site, SECTION)
    devices, truth = build_virtual_cell(site, scale=scale, seed=seed)
    devices.connect()
    set_up(devices, station)
    face_spot(devices, station, *CENTRE_UV_MM, distance_mm=distance_mm)
    devices.projector.load_sequence([f.render(*PROJECTOR_SIZE) for f in SEQUENCE])
    return Cell(devices, truth)


@pytest.fixture(scope="module")
def section_cell() -> Cell:
    """The head 500 mm from the section centre: rosette, gilt pilaster, lacquer panels."""
    return _cell(SEED, SCALE)


@pytest.fixture(scope="module")
def plate_cell() -> tuple[Cell, Plate]:
    """A matte 18 % grey plate 500 mm along the head axis, tilted 12 deg, filling the view
    (the head stands 600 mm from the wall so that the plate is well clear of it)."""
    cell = _cell(SEED, SCALE, distance_mm=600.0)
    T_head_plate = np.eye(4)
    T_head_plate[:3, :3] = Rotation.from_rotvec(
        np.radians(12.0) * np.array([0.6, 0.8, 0.0])
    ).as_matrix()
    T_head_plate[:3, 3] = (10.0, -5.0, PLATE_DISTANCE_MM)
    plate = Plate(
        "grey-plate",
        cell.truth.rig_pose().T_room_head @ T_head_plate,
        (-400.0, -400.0),
        (800.0, 800.0),
        10.0,
    )
    plate.pigments = (flat_pigment("grey", GREY),)
    cell.truth.room.place(plate)
    return cell, plate


# --- independent ground truth -------------------------------------------------------------


def true_camera(truth: SimTruth, index: int) -> tuple[CameraModel, np.ndarray]:
    """The true camera model at the cell's scale and its true ``T_room_cam`` (4, 4)."""
    T_room_cam = truth.rig_pose().T_room_head @ truth.head.T_head_cams[index]
    return truth.head.cameras[index].scaled(truth.scale), T_room_cam


def bayer_channel(shape: tuple[int, int]) -> np.ndarray:
    """(h, w) channel index (0 R, 1 G, 2 B) of every pixel of the RGGB mosaic."""
    cell = np.array([["RGB".index(c) for c in BAYER[:2]], ["RGB".index(c) for c in BAYER[2:]]])
    y, x = np.indices(shape)
    return cell[y % 2, x % 2]


def projector_response(reflectances: np.ndarray) -> np.ndarray:
    """(3, k) camera responses of reflectances (k, 81) under the projector's LED, relative
    to an 18 % grey Lambertian in the green channel (the sim's reference level)."""
    spd, sens = projector_source().spectrum, camera_sensitivities()
    return np.einsum("l,cl,kl->ck", spd, sens, reflectances) / (GREY * np.sum(spd * sens[1]))


@dataclass
class PlateGeometry:
    """Per camera pixel (row-major): ray-plane intersection (n, 3) room, projector pixel
    (n, 2), projector depth (n,), whether the face is met; the face's room normal (3,)."""

    points: np.ndarray
    projector_px: np.ndarray
    depth_mm: np.ndarray
    on_plate: np.ndarray
    normal: np.ndarray


def plate_geometry(truth: SimTruth, plate: Plate, camera_index: int) -> PlateGeometry:
    """Intersections of every pixel's true ray with the plate's face towards the camera."""
    camera, T_room_cam = true_camera(truth, camera_index)
    y, x = np.indices((camera.height, camera.width))
    d_room = (
        camera.rays(np.stack([x.ravel(), y.ravel()], axis=1).astype(np.float64))
        @ T_room_cam[:3, :3].T
    )
    origin = T_room_cam[:3, 3]
    facing_low = (
        plate.to_local(origin[None])[0, 2] < plate.low[2]
    )  # the box's face towards the camera
    z_face = plate.low[2] if facing_low else plate.high[2]
    normal = plate.T[:3, 2] * (-1.0 if facing_low else 1.0)
    p0 = plate.T[:3, :3] @ np.array([0.0, 0.0, z_face]) + plate.T[:3, 3]
    t = ((p0 - origin) @ normal) / (d_room @ normal)
    points = origin + t[:, None] * d_room
    local = plate.to_local(points)
    on_plate = (t > 0) & np.all(
        (local[:, :2] > plate.low[:2] + 1.0) & (local[:, :2] < plate.high[:2] - 1.0), axis=1
    )
    T_head_room = np.linalg.inv(truth.rig_pose().T_room_head)
    in_head = points @ T_head_room[:3, :3].T + T_head_room[:3, 3]
    return PlateGeometry(
        points, truth.head.projector.project(in_head), in_head[:, 2], on_plate, normal
    )


def box_gaussian_radiance(
    profile_u8: np.ndarray, u_px: np.ndarray, sigma_px: np.ndarray, gamma: float, black: float
) -> np.ndarray:
    """Radiance at projector coordinates ``u_px`` (n,) of a stripe profile (width,) uint8 whose
    pixels j are boxes [j - 0.5, j + 0.5] of ``black + (1 - black) (value / 255)^gamma``,
    blurred by a Gaussian of ``sigma_px`` (n,): an explicit sum over pixels (0 outside)."""
    emitted = black + (1.0 - black) * (profile_u8.astype(np.float64) / 255.0) ** gamma
    reach = int(np.ceil(8 * sigma_px.max())) + 2
    j = np.floor(u_px)[:, None].astype(int) + np.arange(-reach, reach + 1)[None, :]
    weight = ndtr((u_px[:, None] - j + 0.5) / sigma_px[:, None]) - ndtr(
        (u_px[:, None] - j - 0.5) / sigma_px[:, None]
    )
    inside = (j >= 0) & (j < profile_u8.size)
    return np.sum(
        np.where(inside, emitted[np.clip(j, 0, profile_u8.size - 1)] * weight, 0.0), axis=1
    )


def projector_irradiance_e_per_ms(
    truth: SimTruth, points: np.ndarray, normal: np.ndarray
) -> np.ndarray:
    """Electrons per ms (n,) an 18 % grey Lambertian at ``points`` (n, 3) with ``normal`` (3,)
    would give in green under the full-white projector: reference level at 500 mm on axis,
    inverse square, cos of incidence, cos^4 fall-off off the projector's axis."""
    T = truth.rig_pose().T_room_head
    centre, axis = T[:3, 3], T[:3, 2]
    to_light = centre - points
    distance = np.linalg.norm(to_light, axis=1)
    to_light /= distance[:, None]
    cos_incidence = to_light @ normal
    cos_emission = -(to_light @ axis)
    return PROJECTOR_E_PER_MS * (500.0 / distance) ** 2 * cos_incidence * cos_emission**4


def six_step_modulation(frames: np.ndarray) -> np.ndarray:
    """B (...) of N phase-shifted frames (N, ...): 2/N |sum I_n exp(i 2 pi n / N)|."""
    n = frames.shape[0]
    delta = 2 * np.pi * np.arange(n) / n
    s = np.tensordot(np.sin(delta), frames, axes=1)
    c = np.tensordot(np.cos(delta), frames, axes=1)
    return 2.0 / n * np.hypot(s, c)


def capture(cell: Cell, frame: int | None, exposure_ms: float, camera: int = 0) -> np.ndarray:
    if frame is None:
        cell.devices.projector.off()
    else:
        cell.devices.projector.show(frame)
    return cell.devices.cameras[camera].capture(exposure_ms)


# --- tests ----------------------------------------------------------------------------------


def test_fringe_on_known_plane_matches_analytic_intensity(plate_cell: tuple[Cell, Plate]) -> None:
    """Noise-free projector signal on a matte plane = projector radiance (gamma, black level,
    box pixels convolved with the depth-dependent defocus Gaussian) x irradiance (inverse
    square, cos incidence, cos^4 off-axis) x Lambertian response of the pigment in the
    pixel's Bayer channel; and the rendered surface points are the ray-plane intersections."""
    cell, plate = plate_cell
    truth = cell.truth
    view = truth.views()[0]
    geometry = plate_geometry(truth, plate, 0)
    u, v = geometry.projector_px[:, 0], geometry.projector_px[:, 1]
    usable = (
        geometry.on_plate
        & (u > 4)
        & (u < PROJECTOR_SIZE[0] - 5)
        & (v > 4)
        & (v < PROJECTOR_SIZE[1] - 5)
    )
    rows = np.random.default_rng(1).choice(np.flatnonzero(usable), 4000, replace=False)
    assert usable.mean() > 0.5, "the plate should fill most of the view"

    # points: the renderer's exact surface points are the ray-plane intersections
    np.testing.assert_array_equal(view.hits.surface[rows] >= 0, True)
    point_error = np.linalg.norm(view.hits.points[rows] - geometry.points[rows], axis=1)
    print(f"point error max {point_error.max():.2e} mm")
    assert point_error.max() < 1e-4, (
        f"surface points off the true ray-plane intersection by {point_error.max():.2e} mm"
    )
    on_plane = (view.hits.points[rows] - geometry.points[rows]) @ geometry.normal
    assert np.abs(on_plane).max() < 1e-6, (
        f"surface points off the plane by {np.abs(on_plane).max():.2e} mm"
    )

    # full-white level: irradiance x Lambertian response of the flat 18 % pigment
    channel = bayer_channel(view.shape).ravel()[rows]
    response = projector_response(np.full((1, 81), GREY))[:, 0]
    white = (
        projector_irradiance_e_per_ms(truth, geometry.points[rows], geometry.normal)
        * response[channel]
    )
    rendered_white = view.projector_e_per_ms.ravel()[rows]
    white_error = np.abs(rendered_white / white - 1)
    assert white_error.max() < 1e-4, (
        f"full-white signal off by up to {white_error.max():.2e} (relative)"
    )

    optics = truth.head.projector_optics
    depth = geometry.depth_mm[rows]
    defocus = optics.base_sigma_px + optics.coc_px_per_inv_mm * np.abs(
        1.0 / depth - 1.0 / optics.focus_mm
    )
    assert defocus.max() - defocus.min() > 0.2, "the tilted plate should span a range of defocus"
    # the camera's own PSF (pixel area and lens), carried into projector columns by the plane's
    # mapping
    u_map = geometry.projector_px[:, 0].reshape(view.shape)
    du_dy, du_dx = np.gradient(u_map)
    sigma = np.hypot(defocus, CAMERA_PSF_PX * np.hypot(du_dx, du_dy).ravel()[rows])
    for index in (PHASE[0], PHASE[1], *FINEST_CODE):
        image = SEQUENCE[index].render(*PROJECTOR_SIZE)
        radiance = box_gaussian_radiance(
            image[0], u[rows], sigma, optics.gamma, optics.black_fraction
        )
        expected = white * radiance
        rendered = (
            view.projector_e_per_ms.ravel()[rows]
            * FrameRadiance(image, optics).sample_table(view.projection).ravel()[rows]
        )
        error = np.abs(rendered - expected) / white  # relative to the pixel's full-white signal
        print(f"frame {index}: radiance error median {np.median(error):.2e} max {error.max():.2e}")
        assert np.median(error) < 1e-3 and error.max() < 1e-2, (
            f"frame {index}: rendered fringe off the analytic intensity by median "
            f"{np.median(error):.2e}, "
            f"max {error.max():.2e} of the full-white signal"
        )


def test_known_points_project_to_their_pixels(section_cell: Cell) -> None:
    """Every pixel's true surface point, projected with the true (distorted) camera model
    and pose, lands on that pixel's centre: corners and edges included."""
    truth = section_cell.truth
    for index, view in enumerate(truth.views()):
        camera, T_room_cam = true_camera(truth, index)
        hit = view.hits.surface >= 0
        assert hit.all(), "the section fills the whole view"
        T_cam_room = np.linalg.inv(T_room_cam)
        in_cam = view.hits.points @ T_cam_room[:3, :3].T + T_cam_room[:3, 3]
        y, x = np.indices(view.shape)
        error = np.hypot(
            *(camera.project(in_cam) - np.stack([x.ravel(), y.ravel()], axis=1)).T
        ).reshape(view.shape)
        corners = error[[0, 0, -1, -1], [0, -1, 0, -1]]
        assert error.max() < 1e-4, (
            f"cam{index}: points reproject up to {error.max():.2e} px off their pixels"
        )
        assert corners.max() < 1e-4, f"cam{index}: corners reproject {corners} px off"


def test_mid_grey_modulation_to_noise_is_realistic(plate_cell: tuple[Cell, Plate]) -> None:
    """18 % grey matte plate at 500 mm, six-step fringes at the nominal 200 ms exposure:
    modulation B over intensity noise sigma_I (from two noise draws) is in the design's
    20-60 range (the sources' stated value is about 40-45 in green)."""
    cell, plate = plate_cell
    geometry = plate_geometry(cell.truth, plate, 0)
    u, v = geometry.projector_px[:, 0], geometry.projector_px[:, 1]
    mask = (
        geometry.on_plate
        & (u > 8)
        & (u < PROJECTOR_SIZE[0] - 9)
        & (v > 8)
        & (v < PROJECTOR_SIZE[1] - 9)
    )
    black = SensorModel().black_level_dn
    draws = (
        np.stack([[capture(cell, i, 200.0).ravel()[mask] for i in PHASE] for _ in range(2)]).astype(
            np.float64
        )
        - black
    )
    modulation = six_step_modulation(draws.mean(axis=0))
    sigma_i = np.sqrt(np.mean((draws[0] - draws[1]) ** 2 / 2.0, axis=0))
    ratio = modulation / sigma_i
    channel = bayer_channel(cell.truth.views()[0].shape).ravel()[mask]
    by_channel = {c: float(np.median(ratio[channel == k])) for k, c in enumerate("RGB")}
    message = f"median B / sigma_I = {np.median(ratio):.1f} (by channel {by_channel})"
    print(message)
    assert 20.0 <= np.median(ratio) <= 60.0, message


def test_sensor_noise_follows_photon_transfer(plate_cell: tuple[Cell, Plate]) -> None:
    """Temporal variance of raw numbers = (signal electrons + read noise^2) x gain^2 (plus
    1/12 DN^2 of rounding) at several exposures and in the dark; the mean follows the gain;
    an exposure far past the full well reads exactly the ADC's largest code."""
    cell, plate = plate_cell
    view = cell.truth.views()[0]
    sensor = SensorModel()
    gain = (sensor.max_dn - sensor.black_level_dn) / (
        sensor.adc_full_scale_fraction * sensor.full_well_e
    )
    geometry = plate_geometry(cell.truth, plate, 0)
    u, v = geometry.projector_px[:, 0], geometry.projector_px[:, 1]
    patch = (
        geometry.on_plate
        & (u > 8)
        & (u < PROJECTOR_SIZE[0] - 9)
        & (v > 8)
        & (v < PROJECTOR_SIZE[1] - 9)
    )
    channel = bayer_channel(view.shape).ravel()
    white_e_per_ms = (
        view.projector_e_per_ms
        * FrameRadiance(
            SEQUENCE[WHITE].render(*PROJECTOR_SIZE), cell.truth.head.projector_optics
        ).sample_table(view.projection)
    ).ravel()
    ambient = view.ambient_e_per_ms.ravel()
    for frame, exposure_ms in ((None, 20.0), (WHITE, 10.0), (WHITE, 60.0), (WHITE, 200.0)):
        for k, name in enumerate("RGB"):
            pixels = patch & (channel == k)
            signal_e = exposure_ms * (
                ambient[pixels] + (0.0 if frame is None else white_e_per_ms[pixels])
            )
            signal_e += sensor.dark_current_e_per_s * exposure_ms / 1000.0
            first, second = (
                capture(cell, frame, exposure_ms).ravel()[pixels].astype(np.float64)
                for _ in range(2)
            )
            assert second.max() < sensor.max_dn, "photon-transfer exposures must not saturate"
            measured = np.mean((first - second) ** 2) / 2.0
            expected = np.mean((signal_e + sensor.read_noise_e**2) * gain**2) + 1.0 / 12.0
            label = f"{'dark' if frame is None else 'white'} {exposure_ms:.0f} ms, {name}: "
            assert measured == pytest.approx(expected, rel=0.1), (
                label
                + f"temporal variance {measured:.2f} DN^2, photon transfer predicts {expected:.2f}"
            )
            mean_dn = np.mean((first + second) / 2.0) - sensor.black_level_dn
            assert mean_dn == pytest.approx(np.mean(signal_e) * gain, rel=0.01, abs=0.2), (
                label
                + f"mean {mean_dn:.2f} DN above black, expected {np.mean(signal_e) * gain:.2f}"
            )
    exposure_ms = 3.0 * sensor.full_well_e / white_e_per_ms[patch].min()
    assert exposure_ms < 10000.0
    saturated = capture(cell, WHITE, exposure_ms).ravel()[patch]
    assert np.all(saturated == sensor.max_dn), (
        f"{np.mean(saturated != sensor.max_dn):.1%} of pixels not at {sensor.max_dn}"
    )


def test_render_is_deterministic_under_seed() -> None:
    """Same seed: bit-identical images of the same frame, the same truth; another seed:
    other noise, another manufactured head and another true arm geometry."""
    a, b, c = (_cell(seed, 0.1) for seed in (5, 5, 6))
    shots = {}
    for name, cell in (("a", a), ("b", b), ("c", c)):
        shots[name] = [capture(cell, PHASE[0], 200.0, camera) for camera in (0, 1)] + [
            capture(cell, PHASE[0], 200.0)
        ]
    for camera in (0, 1):
        np.testing.assert_array_equal(shots["a"][camera], shots["b"][camera])
    np.testing.assert_array_equal(shots["a"][2], shots["b"][2])
    assert np.mean(shots["a"][0] != shots["a"][2]) > 0.5, "each capture draws fresh noise"
    np.testing.assert_array_equal(a.truth.rig_pose().T_room_head, b.truth.rig_pose().T_room_head)
    assert np.mean(shots["a"][0] != shots["c"][0]) > 0.5, "another seed gives another image"
    assert a.truth.head.cameras[0] != c.truth.head.cameras[0]
    # the arms were sent to the same joints; their true flange poses differ between seeds
    np.testing.assert_allclose(
        a.devices.arm.reported_pose(), c.devices.arm.reported_pose(), atol=0.01
    )
    shift = np.linalg.norm(a.truth.T_base_flange()[:3, 3] - c.truth.T_base_flange()[:3, 3])
    assert shift > 0.05, f"true flange positions of seeds 5 and 6 differ by only {shift:.3f} mm"


def segment_clearance(
    decoration, points: np.ndarray, target: np.ndarray, *, near_mm: float = 1.0
) -> np.ndarray:
    """How far (mm) the straight segments from section points (n, 3) (u, v, w) to ``target``
    (3,) pass above the section's exact height (negative: below it, i.e. blocked), marched
    in 0.05 mm steps up to the relief's top. Within ``near_mm`` of the point a positive
    clearance is scaled by ``near_mm / s``, so that a segment leaving the surface at a grazing
    angle counts as close to the boundary rather than clear."""
    direction = target - points
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    top = decoration.relief_envelope_mm + 0.1
    lowest = np.full(len(points), np.inf)
    for s in np.arange(0.05, (top - points[:, 2].min()) / direction[:, 2].min() + 0.05, 0.05):
        q = points + s * direction
        rows = np.flatnonzero(q[:, 2] < top)
        if rows.size == 0:
            break
        gap = q[rows, 2] - decoration.height(q[rows, 0], q[rows, 1])
        gap[gap > 0] *= max(1.0, near_mm / s)
        lowest[rows] = np.minimum(lowest[rows], gap)
    return lowest


def rosette_points(truth: SimTruth, count: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Camera 0 pixel rows (count,) within 35 mm of the central rosette's axis and their
    section coordinates (count, 3)."""
    section = truth.room.sections[SECTION]
    local = section.to_plane(truth.views()[0].hits.points)
    near = np.hypot(local[:, 0] - CENTRE_UV_MM[0], local[:, 1] - CENTRE_UV_MM[1]) < 35.0
    rows = np.random.default_rng(seed).choice(np.flatnonzero(near), count, replace=False)
    return rows, local[rows]


SHADOW_MARGIN_MM = 0.1
"""Points whose segment clears (or dips under) the exact relief by less than this are on the
shadow boundary and not judged (the renderer's shadow rays start 0.15 mm off the surface and
its meshes are said to be good to a few hundredths of a millimetre)."""


def test_shadow_of_relief_under_a_side_light(section_cell: Cell) -> None:
    """Around the 15 mm rosette boss, each column light's map is exactly zero where the
    straight segment from the surface point to the light passes below the section's exact
    height (marched here along the segment), and non-zero where it stays clear."""
    truth = section_cell.truth
    view = truth.views()[0]
    section = truth.room.sections[SECTION]
    rows, p = rosette_points(truth, 3000, seed=6)
    T_room_base = truth.rig_pose().T_room_base
    summaries, agreements, shadowed = [], [], 0
    for light in NOMINAL_CELL.column_lights():
        position = T_room_base[:3, :3] @ np.asarray(light.position_mm) + T_room_base[:3, 3]
        lowest = segment_clearance(section.decoration, p, section.to_plane(position[None])[0])
        blocked, free = lowest < -SHADOW_MARGIN_MM, lowest > SHADOW_MARGIN_MM
        dark = view.lights_e_per_ms[light.name].ravel()[rows] == 0.0
        agreements.append(np.mean(np.concatenate([dark[blocked], ~dark[free]])))
        summaries.append(
            f"{light.name}: {blocked.sum()} blocked ({np.sum(~dark[blocked])} of them lit), "
            f"{free.sum()} clear ({np.sum(dark[free])} of them dark): agreement "
            f"{agreements[-1]:.2%}"
        )
        assert free.sum() >= 2000, summaries[-1]
        shadowed = max(shadowed, int(blocked.sum()))
    print("\n".join(summaries))
    assert shadowed >= 30, "some column light should cast a visible shadow of the rosette"
    assert min(agreements) >= 0.99, "light maps disagree with the marched shadows:\n" + "\n".join(
        summaries
    )


def test_relief_does_not_shadow_itself_where_the_projector_is_in_view(section_cell: Cell) -> None:
    """A surface point whose straight segment to the projector clears the exact relief by
    more than the shadow margin all the way gets projector light: no false self-shadowing
    (a dark pixel there is a hole in the measurement). Allowed: 1 in 1000 points."""
    truth = section_cell.truth
    view = truth.views()[0]
    section = truth.room.sections[SECTION]
    rows, p = rosette_points(truth, 6000, seed=7)
    centre = truth.rig_pose().T_room_head[:3, 3]
    clear = (
        segment_clearance(section.decoration, p, section.to_plane(centre[None])[0])
        > SHADOW_MARGIN_MM
    )
    dark = view.projector_e_per_ms.ravel()[rows] == 0.0
    summary = (
        f"{np.sum(clear & dark)} of {clear.sum()} rosette points in clear view of the projector "
        f"({np.mean(dark[clear]):.2%}) get no projector light"
    )
    print(summary)
    assert clear.sum() >= 5000, summary
    assert np.mean(dark[clear]) <= 1e-3, summary


def test_glossy_highlight_saturates_long_exposure_matte_does_not(section_cell: Cell) -> None:
    """At 500 ms, the projector's specular highlight on lacquer and gilt saturates some
    pixels, while matte pixels of similar (or higher) diffuse response stay below 4095."""
    cell = section_cell
    view = cell.truth.views()[0]
    section = cell.truth.room.sections[SECTION]
    materials = section.materials(view.hits.points)
    channel = bayer_channel(view.shape).ravel()
    finishes = section.finishes
    diffuse_scale = np.array([f.diffuse_scale for f in finishes])[materials.finish]
    response = projector_response(np.stack([p.reflectance for p in section.pigments]))
    diffuse = diffuse_scale * np.einsum(
        "ik,ik->i", materials.weights, response[channel].astype(np.float64)
    )
    names = [f.name for f in finishes]
    matte = materials.finish == names.index("matte")
    glossy = np.isin(materials.finish, [names.index("lacquer"), names.index("gilt")])
    band = (diffuse > 0.1) & (diffuse < 0.8)
    max_dn = SensorModel().max_dn
    for frame in (WHITE, PHASE[0]):
        image = capture(cell, frame, 500.0).ravel()
        saturated = image >= max_dn
        summary = (
            f"frame {frame}: {np.sum(matte & band)} matte and {np.sum(glossy & band)} glossy "
            f"pixels "
            f"of diffuse response 0.1-0.8; saturated: {np.sum(saturated & matte & band)} matte, "
            f"{np.sum(saturated & glossy & band)} glossy"
        )
        print(summary)
        assert np.sum(matte & band) >= 100, summary
        assert not np.any(saturated & matte & band), summary
        assert np.sum(saturated & glossy & band) >= 20, summary
