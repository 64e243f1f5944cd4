"""cell.sim.render."""
