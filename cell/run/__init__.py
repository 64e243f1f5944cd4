"""cell.run."""
