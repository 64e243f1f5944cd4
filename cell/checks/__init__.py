"""Checks of what the cell measures: the VDI/VDE 2634-2 acceptance test, the colour check and the
pre-ICP misalignment of neighbours, scored on the virtual cell."""
