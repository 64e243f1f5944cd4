"""cell.sim.decoration.wall_section."""
