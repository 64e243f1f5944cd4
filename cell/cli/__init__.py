"""The `cell` command line: one module per command, put together by :mod:`cell.cli.main`."""
