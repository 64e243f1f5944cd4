"""The measurement archive: its dated tree of measurements, and exports for other tools."""
