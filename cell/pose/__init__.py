"""cell.pose."""
