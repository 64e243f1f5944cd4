"""Scoring what the cell believes against the virtual truth: poses, relief and alignment (for
reports, benchmarks and tests only)."""
