"""Versioned JSON documents on disk (calibrations, records): written atomically, read with
errors that name the file and say what to do."""

from __future__ import annotations

import json
from pathlib import Path


def write_json_atomic(path: Path | str, document: dict) -> Path:
    """Write ``document`` to ``path`` through a ``.partial`` file renamed over it, so that a
    crash leaves the old file or the new one, never half of one; returns the path."""
    path = Path(path)
    partial = path.with_name(path.name + ".partial")
    partial.write_text(json.dumps(document, indent=1))
    partial.replace(path)
    return path


def read_json(path: Path | str, error: type[Exception], *, missing: str, damaged: str) -> dict:
    """The JSON document at ``path``; ``error("<path>: <missing>")`` if there is none,
    ``error("<path>: not valid JSON (...); <damaged>")`` if it does not parse."""
    path = Path(path)
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise error(f"{path}: {missing}") from None
    except json.JSONDecodeError as exc:
        raise error(f"{path}: not valid JSON ({exc}); {damaged}") from None
