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
MAIN_VOXEL_MM = 0.5
MAIN_DISTANCE_MM = 1.5
MAIN_RMSE_MM = 0.05
"""Main ICP: 0.5 mm voxels, 1.5 mm radius, repeated (at most MAIN_ROUNDS) until the RMSE of
its correspondences is under 0.05 mm or stops improving."""
MAIN_ROUNDS = 4
DETAILED_VOXEL_MM = 0.15
DETAILED_DISTANCE_MM = 0.3
"""Detailed ICP: nearly every point (0.15 mm voxels), correspondences within 0.3 mm."""
ITERATIONS = 50
RELATIVE_FITNESS = 1e-7
RELATIVE_RMSE = 1e-7
"""Per stage: Open3D's convergence criteria."""

FLAT_NORMAL_SPREAD = 0.05
"""A surface is flat for alignment when the spread of its normals (the square root of the
second eigenvalue of their covariance) is below this: geometry then cannot hold a slide
along the surface, and the data-layer ICP joins the texture feature."""
DATA_LAYER_WEIGHT = 0.3
"""Open3D coloured ICP's lambda: the share of geometry in the joint objective (on a flat
panel the result hardly depends on it: geometry holds only the normal direction)."""
DATA_LAYER_VOXEL_MM = 0.15
DATA_LAYER_DISTANCES_MM = (1.5, 0.3, 0.3)
"""Data-layer ICP: nearly every point, three passes with these correspondence radii. On the
synthetic painted panel of tests/alignment/test_data_layer.py, passes at 0.5 mm voxels
stopped at 0.04 mm; at 0.15 mm they reach 0.016 mm."""
FEATURE_RADII_MM = (0.3, 1.0)
"""The difference of Gaussians of the saturation feature: inner and outer radius on the
surface. Measured on that panel: (0.5, 2.0) 0.039 mm, (0.3, 1.0) 0.016 mm, (0.2, 0.8)
0.012 mm; the smaller radii follow camera noise on real colour, so (0.3, 1.0)."""

MIN_FITNESS = 0.2
"""A result whose final stage matched fewer than this fraction of the source's points is
flagged for the operator (too little overlap to trust)."""
MAX_RMSE_MM = 0.05
"""A result whose final RMSE is above this is flagged."""
MAX_CORRECTION_MM = 20.0
"""A correction larger than this is flagged: the start was worse than the cell can be."""
