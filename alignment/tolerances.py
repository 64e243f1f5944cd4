"""Every tolerance of alignment, in one place (millimetres, fractions).

The stages follow the original method: an initial ICP with a large search radius for
measurements far off, a main ICP repeated until its error is under a threshold, a data-layer
ICP where the surface is too flat for geometry alone, and a detailed ICP with a small radius.
Radii are chosen from the cell: the arm leaves neighbouring measurements tenths of a
millimetre to a millimetre apart (a few millimetres with the nominal hand-eye), and the head
measures with about 0.02 mm of noise at 0.09 mm point spacing.
"""

from __future__ import annotations

INITIAL_VOXEL_MM = 2.0
INITIAL_DISTANCE_MM = 8.0
"""Initial ICP: both clouds thinned to 2 mm voxels, correspondences up to 8 mm apart."""
FAR_OFF_RMSE_MM = 0.2
"""The initial stage runs only for a measurement far off: where the main stage from the
cell's pose matches under a fifth of the points or leaves more than 0.2 mm RMS. From the
arm's tenths of a millimetre the coarse stage only moves measurements along what 2 mm
voxels cannot resolve, and the fine stages, held to their geometry, would not move them back."""
MAIN_VOXEL_MM = 1.0
MAIN_DISTANCE_MM = 1.5
MAIN_RMSE_MM = 0.05
"""Main ICP: 1 mm voxels, 1.5 mm radius, repeated (at most MAIN_ROUNDS) until the RMSE of
its correspondences is under 0.05 mm or stops improving."""
MAIN_ROUNDS = 4
DETAILED_VOXEL_MM = 0.6
DETAILED_DISTANCE_MM = 0.3
"""Detailed ICP: both thinned to 0.6 mm voxels (a full-resolution measurement holds about 40
points in each), correspondences within 0.3 mm (or two point spacings). On the demo day
(scale 0.25, 69 pairs, one thread) main and detailed voxels of 0.5 and 0.3 mm took 107 s and
left neighbours 0.0846 mm apart; 1.0 and 0.6 mm took 43 s and left them 0.0849 mm apart;
1.0 and 1.0 mm 29 s and 0.0854 mm."""
DETAILED_ROBUST_MM: float | None = 0.05
"""The detailed stage weighs each match by Tukey's biweight of its residual, nothing beyond
0.05 mm (a few times the head's noise): matches across a moulding's edge, or onto a part of
the relief only one of the two measurements sees, otherwise pull the pair off. Over the edges
of the bench's day (virtual cell, scale 0.3), started from where the two measurements truly
were, the detailed stage of the edges the geometry alone placed (holding five or six of the
six motions) settled a median of 0.020 mm off without it (0.009-0.027 mm between the
quartiles) and 0.0064 mm with it (0.0034-0.010 mm); the pose graph (PAIR_SIGMA_MM then
0.03 mm) left neighbours 0.0171 mm apart without it, 0.0156 mm with it, and 0.0155 mm with
a limit of 0.03 mm. Only the detailed stage: the main stage starts tenths of a millimetre off
(docs/decisions/0022)."""
SPACINGS_PER_RADIUS = 2.0
"""No correspondence radius is smaller than two point spacings and no voxel finer than
one spacing: on measurements taken at a lower resolution (the demo's scale 0.25 spaces its
points 0.36 mm apart, the tests' 0.1 0.9 mm) the radii above would find no partners."""
SOURCE_POINTS = 60_000
"""At most this many of the source's points (thinned, then a seeded random subset) take part
in a stage; the target keeps all its thinned points. Point-to-plane ICP's error from the
points' noise falls as one over the root of their number: 60,000 points of 0.02 mm noise
leave about 0.0001 mm, while a full measurement (1 M points) would cost ten times the time."""
ITERATIONS = 50
RELATIVE_FITNESS = 1e-7
RELATIVE_RMSE = 1e-7
"""Per stage: Open3D's convergence criteria."""
DETAILED_ITERATIONS = 15
"""...but the detailed stage, weighed by its biweight, stops after 15: over the bench's day
15 and 50 left neighbours the same 0.0148 mm apart (a relative RMSE of 1e-5 instead: 0.0149)."""

MAX_WEAK_DIRECTIONS = 1
"""A geometric result leaving more motions than this unheld is flagged, not applied: on the
virtual cell at scale 0.25 most overlaps of the painted panels hold only the three off the
wall (the slides along it and the turn about its normal are free), and the fit of the three
it holds then absorbs the error of the three it cannot see: applied one by one, such
corrections put neighbours 0.15 mm apart where the cell had left them 0.09 mm apart. The
pose graph still uses the motions such a pair holds (``AlignmentResult.held_in_part``)."""
WEAK_DIRECTION_STRENGTH = 0.05**2
"""A motion is held by the overlap's geometry when the normals' root mean square component
along it (rotations scaled by the points' radius) is at least 0.05: a plane holds nothing
along itself, a straight moulding nothing along its length (:mod:`alignment.constraint`).
Geometric stages leave the weak motions where they started; the data layer's texture feature
joins where there are any."""
DATA_LAYER_VOXEL_MM = 0.15
"""The data layer works on both clouds thinned to 0.15 mm voxels (or their spacing, if
coarser): a full-resolution measurement's colour pools over about 0.55 mm."""
TEXTURE_PIXEL_MM = 0.25
TEXTURE_PIXEL_SPACINGS = 1.0
"""The data layer lays the target's feature on a raster of 0.25 mm pixels in the overlap's
plane, or one point spacing where the points are sparser. On six flat pairs of the virtual
cell at scale 0.3 (0.3 mm spacing), pixels of 1.0, 1.5 and 2.5 spacings left them 0.013-0.038,
0.019-0.053 and 0.035-0.098 mm off along the plane. Over the bench's day, 0.7 spacings left
neighbours 0.0165 mm apart against 0.0171 mm (TEXTURE_POINTS 100,000), for 4 s more of the
bench's 53 s; the demo's day did not change."""
TEXTURE_MAX_MOVE_MM = 0.3
"""...and, for a pose-graph edge (from where the cell put the two measurements), only where it
moved the source over the overlap by no more than the arm's own accuracy (a few tenths of a millimetre): a
larger move is a slide to where the texture merely resembles itself. (Elsewhere, as for a
measurement started from a nominal hand-eye pose millimetres off, the move is not limited.) On the bench's day the texture stage moved the pairs it placed well by 0.02-0.14 mm
and slid seven others 0.27-0.96 mm; with both rules the pose graph left neighbours
0.021 mm apart, with the agreement rule alone 0.146 mm, and with the geometry alone 0.069 mm.
(Refusing also the pairs agreeing under 0.7 gave 0.017 mm, under 0.75 0.035 mm: one pair
agreeing 0.74 is the only texture between some measurements; the figure rests on few pairs.)"""
TEXTURE_OUTLIER_SIGMAS = 3.0
"""A texture step leaves out the points whose feature misfits by more than three standard
deviations (a paint edge not yet in place). On the synthetic painted panel it is the
difference between 0.004 and 0.0135 mm; on the virtual cell's flat pairs it changes nothing
that matters (0.026 against 0.024 mm on average over six pairs)."""
TEXTURE_POINTS = 100_000
"""The texture stage moves a seeded random subset of this many of the source's points over
the target's raster. On the bench's day (scale 0.3) 20,000 left neighbours 0.0259 mm apart
and 60,000 0.0193 mm, for about 10 s more. Later, with the graph's present weights, 60,000,
100,000, 150,000 and 300,000 left 0.0184, 0.0171, 0.0170 and 0.0169 mm (the bench's two
workers 50 s at 60,000, 53 s at 100,000); with pixels of 0.7 spacings 60,000, 100,000 and
150,000 left 0.0179, 0.0165 and 0.0162 mm, and 150,000 there took the bench past 60 s."""
TEXTURE_COARSE_POINTS = 10_000
TEXTURE_COARSE_STEP_MM = 1e-3
"""The texture stage's first steps take only this many of its points, until a step moves
the overlap by less than 0.001 mm; the last steps take them all."""
TEXTURE_ITERATIONS = 30
TEXTURE_STEP_MM = 1e-4
"""At most this many Gauss-Newton steps of the texture stage; it stops when a step moves the
overlap by less than 0.0001 mm (each step is about 0.4 of the one before: what is left is
under 0.0001 mm)."""
TEXTURE_MISFIT_FRACTION = 0.45
"""How well the texture places two measurements along the plane, for the pose graph: as if the
overlap as a whole placed them to 0.45 of what its points misfit along the feature's gradient
(alignment.texture_fit._precision: the texture stage's Gauss-Newton normal matrix per point
over the variance of the final misfit, so a sharp texture that fits well weighs more than a
faint or noisy one, and stripes hold only across themselves). Not summed over the points:
their errors share the two views' colour, as a geometric edge's share their shapes
(PAIR_SIGMA_MM). It replaced a fixed 0.04 mm weighed by the feature's agreement (nothing at
0.6, all of it from 0.9), whose hard limits flipped figures by up to a factor of two between
two forms of the colour. Over the same edges (in-process, measurements kept from bench/align.py
and ./cellw demo, the demo's automatic measurements only), neighbours ended apart by:

| day (colour's chroma) | agreement-weighed 0.04 mm | 0.32 | 0.39 | 0.45 | 0.55 |
|---|---|---|---|---|---|
| bench, scale 0.3 (as it was) | 0.0147 | 0.0103 | 0.0100 | 0.0098 | 0.0097 |
| bench, scale 0.3 (centred) | 0.0145 | 0.0101 | 0.0094 | 0.0091 | 0.0088 |
| demo, scale 0.25 (as it was) | 0.0253 | 0.0238 | 0.0242 | 0.0247 | 0.0259 |
| demo, scale 0.25 (centred) | 0.043 | 0.0257 | 0.0268 | 0.0278 | 0.0296 |

(without the rule MIN_AGREEMENT_GAIN; with it, at 0.45: 0.0098, 0.0093, 0.0247 and 0.0279 mm;
1.0 gave 0.0099-0.0100 mm on the bench, 0.032 mm on the demo). Summing the points'
information instead (an overlap of more points weighs more) did as well at its best on each
day, but its best scale differed between the two resolutions by ten times; the mean over the
points, by about three. 0.45 is the bench's side of the middle: its target is 0.01 mm.
With the graph's tie to the arm loosened to 10 mm (ARM_PRIOR_MM), the two resolutions agree:
over the same edges 0.3, 0.38, 0.45, 0.55, 0.7 and 1.0 left the bench's days of seeds 7, 2
and 3 0.0093-0.0083, 0.0090-0.0079 and 0.0107-0.0102 mm apart (best 0.55-0.7), the demo's
(datum-scored) 0.0163, 0.0161, 0.0160, 0.0160, 0.0162 and 0.0169 mm; 0.45 was kept."""
TEXTURE_MIN_MISFIT = 0.005
"""...the residual's standard deviation counted as at least this (the feature runs 0 to 1, 0.5
where nothing changes; on the virtual cell its misfit is 0.015-0.07): two identical features
would otherwise claim to place the pair exactly."""
TEXTURE_UNHELD = 1e-6
"""A Gauss-Newton step of the texture stage leaves alone a motion whose singular value in the
step's Jacobian is under a millionth of the largest (stripes along their length): solved with
numpy's default cut-off, a step slid such a texture off the raster on its rounding noise."""
MIN_FEATURE_AGREEMENT = 0.5
"""The data layer's result is used only where the texture feature correlates at least this
well between the two measurements over the overlap; elsewhere the feature is noise or the
colour changes with the view (gilt), and the geometric result is kept. On the bench's day
(virtual cell, scale 0.3, true head calibration) the flat pairs whose texture placed them
within 0.005-0.06 mm mostly agreed 0.75-0.94 where the geometry had left them; those along
mouldings agreed 0.25-0.66 there, and the texture slid some of them 0.3-0.96 mm (most of those
are refused by TEXTURE_MAX_MOVE_MM). Open3D's coloured ICP, the data layer's first form, slid
0.7-12 mm at scale 0.25 where its feature agreed under 0.6 (docs/decisions/0018). With the
texture weighed by its own misfit (TEXTURE_MISFIT_FRACTION), limits of 0.4, 0.5 and 0.6 left
the bench's day (as it was) 0.0098, 0.0098 and 0.0113 mm apart, the centred one 0.0088,
0.0093 and 0.0099 mm, the demo's 0.0247, 0.0247 and 0.0262 mm. Without a limit a pair the
texture put 0.63 mm from where it truly was (agreeing 0.40) took part, and the two bench days
ended 0.0104 and 0.0116 mm apart."""
MIN_AGREEMENT_GAIN = 0.0
"""...and, where its move is not limited (TEXTURE_MAX_MOVE_MM: a station's join, a manual
measurement attached), only where the texture stage raised the agreement above where the
geometry had left it (a stage that made it worse has found another place the texture merely
resembles). A pose-graph edge no longer needs it: where the geometry had already left the
pair in place, the texture cannot raise the agreement, and refusing it threw away what it held.
Over the same edges (in-process, TEXTURE_MISFIT_FRACTION 0.45), without it for the edges, the
bench's day ended 0.0098 mm apart (with it 0.0098), the demo's automatic measurements 0.0247
mm on two days (with it 0.0247 and 0.0257), and the bench's day with centred chroma 0.0090
(0.0093)."""
FEATURE_RADII_MM = (0.3, 1.0)
"""The difference of Gaussians of the saturation feature: inner and outer radius on the
surface. Measured on that panel with Open3D's coloured ICP: (0.5, 2.0) 0.039 mm, (0.3, 1.0)
0.016 mm, (0.2, 0.8) 0.012 mm (the texture stage now reaches 0.0055 mm at (0.3, 1.0)); the smaller radii follow camera noise on real colour, so (0.3, 1.0)."""

SEARCH_MAX_SHIFT_MM = 60.0
SEARCH_TURNS_DEG = (-1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5)
"""Where a station's ICP from where it was believed does not hold, the plane search
(:mod:`alignment.plane_search`) tries every shift along the overlap's plane up to 60 mm and
these turns about its normal: the platform's position is entered by tape measure and floor
marks, good to centimetres (about 15 mm per axis and 0.4 deg, 1 sigma)."""
SEARCH_PIXEL_MM = 2.0
SEARCH_HIGHPASS_MM = 4.0
"""The search's rasters: 2 mm pixels (about four of a station's 1 mm voxels each; the ICP's
initial stage reaches 8 mm from where it leaves the station), the relief less its Gaussian
of 4 mm (what the tilt, the offset and the panel's own bow leave). On a virtual-cell day of
P1 and P2 at scale 0.1 the relief alone placed P2 0.16 mm from where it stood (correlation 0.86,
the next peak 0.28); with 1 mm pixels 1.3 mm (a turn of 0.5 deg scored best), with a
Gaussian of 10 mm 0.12 mm but the next peak at 0.40 of 0.95."""
SEARCH_DISTINCT_MM = 5.0
SEARCH_MIN_SCORE = 0.3
SEARCH_MAX_RUNNER_UP = 0.8
"""The search's best place is trusted where its correlation is at least 0.3 and no place 5 mm
or more from it scores above 0.8 of it (decoration that repeats along the wall)."""

PAIR_SIGMA_MM = 0.02
"""How well an overlap places two measurements along a motion it holds fully (a plane facing
it), for the pose graph: 0.02 mm, or its residual if larger, whatever the number of points.
Information summed over every point (as if their errors were independent) would claim a
thousandth of a millimetre; the two measurements' shapes disagree by more than that, for all
their points alike (at scale 0.25, with that claim, the demo station's neighbours ended
0.67 mm apart). Over the edges of the bench's day (virtual cell, scale 0.3) started from where
the measurements truly were, the detailed stage (DETAILED_ROBUST_MM) of those the geometry
alone placed settled a median of 0.0064 mm off, three in four within 0.010 mm, a few up
to 0.11 mm. Over the same edges 0.03, 0.02 and 0.015 mm left the bench's day 0.0156, 0.0148
and 0.0147 mm apart, an earlier bench day 0.0134, 0.0127 and 0.0126 mm, the demo's (scale
0.25) 0.0257, 0.0253 and 0.0253 mm. (Before the detailed stage's biweight, the same study
found 0.01-0.027 mm, and 0.03 mm was used.)"""
ARM_PRIOR_MM = 10.0
"""In the pose graph every measurement is also tied to where the cell put it, as if each of
its points were known to 10 mm: it settles the motions no overlap holds (a slide along a
straight moulding, where an edge's information is nil), and must not compete with what the
overlaps do hold. The arm itself is good to a few tenths of a millimetre to 1.7 mm, but
tied that tight the measurements' arm errors, which disagree with each other, bent the
station's soft shapes: over the same edges (in-process; bench days of seeds 2, 3 and 7 at
scale 0.3, datum-scored demo's automatic measurements at 0.25), 1, 3, 10 and 100 mm left them
0.0144, 0.0102, 0.0082, 0.0081 / 0.0163, 0.0107, 0.0102, 0.0102 / 0.0095, 0.0087, 0.0086,
0.0086 / 0.0185, 0.0157, 0.0160, 0.0160 mm apart, off the surface 0.0051 -> 0.0010 mm on
seed 2. (Earlier, without the data layer's hold along the plane, 3 mm had left the demo
station 0.20 mm apart and 1 mm was chosen; and on the flat painted panel of
tests/alignment, edges accurate to 0.001 and 0.008 mm had ended 0.011 and 0.017 mm off with
0.3 mm, 0.003 and 0.006 mm with 1 mm.)"""
GRAPH_MIN_SHARED = 0.1
"""The pose graph joins two measurements of a station when at least a tenth of one's points
lie in the other's box: neighbours of a 25 % overlap grid, not the corners that barely touch."""

PAIR_BOX_MARGIN_MM = 2.0
"""Two measurements are looked at as a pair where their boxes overlap, each widened on every
side by this: how far the cell may have put them wrong (the arm's error is at most 0.7-1.7 mm
over the virtual cell's seeds). The box of a measurement on a flat lacquered panel is only
as deep as its relief and noise, a few hundredths of a millimetre, so two of them the arm had
put a tenth of a millimetre apart along the wall's normal were never paired, however much
they overlap. On the bench's day of seed 2 (virtual cell, scale 0.3) seven pairs were
missed so, 40 % overlaps among them, and the station ended 0.023 mm apart; with them, 0.0144
mm (seed 7: one pair missed, 0.0098 and 0.0095 mm). 0.5, 1 and 2 mm found the same pairs."""

MIN_FITNESS = 0.2
"""A result whose final stage matched fewer than this fraction of the source's points is
flagged for the operator (too little overlap to trust)."""
MAX_RMSE_MM = 0.05
"""A result whose final RMSE is above this is flagged."""
MAX_CORRECTION_MM = 20.0
"""A correction larger than this is flagged: the start was worse than the cell can be."""
