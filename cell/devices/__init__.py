"""Interfaces of the cell's own devices (arm, lift, platform), all of a cell's devices together,
and the unit conversions at a UR driver's edge."""
