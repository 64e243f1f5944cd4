"""The virtual room: its surfaces (plain walls, decorated sections), pigments and finishes,
built from a site file."""
