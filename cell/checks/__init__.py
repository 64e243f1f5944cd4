"""cell.checks."""
