"""cell.sim.room.virtual_room."""
