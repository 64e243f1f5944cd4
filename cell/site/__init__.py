"""cell.site.model."""
