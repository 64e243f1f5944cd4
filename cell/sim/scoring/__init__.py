"""cell.sim.scoring.measurement."""
