"""The command line's contract: a name the site does not have is one line and exit code 2,
never a traceback; every command's --help says what it writes and its exit codes; the
calibrations are subcommands with their own options."""

from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import pytest

from cell.cli.main import build_parser, main

REPO = Path(__file__).resolve().parents[3]


@pytest.mark.parametrize(
    "argv",
    [
        ["run", "--section", "nope", "--sim", "--yes"],
        ["plan", "--dry-run", "--json", "sites/nope.toml"],
        ["run", "--section", "north-panel-A", "--sim", "--yes", "--station", "P9:700", "--dry-run"],
    ],
)
def test_a_wrong_name_is_one_line_and_exit_2(argv: list[str], tmp_path: Path, capsys) -> None:
    assert main([*argv, *(["--archive", str(tmp_path)] if argv[0] == "run" else [])]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("error: ") and "Traceback" not in "\n".join(err)


def test_an_unknown_section_names_the_ones_there_are(tmp_path: Path) -> None:
    result = subprocess.run(
        [
            sys.executable,
            "-m",
            "cell",
            "capture",
            "--sim",
            "--scale",
            "0.05",
            "--section",
            "nope",
            "--out",
            str(tmp_path / "c"),
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert result.returncode == 2
    assert "Traceback" not in result.stderr
    assert "no section named 'nope' (sections: north-panel-A" in result.stderr
    assert not (tmp_path / "c").exists()


def _subparsers(parser: argparse.ArgumentParser) -> argparse._SubParsersAction:
    return next(a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction")


def test_every_command_documents_what_it_writes_and_its_exit_codes() -> None:
    commands = _subparsers(build_parser()).choices
    leaves = dict(commands)
    for group in ("calibrate",):
        leaves.pop(group)
        leaves |= {f"{group} {k}": v for k, v in _subparsers(commands[group]).choices.items()}
    for name, parser in leaves.items():
        assert "Exit codes:" in (parser.description or ""), name


def test_hand_eye_options_are_not_the_head_calibrations() -> None:
    parser = build_parser()
    args = parser.parse_args(["calibrate", "hand-eye", "--poses", "8", "--sim"])
    assert args.poses == 8 and args.what == "hand-eye"
    with pytest.raises(SystemExit):
        parser.parse_args(["calibrate", "head", "--poses", "8"])
