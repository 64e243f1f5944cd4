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
DATA_LAYER_WEIGHT = 0.3
"""Open3D coloured ICP's lambda: the share of geometry in the joint objective (on a flat
panel the result hardly depends on it: geometry holds only the normal direction)."""
DATA_LAYER_VOXEL_MM = 0.15
DATA_LAYER_DISTANCES_MM = (1.5, 0.3, 0.3)
"""Data-layer ICP: nearly every point, three passes with these correspondence radii. On the
synthetic painted panel of tests/alignment/test_data_layer.py, passes at 0.5 mm voxels
stopped at 0.04 mm; at 0.15 mm they reach 0.016 mm."""
MIN_FEATURE_AGREEMENT = 0.6
"""The data layer's result is used only where the texture feature correlates at least this
well between the two measurements over its matches; elsewhere the feature is noise or the
colour changes with the view (gilt), and the geometric result is kept. On the virtual cell
at scale 0.25 (0.4 mm spacing, colour pooled over 2.2 mm) it correlated 0.24-0.30 and the
coloured ICP slid 1.6-12 mm; on the synthetic painted panel it is above 0.9."""
MIN_AGREEMENT_GAIN = 0.0
"""...and only where the data layer raised the texture's agreement (over the same radius)
above where the geometry had left it. On the virtual cell's flat overlaps at scale 0.25
(feature at (1, 3) mm) coloured ICP moved 0.7-10 mm away even when started from where the
measurements really were, with an agreement of 0.56-0.59 at the end; in three of the four
pairs that slid so, the agreement had been higher at the start, and this rule refuses them."""
FEATURE_RADII_MM = (0.3, 1.0)
"""The difference of Gaussians of the saturation feature: inner and outer radius on the
surface. Measured on that panel: (0.5, 2.0) 0.039 mm, (0.3, 1.0) 0.016 mm, (0.2, 0.8)
0.012 mm; the smaller radii follow camera noise on real colour, so (0.3, 1.0)."""

GLOBAL_VOXEL_MM = 3.0
GLOBAL_FEATURE_RADIUS_MM = 15.0
GLOBAL_ITERATIONS = 100_000
"""Global registration of a station onto the model (FPFH + RANSAC), where its platform stood
centimetres off: both thinned to 3 mm voxels, features over 15 mm (five voxels), RANSAC up
to 100,000 iterations; the ICP stages then refine from there."""

PAIR_SIGMA_MM = 0.03
"""How well an overlap places two measurements along a motion it holds fully (a plane facing
it), for the pose graph: 0.03 mm, or its residual if larger, whatever the number of points.
On the virtual cell at scale 0.25, ICP started from where the measurements really were
settled 0.01-0.027 mm off it: the two measurements' shapes disagree by that much, for all
their points alike. Information summed over every point (as if their errors were
independent) claims a thousandth of a millimetre, and the demo station's neighbours ended 0.67 mm apart (0.087 mm before); at
0.01, 0.03, 0.1 and 0.3 mm they ended 0.086, 0.085, 0.078 and 0.080 mm apart. 0.03 mm is
what that study measured, not the best of that one station."""
ARM_PRIOR_MM = 0.3
"""In the pose graph every measurement is also tied to where the cell put it, as if each of
its points were known to 0.3 mm (the arm's accuracy): it settles the motions no overlap
holds (a slide along a straight moulding). Weaker (3 mm), the demo station's neighbours
ended 0.20 mm apart."""
GRAPH_MIN_SHARED = 0.1
"""The pose graph joins two measurements of a station when at least a tenth of one's points
lie in the other's box: neighbours of a 25 % overlap grid, not the corners that barely touch."""

MIN_FITNESS = 0.2
"""A result whose final stage matched fewer than this fraction of the source's points is
flagged for the operator (too little overlap to trust)."""
MAX_RMSE_MM = 0.05
"""A result whose final RMSE is above this is flagged."""
MAX_CORRECTION_MM = 20.0
"""A correction larger than this is flagged: the start was worse than the cell can be."""
