"""`import colour` is colour-science in every context; the project's colour package is
`scancolour` (folder colour/scancolour). See docs/decisions/0001-colour-package-name.md."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PROBE = (
    "import json, colour, scancolour; "
    "print(json.dumps({'colour': colour.__file__, 'science': hasattr(colour, "
    "'SDS_COLOURCHECKERS'), "
    "'scancolour': scancolour.__file__}))"
)


def _probe(*args: str, cwd: Path, env: dict | None = None) -> dict:
    result = subprocess.run(
        [sys.executable, *args], cwd=cwd, env=env, capture_output=True, text=True, timeout=120
    )
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout.strip().splitlines()[-1])


def _is_colour_science(found: dict) -> None:
    assert found["science"], found
    assert "site-packages" in found["colour"], found
    assert not found["colour"].startswith(str(REPO / "colour")), found


def test_under_pytest_colour_is_colour_science() -> None:
    import colour
    import scancolour

    assert hasattr(colour, "SDS_COLOURCHECKERS") and hasattr(colour, "XYZ_to_Lab")
    assert Path(scancolour.__file__).parent == REPO / "colour" / "scancolour"


def test_from_repository_root_with_python_c() -> None:
    _is_colour_science(_probe("-c", PROBE, cwd=REPO))


def test_from_repository_root_with_python_m() -> None:
    found = _probe("-m", "cell", "doctor", "--json", cwd=REPO)
    assert found["colour_is_colour_science"] and "site-packages" in found["colour_module"]
    assert found["scancolour_module"] == str(REPO / "colour" / "scancolour")


def test_editable_install_from_elsewhere(tmp_path: Path) -> None:
    found = _probe("-c", PROBE, cwd=tmp_path)
    _is_colour_science(found)
    assert Path(found["scancolour"]).parent == REPO / "colour" / "scancolour"


@pytest.mark.slow
def test_regular_install(tmp_path: Path) -> None:
    """A non-editable install (built wheel) into its own folder, run from that folder."""
    source, target = tmp_path / "source", tmp_path / "installed"
    shutil.copytree(
        REPO,
        source,
        ignore=shutil.ignore_patterns(
            ".venv", ".git", "tests", "demo-output", "build", "*.egg-info", "__pycache__"
        ),
    )
    build = subprocess.run(
        [
            sys.executable,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-deps",
            "--target",
            str(target),
            str(source),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert build.returncode == 0, build.stderr
    env = {**os.environ, "PYTHONPATH": str(target)}
    found = _probe("-c", PROBE, cwd=target, env=env)
    _is_colour_science(found)
    assert Path(found["scancolour"]).parent == target / "scancolour"
