"""cell.measure.acquire."""
