"""The campaign's progress line: runs done, passing, errors, rate and time left.

On a terminal one line is redrawn in place (at most ``REDRAW_S`` apart); elsewhere (a log
file, CI) a line is printed every tenth of the campaign. Failing runs are printed above it
as they come, each with the command that replays it alone, up to ``SHOW_FAILURES`` of them.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, TextIO

from ground.campaign.columns import failure_reason

REDRAW_S = 0.5
SHOW_FAILURES = 10


def duration(seconds: float) -> str:
    """``3 h 05 min``, ``4 min 10 s``, ``12 s``."""
    if not math.isfinite(seconds):
        return "?"
    s = round(seconds)
    if s >= 3600:
        return f"{s // 3600} h {s % 3600 // 60:02d} min"
    return f"{s // 60} min {s % 60:02d} s" if s >= 60 else f"{s} s"


@dataclass(slots=True, kw_only=True)
class Progress:
    """Counts rows as they arrive and keeps the user informed."""

    total: int
    out: TextIO
    replay: str  # the replay command with "{run}" for the index
    tty: bool = False
    done: int = 0
    passed: int = 0
    errors: int = 0
    failed: list[int] = field(default_factory=list)
    _start: float = field(default_factory=time.monotonic)
    _drawn: float = -math.inf
    _tenth: int = 0

    def add(self, row: Mapping[str, Any]) -> None:
        """One finished run."""
        self.done += 1
        self.passed += bool(row["passed"])
        self.errors += bool(row["error"])
        if not row["passed"]:
            self.failed.append(int(row["run"]))
            if len(self.failed) <= SHOW_FAILURES:
                self._print(self._failure(row))
            elif len(self.failed) == SHOW_FAILURES + 1:
                self._print("(more failing runs: listed at the end and in the report)")
        self._show()

    def line(self) -> str:
        """``runs 37/200 (18 %), 35 passing, 1 error, 2.1 runs/min, ETA 4 min 10 s``."""
        took = time.monotonic() - self._start
        rate = self.done / took * 60.0 if took > 0 else 0.0
        left = (self.total - self.done) * took / self.done if self.done else math.inf
        errors = f", {self.errors} error{'s' if self.errors != 1 else ''}" if self.errors else ""
        pct = 100 * self.done // self.total if self.total else 100
        return (f"runs {self.done}/{self.total} ({pct} %), {self.passed} passing{errors}, "
                f"{rate:.1f} runs/min, ETA {duration(left)}")  # fmt: skip

    def finish(self) -> None:
        """The last line (on a terminal, ends the redrawn line)."""
        if self.tty:
            self.out.write("\r\x1b[K" + self.line() + "\n")
        elif self._tenth < 10:  # the 100 % line is not out yet
            self.out.write(self.line() + "\n")
        self.out.flush()

    def _failure(self, row: Mapping[str, Any]) -> str:
        why = failure_reason(row)
        return f"run {row['run']} FAILED ({why}): {self.replay.format(run=row['run'])}"

    def _print(self, text: str) -> None:
        self.out.write(("\r\x1b[K" if self.tty else "") + text + "\n")
        self._drawn = -math.inf  # redraw the progress line under it

    def _show(self) -> None:
        now = time.monotonic()
        if self.tty:
            if now - self._drawn >= REDRAW_S or self.done == self.total:
                self.out.write("\r\x1b[K" + self.line())
                self._drawn = now
        elif (tenth := 10 * self.done // max(self.total, 1)) > self._tenth:
            self._tenth = tenth
            self.out.write(self.line() + "\n")
        self.out.flush()
