"""cell.nightly."""
