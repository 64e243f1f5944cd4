"""Runs of the cell (`cell plan`, `cell run`): a section planned, its poses taken station by
station into the archive, and the run's report."""
