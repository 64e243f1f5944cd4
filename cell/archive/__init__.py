"""cell.archive.store."""
