"""Procedural decoration of the virtual room's wall sections: layout, relief, craquelure and
paint (:class:`cell.sim.decoration.wall_section.Decoration`)."""
