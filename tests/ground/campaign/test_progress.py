"""The progress line and the failing runs printed above it."""

from __future__ import annotations

import io

from ground.campaign.progress import SHOW_FAILURES, Progress, duration


def _row(run: int, *, passed: bool, error: str = "") -> dict[str, object]:
    return {"run": run, "passed": passed, "error": error, "failed_actions": "",
            "check.1.passed": passed, "check.2.passed": True}  # fmt: skip


def test_a_line_every_tenth_with_counts_and_failures_with_their_replay() -> None:
    out = io.StringIO()
    p = Progress(total=20, out=out, replay="replay {run}")
    for i in range(20):
        p.add(_row(i, passed=i not in (3, 7), error="boom" if i == 7 else ""))
    p.finish()
    lines = out.getvalue().splitlines()
    progress = [s for s in lines if s.startswith("runs ")]
    assert len(progress) == 10, f"want a line per tenth got {len(progress)}"
    assert progress[-1].startswith("runs 20/20 (100 %), 18 passing, 1 error,")
    assert "run 3 FAILED (check 1 failed): replay 3" in lines
    assert any(s.startswith("run 7 FAILED (boom)") for s in lines)


def test_only_the_first_failures_are_printed() -> None:
    out = io.StringIO()
    p = Progress(total=30, out=out, replay="r {run}")
    for i in range(30):
        p.add(_row(i, passed=False))
    failed = [s for s in out.getvalue().splitlines() if "FAILED" in s]
    assert len(failed) == SHOW_FAILURES
    assert len(p.failed) == 30


def test_a_terminal_gets_one_redrawn_line() -> None:
    out = io.StringIO()
    p = Progress(total=3, out=out, replay="r {run}", tty=True)
    for i in range(3):
        p.add(_row(i, passed=True))
    p.finish()
    assert out.getvalue().count("\n") == 1
    assert "\r\x1b[K" in out.getvalue()


def test_durations_read_well() -> None:
    assert [duration(s) for s in (12, 250, 11100)] == ["12 s", "4 min 10 s", "3 h 05 min"]
    assert duration(float("inf")) == "?"


def test_a_failing_run_says_what_the_vehicle_warned_of() -> None:
    out = io.StringIO()
    p = Progress(total=2, out=out, replay="r {run}")
    p.add({**_row(0, passed=False), "vehicle_warnings": "t=100.00 s Leak Detected"})
    assert ("run 0 FAILED (check 1 failed; the vehicle said: t=100.00 s Leak Detected): r 0"
            in out.getvalue().splitlines()), out.getvalue()  # fmt: skip
