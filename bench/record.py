"""Where a benchmark's figures go: its one JSON line on stdout, and the same line with what
it was measured on (commit, date, cores, scale) in ``bench/results/<name>.json``, so that
the documents point at data instead of quoting figures that go stale."""

from __future__ import annotations

import json
import os
import platform
import subprocess
from datetime import UTC, datetime
from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def _commit() -> str:
    """The commit measured, ``-dirty`` where the working tree differs from it."""

    def git(*args: str) -> str:
        return subprocess.run(
            ["git", *args], cwd=RESULTS.parent, capture_output=True, text=True
        ).stdout.strip()

    commit = git("rev-parse", "--short=12", "HEAD") or "unknown"
    return commit + ("-dirty" if git("status", "--porcelain", "--untracked-files=no") else "")


def publish(name: str, figures: dict, *, scale: float | None = None) -> Path:
    """Print ``figures`` as one JSON line and write it, with its provenance, to
    ``bench/results/<name>.json``; returns that path."""
    print(json.dumps(figures))
    record = {
        "bench": name,
        "commit": _commit(),
        "date": datetime.now(UTC).isoformat(timespec="seconds"),
        "cores": os.cpu_count(),
        "machine": platform.machine(),
        "python": platform.python_version(),
        "scale": scale,
        "figures": figures,
    }
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / f"{name}.json"
    path.write_text(json.dumps(record) + "\n")
    return path
