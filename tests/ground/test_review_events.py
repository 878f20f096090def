"""ground/review_events.py: a recording's warnings and errors in ``remus-ground review``."""

from __future__ import annotations

from pathlib import Path

import pytest

from ground import review as rv
from ground.review_events import RunEvent, render_warnings, warnings_of
from sitl.core.reactions import recorded_level
from sitl.recording import Recorder
from sitl.vehicle.events import Severity
from tests.ground.synthetic_runs import record_guided

DT_S = 0.01
EVENTS = [  # (t, level, text): a run with bottom contact, a fence breach and a lost pilot
    (0.3, "INFO", "MAV_CMD_COMPONENT_ARM_DISARM from 255/190 -> ACCEPTED Armed"),
    (1.5, "CRITICAL", "Lost manual control"),
    (0.5, "ERROR", "Bottom contact at 6.0 m"),
    (1.2, "WARN", "Circle fence breached (Circle 0.4 m out)"),
    (1.8, "INFO", "mode SURFACE"),
]


def _recording(path: Path, events: list[tuple[float, str, str]]) -> Path:
    """Two seconds of a vehicle holding 5 m, and the events given."""
    rec = Recorder.open(path, metadata={"test": "events"})
    for t, level, text in events:
        rec.event(t, text, level=level)
    for k in range(200):
        record_guided(rec, k * DT_S, depth_m=5.0, depth_sp_m=5.0)
    rec.close()
    return path


def test_the_warnings_and_errors_of_a_run_in_time_order(tmp_path: Path) -> None:
    got = rv.review_run(_recording(tmp_path / "run.rrd", EVENTS)).warnings
    want = [RunEvent(t_s=t, level=lv, text=x) for t, lv, x in sorted(EVENTS) if lv != "INFO"]
    assert [(e.level, e.text) for e in got] == [(e.level, e.text) for e in want], f"got {got}"
    for g, w in zip(got, want, strict=True):
        assert g.t_s == pytest.approx(w.t_s, abs=1e-9), f"want t={w.t_s} got {g.t_s}"


def test_review_prints_them_and_fails_on_them_when_asked(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = _recording(tmp_path / "run.rrd", EVENTS)
    assert rv.main_review([str(path)]) == 0, "want a review that only reports by default"
    out = capsys.readouterr().out
    assert "warnings and errors (3):" in out, f"got {out!r}"
    line = next(x for x in out.splitlines() if "fence breached" in x)
    assert "t=     1.2 s" in line, f"want the breach's time got {line!r}"
    assert "WARN" in line, f"want its level got {line!r}"
    assert rv.main_review([str(path), "--fail-on-warnings"]) == 1


def test_a_clean_run_says_none_and_passes(tmp_path: Path, capsys: pytest.CaptureFixture[str]):
    clean = [e for e in EVENTS if e[1] == "INFO"]
    path = _recording(tmp_path / "clean.rrd", clean)
    assert rv.main_review([str(path), "--fail-on-warnings"]) == 0
    assert "warnings and errors: none" in capsys.readouterr().out


def test_filter_and_lines_without_a_file() -> None:
    events = [RunEvent(t_s=2.0, level="WARN", text="b"), RunEvent(t_s=1.0, level="INFO", text="a"),
              RunEvent(t_s=0.5, level="ERROR", text="c")]  # fmt: skip
    assert [e.text for e in warnings_of(events)] == ["c", "b"]
    assert render_warnings([]) == "warnings and errors: none"
    assert render_warnings(warnings_of(events)).splitlines()[0] == "warnings and errors (2):"


@pytest.mark.parametrize(
    ("severity", "level"),
    [(Severity.EMERGENCY, "CRITICAL"), (Severity.CRITICAL, "CRITICAL"), (Severity.ERROR, "ERROR"),
     (Severity.WARNING, "WARN"), (Severity.NOTICE, "INFO"), (Severity.INFO, "INFO")],
)  # fmt: skip
def test_a_notice_is_recorded_at_its_own_level(severity: Severity, level: str) -> None:
    assert recorded_level(severity) == level, f"want {level} for {severity.name}"
