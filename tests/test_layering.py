"""Import rules of the design: libraries never import the cell, and nothing on the
processing path can reach the simulator's truth."""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
LIBRARIES = ("headdriver", "colour", "planning", "alignment")
SIM_GATEWAY = REPO / "cell" / "backends.py"


def _python_files(*folders: str) -> list[Path]:
    return [p for folder in folders for p in sorted((REPO / folder).rglob("*.py"))]


def _imported_modules(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def test_libraries_never_import_cell() -> None:
    offenders = {
        str(p.relative_to(REPO)): sorted(m for m in _imported_modules(p) if m == "cell" or m.startswith("cell."))
        for p in _python_files(*LIBRARIES)
    }
    assert not {k: v for k, v in offenders.items() if v}


def test_only_the_backend_gateway_imports_the_simulator() -> None:
    sim = REPO / "cell" / "sim"
    outside = [p for p in _python_files("cell", *LIBRARIES) if sim not in p.parents and p != SIM_GATEWAY]
    offenders = [str(p.relative_to(REPO)) for p in outside if any(m.startswith("cell.sim") for m in _imported_modules(p))]
    assert offenders == []


def test_libraries_do_not_mention_truth() -> None:
    mentions = [str(p.relative_to(REPO)) for p in _python_files(*LIBRARIES) if "truth" in p.read_text().lower()]
    assert mentions == []


def test_processing_commands_do_not_load_the_simulator() -> None:
    probe = (
        "import json, sys, cell.cli.main, cell.measure.capture, cell.measure.capture_check, cell.demo.job, headdriver.capture_io; "
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('cell.sim'))))"
    )
    result = subprocess.run([sys.executable, "-c", probe], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert json.loads(result.stdout.strip().splitlines()[-1]) == []
