"""Progress lines: no estimate before there is anything to estimate from, then a real one."""

from __future__ import annotations

import io

from cell.progress import ProgressLine, StageProgress


def test_no_eta_before_the_first_step_then_one() -> None:
    stream = io.StringIO()
    line = ProgressLine("align", stream=stream, min_interval_s=0.0)
    line(0, 4, "starting")
    line(1, 4, "pair 1")
    line(4, 4, "done")
    first, second, last = stream.getvalue().splitlines()
    assert "ETA" not in first and "nan" not in first
    assert "ETA" in second and "nan" not in second
    assert "done in" in last


def test_each_stage_gets_its_own_line() -> None:
    progress = StageProgress("align")
    progress("sequence", 0, 2, "")
    progress("export", 0, 1, "")
    assert [line.stage for line in progress.lines.values()] == ["align sequence", "align export"]
