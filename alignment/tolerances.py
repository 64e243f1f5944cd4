"""Every tolerance of alignment, in one place (millimetres, fractions).

Radii follow the cell: the arm leaves neighbouring measurements tenths of a millimetre to a
millimetre apart, and the head measures with about 0.02 mm of noise at 0.09 mm point spacing.
"""

from __future__ import annotations

INITIAL_VOXEL_MM = 2.0
INITIAL_DISTANCE_MM = 8.0
"""Initial ICP: both clouds thinned to 2 mm voxels, correspondences up to 8 mm apart."""
FAR_OFF_RMSE_MM = 0.2
"""The initial stage runs only for a measurement far off: where the main stage from the cell's
pose matches under MIN_FITNESS of the points or leaves more than this RMS. Nearer, its 2 mm
voxels would only move measurements along what they cannot resolve."""
MAIN_VOXEL_MM = 1.0
MAIN_DISTANCE_MM = 1.5
MAIN_RMSE_MM = 0.05
"""Main ICP: 1 mm voxels, 1.5 mm radius, repeated (at most MAIN_ROUNDS) until the RMSE of
its correspondences is under 0.05 mm or stops improving."""
MAIN_ROUNDS = 4
DETAILED_VOXEL_MM = 0.6
DETAILED_DISTANCE_MM = 0.3
"""Detailed ICP: both thinned to 0.6 mm voxels, correspondences within 0.3 mm (or two point
spacings). Finer voxels cost much more time for no accuracy that matters (bench/align.py
measures it)."""
DETAILED_ROBUST_MM: float | None = 0.05
"""The detailed stage weighs each match by Tukey's biweight of its residual, nothing beyond
this (a few times the head's noise): matches across a moulding's edge, or onto relief only one
of the two measurements sees, would pull the pair off. Not the main stage, which starts
tenths of a millimetre off (docs/decisions/0022)."""
SPACINGS_PER_RADIUS = 2.0
"""No correspondence radius is smaller than two point spacings and no voxel finer than one
spacing: on measurements taken at a lower resolution the radii above would find no partners."""
SOURCE_POINTS = 60_000
"""At most this many of the source's points (thinned, then a seeded random subset) take part
in a stage; the target keeps all its thinned points. The error the points' noise leaves falls
as one over the root of their number; a full measurement would cost many times the time."""
ITERATIONS = 50
RELATIVE_FITNESS = 1e-7
RELATIVE_RMSE = 1e-7
"""Per stage: Open3D's convergence criteria."""
DETAILED_ITERATIONS = 15
"""...but the detailed stage, weighed by its biweight, stops after 15: more steps did not
bring neighbours closer (bench/align.py measures it)."""

MAX_WEAK_DIRECTIONS = 1
"""A geometric result leaving more motions than this unheld is flagged, not applied: the fit
of the motions it holds absorbs the error of those it cannot see, and such corrections put
neighbours farther apart than the cell had left them (docs/decisions/0016). The pose graph
still uses the motions such a pair holds (``AlignmentResult.held_in_part``)."""
WEAK_DIRECTION_STRENGTH = 0.05**2
"""A motion is held by the overlap's geometry when the normals' root mean square component
along it (rotations scaled by the points' radius) is at least 0.05: a plane holds nothing
along itself, a straight moulding nothing along its length (docs/decisions/0016)."""
DATA_LAYER_VOXEL_MM = 0.15
"""The data layer works on both clouds thinned to 0.15 mm voxels (or their spacing, if
coarser): a full-resolution measurement's colour pools over about 0.55 mm."""
TEXTURE_PIXEL_MM = 0.25
TEXTURE_PIXEL_SPACINGS = 1.0
"""The data layer lays the target's feature on a raster of 0.25 mm pixels in the overlap's
plane, or one point spacing where the points are sparser: coarser pixels placed flat pairs
farther off, finer ones gained little for their time (bench/align.py measures it;
docs/decisions/0018)."""
TEXTURE_MAX_MOVE_MM = 0.3
"""A pose-graph edge (from where the cell put the pair) takes the data layer's result only
where it moved the source by no more than the arm's own accuracy: a larger move is a slide to
where the texture merely resembles itself. Elsewhere (a join, a manual measurement) the move
is not limited (docs/decisions/0018)."""
TEXTURE_OUTLIER_SIGMAS = 3.0
"""A texture step leaves out the points whose feature misfits by more than three standard
deviations: a paint edge not yet in place would otherwise pull the step off."""
TEXTURE_POINTS = 100_000
"""The texture stage moves a seeded random subset of this many of the source's points over
the target's raster: fewer left neighbours farther apart, more gained little for their time
(bench/align.py measures it)."""
TEXTURE_COARSE_POINTS = 10_000
TEXTURE_COARSE_STEP_MM = 1e-3
"""The texture stage's first steps take only this many of its points, until a step moves
the overlap by less than 0.001 mm; the last steps take them all."""
TEXTURE_ITERATIONS = 30
TEXTURE_STEP_MM = 1e-4
"""At most this many Gauss-Newton steps of the texture stage; it stops when a step moves the
overlap by less than 0.0001 mm (the steps shrink geometrically: what is left is smaller)."""
TEXTURE_MISFIT_FRACTION = 0.45
"""How well the texture places two measurements along the plane, for the pose graph: as if
the overlap as a whole placed them to this fraction of what its points misfit along the
feature's gradient (alignment.texture_fit._precision). Not summed over the points: their
errors share the two views' colour, as a geometric edge's share their shapes (PAIR_SIGMA_MM).
Chosen among the fractions that did best on both the bench's and the demo's days, on the
bench's side (bench/align.py measures it; docs/decisions/0024)."""
TEXTURE_MIN_MISFIT = 0.005
"""...the residual's standard deviation counted as at least this (the feature runs 0 to 1, 0.5
where nothing changes): two identical features would otherwise claim to place the pair
exactly."""
TEXTURE_UNHELD = 1e-6
"""A Gauss-Newton step of the texture stage leaves alone a motion whose singular value in the
step's Jacobian is under a millionth of the largest (stripes along their length): solved with
numpy's default cut-off, a step slid such a texture off the raster on its rounding noise."""
MIN_FEATURE_AGREEMENT = 0.5
"""The data layer's result is used only where the texture feature correlates at least this
well between the two measurements over the overlap; elsewhere the feature is noise or the
colour changes with the view (gilt), and the geometric result is kept (docs/decisions/0018,
0024)."""
MIN_AGREEMENT_GAIN = 0.0
"""...and, where its move is not limited (TEXTURE_MAX_MOVE_MM: a station's join, a manual
measurement attached), only where the texture stage raised the agreement above where the
geometry had left it: a stage that made it worse has found another place the texture merely
resembles. A pose-graph edge left in place by its geometry cannot raise the agreement, so it
does not need it (docs/decisions/0024)."""
FEATURE_RADII_MM = (0.3, 1.0)
"""The difference of Gaussians of the saturation feature: inner and outer radius on the
surface. Larger radii placed a painted panel worse; smaller ones follow camera noise on real
colour."""

SEARCH_MAX_SHIFT_MM = 60.0
SEARCH_TURNS_DEG = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
"""Where a station's ICP from where it was believed does not hold, the plane search
(:mod:`alignment.plane_search`) tries every shift along the overlap's plane up to 60 mm and
these turns about its normal: the platform's position is entered by tape measure and floor
marks, good to centimetres (about 15 mm per axis and 0.4 deg, 1 sigma; docs/decisions/0020)."""
SEARCH_PIXEL_MM = 2.0
SEARCH_HIGHPASS_MM = 4.0
"""The search's rasters: 2 mm pixels (about four of a station's 1 mm voxels each; the ICP's
initial stage reaches 8 mm from where it leaves the station), the relief less its Gaussian
of 4 mm (what the tilt, the offset and the panel's own bow leave). Finer pixels picked a wrong
turn, a wider Gaussian a less distinct place (docs/decisions/0020)."""
SEARCH_DISTINCT_MM = 5.0
SEARCH_MIN_SCORE = 0.3
SEARCH_MAX_RUNNER_UP = 0.8
"""The search's best place is trusted where its correlation is at least 0.3 and no place 5 mm
or more from it scores above 0.8 of it (decoration that repeats along the wall;
docs/decisions/0020)."""

PAIR_SIGMA_MM = 0.02
"""How well an overlap places two measurements along a motion it holds fully (a plane facing
it), for the pose graph: this, or its residual if larger, whatever the number of points.
Information summed over every point would claim far more, but the two measurements' shapes
disagree by more than that, for all their points alike (docs/decisions/0016, 0022)."""
ARM_PRIOR_MM = 10.0
"""In the pose graph every measurement is also tied to where the cell put it, as if each of
its points were known to this: it settles the motions no overlap holds (a slide along a
straight moulding) and must not compete with what the overlaps do hold. Tied at the arm's own
accuracy, the measurements' disagreeing arm errors bent the station (docs/decisions/0026)."""
GRAPH_MIN_SHARED = 0.1
"""The pose graph joins two measurements of a station when at least a tenth of one's points
lie in the other's box: neighbours of a 25 % overlap grid, not the corners that barely touch."""

PAIR_BOX_MARGIN_MM = 2.0
"""Two measurements are looked at as a pair where their boxes overlap, each widened on every
side by this, about how far the cell may have put them wrong: a flat panel's box is only as
deep as its relief and noise, so two flat measurements the arm left a little apart along the
wall's normal were otherwise never paired (docs/decisions/0026)."""

MIN_FITNESS = 0.2
"""A result whose final stage matched fewer than this fraction of the source's points is
flagged for the operator (too little overlap to trust; docs/decisions/0015)."""
MAX_RMSE_MM = 0.05
"""A result whose final RMSE is above this is flagged (docs/decisions/0015)."""
MAX_CORRECTION_MM = 20.0
"""A correction larger than this is flagged: the start was worse than the cell can be
(docs/decisions/0015)."""
