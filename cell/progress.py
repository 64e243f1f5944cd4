"""Progress lines for long jobs: what is being done, how far, and how long is left."""

from __future__ import annotations

import sys
import time
from typing import TextIO


class ProgressLine:
    """Prints ``[stage] done/total label  ETA``; on a terminal it rewrites one line. No ETA
    is shown until the first step is done (there is nothing to estimate it from)."""

    def __init__(
        self, stage: str, *, stream: TextIO | None = None, min_interval_s: float = 0.5
    ) -> None:
        self.stage, self.stream = stage, stream or sys.stderr
        self.started = time.monotonic()
        self._last = 0.0
        self._min_interval = min_interval_s
        self._tty = hasattr(self.stream, "isatty") and self.stream.isatty()

    def __call__(self, done: int, total: int, label: str = "") -> None:
        now = time.monotonic()
        if done < total and now - self._last < self._min_interval:
            return
        self._last = now
        elapsed = now - self.started
        text = f"[{self.stage}] {done}/{total} {label}".rstrip()
        if done >= total:
            text += f"  done in {elapsed:.1f} s"
        elif done > 0:
            text += f"  ETA {elapsed / done * (total - done):4.0f} s"
        end = "\n" if (done >= total or not self._tty) else ""
        self.stream.write(("\r" if self._tty else "") + text.ljust(72) + end)
        self.stream.flush()


class StageProgress:
    """One :class:`ProgressLine` per stage of a job, named ``job stage``; called as
    ``progress(stage, done, total, label)``."""

    def __init__(self, job: str) -> None:
        self.job = job
        self.lines: dict[str, ProgressLine] = {}

    def __call__(self, stage: str, done: int, total: int, label: str) -> None:
        self.lines.setdefault(stage, ProgressLine(f"{self.job} {stage}"))(done, total, label)
