from __future__ import annotations

import contextlib
import io
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ground.commands import ACKED, Confirmation
from ground.runner import Runner, junit_xml, summary_table
from ground.scenario import parse
from ground.spawn import spawn_sitl
from ground.texts import VehicleText
from ground.vehicle import M_PER_DEG
from sitl.recording import SERIES
from tests.ground.test_cli import ROOT
from tests.sitl.rrd_read import read_column, read_scalars

PLAN = {
    "scenario": {"name": "fake-dive"},
    "step": [
        {
            "at_s": 0.0, "arm": True, "mode": "GUIDED", "rpm": 3000.0, "depth_m": 4.0,
            "expect": [{"field": "depth_m", "near": 4.0, "tol": 0.1, "within_s": 20.0,
                        "hold_s": 1.0}],
        },
        {
            "at_s": 25.0, "heading_deg": 90.0,
            "expect": [{"field": "heading_deg", "near": 90.0, "tol": 0.5, "within_s": 20.0},
                       {"field": "depth_m", "near": 40.0, "tol": 0.1, "within_s": 1.0,
                        "name": "impossible"}],
        },
        {"at_s": 50.0, "arm": False},
    ],
}  # fmt: skip


def test_runner_reports_pass_and_fail(fake, tmp_path):
    vehicle, fv = fake
    out = io.StringIO()
    report = Runner(vehicle, parse(PLAN, tmp_path / "x.toml"), out=out).run()
    by_name = {r.what: r for r in report.results}
    assert by_name["depth_m 4 (± 0.1) within 20 s, held 1 s"].passed
    assert by_name["heading_deg 90 (± 0.5, wrapped) within 20 s"].passed
    failed = by_name["impossible"]
    assert not failed.passed
    assert re.search(r"want depth_m 40 \(± 0.1\) got (3\.9|4)", failed.detail)
    assert not report.passed
    assert fv.rpm_ref == 3000.0
    assert not fv.armed
    text = out.getvalue()
    assert "ok   depth 4 m" in text
    assert "FAIL impossible" in text
    table = summary_table(report)
    assert table.endswith("fake-dive: 1 of 3 FAILED")


def test_runner_starts_steps_at_their_sim_time(fake, tmp_path):
    vehicle, _ = fake
    plan = {"scenario": {"name": "t"}, "step": [{"at_s": 0.0, "arm": True},
                                                {"at_s": 10.0, "arm": False}]}  # fmt: skip
    out = io.StringIO()
    start = vehicle.time_boot_s
    Runner(vehicle, parse(plan, tmp_path / "t.toml"), out=out).run()
    elapsed = vehicle.time_boot_s - start
    assert elapsed >= 10.0, f"want >= 10 s of sim time got {elapsed:.2f} s"
    assert "[t=  10." in out.getvalue() or "[t=  1" in out.getvalue()


LOCKSTEP_PLAN = Path(__file__).parent / "data" / "lockstep.toml"
RUN_BOUND_S = 600.0  # wall: one spawned lock-step run on a slow, loaded machine


def _spawned_run(tmp_path: Path, name: str, *extra: str) -> tuple[str, Path]:
    """``remus-ground run --spawn`` of LOCKSTEP_PLAN: (stdout without run-specific lines, rrd)."""
    record = tmp_path / f"{name}.rrd"
    proc = subprocess.run(
        [sys.executable, "-m", "ground", "run", str(LOCKSTEP_PLAN), "--spawn",
         "--record", str(record), *extra],
        capture_output=True, text=True, timeout=RUN_BOUND_S, cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 1, f"want exit 1 (one check fails on purpose): {proc.stderr}"
    lines = [ln for ln in proc.stdout.splitlines()
             if not ln.startswith(("SITL pid ", "recording: "))]  # fmt: skip
    assert "lockstep: 1 of 7 FAILED" in lines, proc.stdout
    return "\n".join(lines), record


def _trajectory(path: Path) -> dict[str, np.ndarray]:
    out = {}
    for entity in SERIES:
        t, values = read_scalars(path, entity)
        out[entity] = np.column_stack((t, values))
    t, texts = read_column(path, "/events", "TextLog:text")
    out["/events"] = np.array(sorted(set(zip(t.tolist(), texts, strict=True))), dtype=object)
    return out


@pytest.mark.integration
@pytest.mark.slow
def test_lockstep_run_prints_and_records_the_same_under_load_and_at_any_speedup(tmp_path):
    base_out, base_rrd = _spawned_run(tmp_path, "base")
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # a busy neighbour
    try:
        loaded_out, loaded_rrd = _spawned_run(tmp_path, "loaded")
    finally:
        hog.kill()
        hog.wait()
    slow_out, slow_rrd = _spawned_run(tmp_path, "speedup8", "--speedup", "8")
    for name, out in (("beside a CPU hog", loaded_out), ("at --speedup 8", slow_out)):
        assert out == base_out, f"want the same output {name}:\n{base_out}\n--- got\n{out}"
    base = _trajectory(base_rrd)
    rows = len(base["/control/depth_m"])
    # A row per step after it and one of the state at t = 0 before the first step.
    assert rows == 4201, f"want a row per step up to the disarm at t=42 s got {rows}"
    for name, path in (("beside a CPU hog", loaded_rrd), ("at --speedup 8", slow_rrd)):
        got = _trajectory(path)
        for entity, want in base.items():
            same = want.shape == got[entity].shape and bool(
                (want == got[entity]).all()
                if entity == "/events"
                else np.array_equal(want, got[entity], equal_nan=True)
            )
            assert same, f"want the same {entity} {name}: {_first_difference(want, got[entity])}"


def _first_difference(want: np.ndarray, got: np.ndarray) -> str:
    if want.shape != got.shape:
        return f"shape {want.shape} vs {got.shape}"
    for i, (a, b) in enumerate(zip(want, got, strict=True)):
        if not np.array_equal(a, b, equal_nan=a.dtype != object):
            return f"first at row {i}: want {a} got {b}"
    return "none found"


class _Clockwork:
    """A vehicle whose simulated time moves only when asked (lock-step), and which arms."""

    def __init__(self, *, says_time_s: float | None = None) -> None:
        self.time_boot_s = 0.0
        self.sleeps: list[float] = []
        #: Not said yet (0.0 until a wait reads on): the time the first timed sample gives.
        self.says_time_s = says_time_s

    def sleep_until(self, t_s: float) -> None:
        self.sleeps.append(t_s)
        self.time_boot_s = t_s

    def arm(self, *, force: bool = False) -> Confirmation:
        return ACKED

    def texts(self, start: int = 0) -> list[VehicleText]:
        return []

    def sim_time_s(self) -> float:
        return self.time_boot_s

    def wait_until(self, *args: Any, **kwargs: Any) -> None:
        if self.says_time_s is not None:
            self.time_boot_s, self.says_time_s = self.says_time_s, None

    def now_s(self) -> float:  # as ``Vehicle.now_s``: read on to the first timed sample
        self.wait_until()
        return self.time_boot_s

    def samples(self) -> contextlib.AbstractContextManager[None]:
        return contextlib.nullcontext()

    @property
    def text_count(self) -> int:
        return 0

    def __getattr__(self, name: str) -> Any:  # the other actions: not in this plan
        return lambda *args, **kwargs: pytest.fail(f"unexpected {name}{args}")


def test_a_long_wait_for_a_step_says_how_far_it_is_on_progress_only(tmp_path):
    plan = parse({"scenario": {"name": "long"}, "step": [{"at_s": 1000.0, "arm": True}]},
                 tmp_path / "t.toml")  # fmt: skip
    quiet, told = _Clockwork(), _Clockwork()
    out_quiet, out_told, progress = io.StringIO(), io.StringIO(), io.StringIO()
    Runner(quiet, plan, out=out_quiet).run()  # type: ignore[arg-type]
    Runner(told, plan, out=out_told, progress=progress,  # type: ignore[arg-type]
           progress_every_s=0.0).run()  # fmt: skip
    assert quiet.sleeps == [1000.0], f"want one wait without progress got {quiet.sleeps}"
    assert told.sleeps == [300.0, 600.0, 900.0, 1000.0], f"got {told.sleeps}"
    assert progress.getvalue().splitlines() == [
        f"remus-ground: long: t={t} s of 1000 s before 'step 0'" for t in (300, 600, 900)
    ]
    assert out_told.getvalue() == out_quiet.getvalue(), "want the same lines on out either way"
    assert "ok   arm" in out_told.getvalue()


def test_scenario_time_starts_at_the_vehicles_time_when_it_has_not_said_it_yet(tmp_path):
    """A vehicle connected to at 500 s whose HEARTBEAT came first: the steps count from 500."""
    plan = parse({"scenario": {"name": "late"}, "step": [{"at_s": 10.0, "arm": True}]},
                 tmp_path / "t.toml")  # fmt: skip
    vehicle = _Clockwork(says_time_s=500.0)
    out = io.StringIO()
    Runner(vehicle, plan, out=out).run()  # type: ignore[arg-type]
    assert vehicle.sleeps == [510.0], f"want the step at 500 + 10 s got sleeps {vehicle.sleeps}"
    assert out.getvalue().startswith("[t=   0.00 s] scenario 'late'"), out.getvalue()


GOTO_NORTH_M = 40.0
GOTO_DEPTH_M = 3.0


@pytest.mark.integration
def test_a_goto_step_flies_to_the_point_north_of_home(tmp_path):
    plan = parse({"scenario": {"name": "goto"}, "step": [
        {"at_s": 0.0, "arm": True, "mode": "GUIDED", "speed_m_s": 1.5,
         "goto": {"north_m": GOTO_NORTH_M, "east_m": 0.0, "depth_m": GOTO_DEPTH_M},
         "expect": [{"field": "wp_dist_m", "near": GOTO_NORTH_M, "tol": 2.0, "within_s": 1.0},
                    {"field": "depth_target_m", "near": GOTO_DEPTH_M, "tol": 0.01,
                     "within_s": 1.0}]},
        {"at_s": 2.0, "expect": [{"field": "wp_dist_m", "below": 25.0, "within_s": 40.0}]},
    ]}, tmp_path / "goto.toml")  # fmt: skip
    sim = spawn_sitl(lockstep=True)
    try:
        home = sim.vehicle.request_message(242)  # HOME_POSITION
        out = io.StringIO()
        report = Runner(sim.vehicle, plan, out=out).run()
        tel = sim.vehicle.telemetry
    finally:
        sim.stop()
    assert report.passed, out.getvalue()
    assert "goto 40 m N, 0 m E of home at 3 m" in out.getvalue(), out.getvalue()
    want_lat = home.latitude * 1e-7 + GOTO_NORTH_M / M_PER_DEG
    assert tel.target_lat_deg == pytest.approx(want_lat, abs=2e-7), (
        f"want the point {GOTO_NORTH_M} m north of home echoed got {tel.target_lat_deg}"
    )
    assert tel.target_lon_deg == pytest.approx(home.longitude * 1e-7, abs=2e-7)


def test_junit_xml_has_a_case_per_result_and_the_failures_detail():
    import xml.etree.ElementTree as ET

    from ground.runner import Report, Result, junit_xml

    report = Report(scenario="dive", results=(
        Result(step="arm", what="armed", passed=True, detail="True at t=0.10 s"),
        Result(step="dive to 5 m", what="depth_m near 5", passed=False,
               detail="want depth_m 5 (± 0.2) got 3.1 at t=30.00 s"),
        Result(step="dive to 5 m", what="mode = GUIDED", passed=True, detail="GUIDED"),
    ))  # fmt: skip
    root = ET.fromstring(junit_xml(report))
    assert (root.tag, root.get("tests"), root.get("failures")) == ("testsuites", "3", "1")
    suite = root.find("testsuite")
    assert suite is not None
    assert (suite.get("name"), suite.get("tests"), suite.get("failures")) == ("dive", "3", "1")
    cases = suite.findall("testcase")
    assert [(c.get("classname"), c.get("name")) for c in cases] == [
        ("dive.arm", "armed"), ("dive.dive to 5 m", "depth_m near 5"),
        ("dive.dive to 5 m", "mode = GUIDED"),
    ]  # fmt: skip
    failure = cases[1].find("failure")
    assert failure is not None, "want the failed check marked"
    assert failure.get("message") == "want depth_m 5 (± 0.2) got 3.1 at t=30.00 s"
    assert cases[0].find("failure") is None, "want a pass not marked failed"
    assert cases[2].find("failure") is None, "want a pass not marked failed"
    out = cases[0].find("system-out")
    assert out is not None, "want a pass's detail kept"
    assert out.text == "True at t=0.10 s", f"got {out.text!r}"


class _Talker(_Clockwork):
    """A lock-step vehicle that has said things at given times (some before the scenario)."""

    def __init__(self, said: list[VehicleText]) -> None:
        super().__init__()
        self.time_boot_s = 5.0
        self._said = said

    def texts(self, start: int = 0) -> list[VehicleText]:
        return self._said[start:]

    @property
    def text_count(self) -> int:
        return sum(t.t_s <= 5.0 for t in self._said)  # heard by the scenario's start


def test_the_vehicles_texts_are_lines_at_their_times_not_ahead_of_the_program(tmp_path):
    plan = parse({"scenario": {"name": "talk"}, "step": [{"at_s": 0.0, "arm": True},
                                                          {"at_s": 10.0, "arm": True}]},
                 tmp_path / "t.toml")  # fmt: skip
    said = [VehicleText(4.0, 6, "before the scenario"), VehicleText(7.0, 6, "Mission: 1 WP"),
            VehicleText(8.0, 4, "Fence breached"), VehicleText(99.0, 6, "still ahead")]  # fmt: skip
    out = io.StringIO()
    report = Runner(_Talker(said), plan, out=out).run()  # type: ignore[arg-type]
    want = (VehicleText(2.0, 6, "Mission: 1 WP"), VehicleText(3.0, 4, "Fence breached"))
    assert report.texts == want, "want the texts printed, at scenario times"
    suite_out = ET.fromstring(junit_xml(report)).find("testsuite/system-out")
    assert suite_out is not None, "want the texts as the JUnit suite's output"
    assert suite_out.text == ("[t=   2.00 s] INFO: Mission: 1 WP\n"
                              "[t=   3.00 s] WARNING: Fence breached")  # fmt: skip
    lines = out.getvalue().splitlines()
    assert "[t=   2.00 s]   says Mission: 1 WP" in lines, lines
    assert "[t=   3.00 s]   says WARNING: Fence breached" in lines, lines
    assert lines.index("[t=   3.00 s]   says WARNING: Fence breached") < lines.index(
        "[t=  10.00 s] step 1 (at_s=10)"
    ), "want the texts before the step that follows them"
    assert not any("before the scenario" in ln or "still ahead" in ln for ln in lines), lines


LEAK_PLAN = {
    "scenario": {"name": "leak"},
    "step": [
        {"at_s": 0.0, "params": {"FS_LEAK_ENABLE": 2}, "arm": True, "mode": "GUIDED",
         "rpm": 1500.0, "depth_m": 3.0},
        {"at_s": 20.0, "params": {"SIM_LEAK": 1},
         "expect": [{"field": "mode", "equals": "SURFACE", "within_s": 1.0}]},
        {"at_s": 25.0, "params": {"NO_SUCH_PARAM": 1}},
    ],
}  # fmt: skip


def test_a_scenario_sets_params_and_a_leak_injected_surfaces_the_vehicle(tmp_path):
    """``params`` actions, SIM_LEAK and FS_LEAK_ENABLE 2, on the in-process vehicle."""
    from ground.campaign import inprocess
    from ground.campaign.host import build_vehicle
    from ground.campaign.plan import draw_run, run_setup
    from ground.campaign.spec import load_campaign

    campaign = load_campaign(ROOT / "tests" / "ground" / "campaign" / "data" / "small.toml")
    vehicle = build_vehicle(run_setup(campaign, draw_run(campaign, 0)),
                            [inprocess.MemoryEndpoint()])  # fmt: skip
    client = inprocess.connect(vehicle, ack_timeout_s=5.0, connect_timeout_s=5.0)
    out = io.StringIO()
    try:
        client.pause()
        report = Runner(client, parse(LEAK_PLAN, tmp_path / "leak.toml"), out=out).run()
    finally:
        client.close()
        vehicle.close()
    text = out.getvalue()
    assert "ok   params FS_LEAK_ENABLE = 2" in text, text
    assert "ok   params SIM_LEAK = 1" in text, text
    surfaced = next(r for r in report.results if r.what.startswith("mode"))
    assert surfaced.passed, f"want SURFACE within 1 s of the leak: {surfaced.detail}"
    assert "says CRITICAL: Leak Detected" in text, text
    refused = [r for r in report.results if not r.passed]
    assert [r.what for r in refused] == ["params NO_SUCH_PARAM = 1"], refused
    assert "NO_SUCH_PARAM" in refused[0].detail, refused[0].detail


def _two_checks(quick_first: bool) -> dict[str, Any]:
    slow = {"field": "depth_m", "near": 4.0, "tol": 0.1, "within_s": 20.0, "hold_s": 1.0,
            "name": "slow"}  # fmt: skip
    quick = {"field": "depth_m", "above": 3.9, "within_s": 1.0, "name": "quick"}
    return {"scenario": {"name": "two"},
            "step": [{"at_s": 0.0, "arm": True, "mode": "GUIDED", "rpm": 3000.0, "depth_m": 4.0,
                      "expect": [quick, slow] if quick_first else [slow, quick]}]}  # fmt: skip


@pytest.mark.parametrize("quick_first", [False, True])
def test_a_steps_checks_each_keep_their_deadline_whatever_their_order(fake, tmp_path, quick_first):
    """A short budget after a long wait fails at its deadline, not on a late sample."""
    vehicle, _ = fake  # just connected: it has not said its time yet (the runner waits for it)
    out = io.StringIO()
    report = Runner(vehicle, parse(_two_checks(quick_first), tmp_path / "t.toml"), out=out).run()
    got = {r.what: r for r in report.results}
    want_order = ["quick", "slow"] if quick_first else ["slow", "quick"]
    assert [r.what for r in report.results] == want_order, "want the file's order"
    assert got["slow"].passed, f"want slow to pass got {got['slow'].detail}"
    assert not got["quick"].passed, f"want quick to fail at its 1 s got {got['quick'].detail}"
    text = out.getvalue()
    by = re.search(r"wait quick \(by t=([0-9.]+) s\)", text)
    failed_at = re.search(r"\[t=\s*([0-9.]+) s\]   FAIL quick", text)
    assert by is not None, text
    assert failed_at is not None, text
    assert float(failed_at[1]) == pytest.approx(float(by[1]), abs=0.01), (
        f"want quick failed at its deadline t={by[1]} s (± 0.01) got t={failed_at[1]} s:\n{text}"
    )
    lines = [s for s in text.splitlines() if "PASS" in s or "FAIL" in s]
    assert ["FAIL quick" in lines[0], "PASS slow" in lines[1]] == [True, True], (
        f"want each verdict's line at its time, in time order, got {lines}"
    )
