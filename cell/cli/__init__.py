"""cell.cli.main."""
