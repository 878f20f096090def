"""ground/review_nav.py: the navigation error of a recording made in an ocean, and its report."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from autopilot.state import I_X, I_Y
from ground import review as rv
from sitl import recording
from sitl.core import simulation

RUN_STEPS = 3000  # 30 s; the navigation is recorded every 10 steps (10 Hz), k = 3000 included


def _record(path: Path, environment: str | None) -> tuple[float, float]:
    rec = recording.Recorder.open(path, metadata={})
    sim = simulation(environment=environment, seed=2, recorder=rec)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(RUN_STEPS)
    nav, s = sim.estimate(), sim.state
    sim.close()
    return math.hypot(nav.north - s[I_X], nav.east - s[I_Y]), nav.pos_sd_m


def test_review_reports_the_recorded_navigation_error(tmp_path: Path, capsys):
    path = tmp_path / "ocean.rrd"
    final, sd = _record(path, "coastal_survey")
    steps, nav = rv.review_file(path)
    assert steps, "want the step table as well"
    assert nav is not None, "want the navigation error of a run in an ocean"
    assert nav.final_m == pytest.approx(final, abs=1e-9), f"want {final} got {nav.final_m}"
    assert nav.final_sd_m == pytest.approx(sd, abs=1e-9)
    assert nav.t_final_s == pytest.approx(RUN_STEPS * 0.01)
    assert nav.max_m >= nav.final_m
    assert rv.main_review([str(path)]) == 0
    out = capsys.readouterr().out
    assert "navigation error (|estimate - truth|): max" in out, out


def test_no_navigation_error_in_the_default_environment(tmp_path: Path):
    path = tmp_path / "still.rrd"
    _record(path, None)
    _, nav = rv.review_file(path)
    assert nav is None, f"want no navigation series without an ocean got {nav}"
