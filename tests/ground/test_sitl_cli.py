"""Every remus-ground command against one real SITL process (speedup 50, loopback).

Not ``max``: flying with its default streams, the SITL there sends tens of thousands of
messages per wall second, about what a pymavlink client parses on an idle machine. Beside
a parallel test run the client fell behind, a mission upload's requests waited behind (or
were dropped with) a full socket buffer, and the vehicle cancelled the upload. At 50x the
client has several times the headroom, and no test here waits long in simulated time.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from ground.cli import main
from ground.spawn import sitl_command
from ground.vehicle import Vehicle
from tests.ground.signals import default_sigint
from tests.ground.test_cli import ROOT, _free_udp_port

pytestmark = pytest.mark.integration
SURVEY = ROOT / "ground" / "data" / "survey.waypoints"
SPEEDUP = "50"
STOP_BOUND_S = 10.0  # wall
FIRST_FRAME_S = 120.0  # wall: start-up of a CLI process on a slow, loaded machine
SITL_UP_S = 600.0  # wall: the SITL's first HEARTBEAT (a cold compile on a slow machine)
RUN_BOUND_S = 600.0  # wall: a spawned lock-step scenario run on a slow, loaded machine
# `remus-ground run scenarios/paper.toml --spawn --record` (exit 0, "paper: all 10 passed",
# lock-step, the recording named and written) is checked once, with the review of its
# recording: tests/sitl/test_recording_e2e.py.


@pytest.fixture(scope="module")
def url() -> Iterator[str]:
    port = _free_udp_port()
    proc = subprocess.Popen(
        sitl_command(port, speedup=SPEEDUP), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin:/bin"},
    )  # fmt: skip
    try:
        # Up first (a cold cache compiles before the first HEARTBEAT), so that every
        # command's own --timeout only covers the connect.
        Vehicle.connect(f"udpin:127.0.0.1:{port}", timeout_s=SITL_UP_S).close()
        yield f"udpin:127.0.0.1:{port}"
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=STOP_BOUND_S)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def run(capsys, url: str, *argv: str) -> tuple[int, str, str]:
    code = main(["--url", url, *argv])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_status_and_watch(url, capsys):
    code, out, err = run(capsys, url, "status")
    assert code == 0, err
    assert "mode      MANUAL (disarmed)" in out
    assert "(vehicle, simulated)" in out
    code, out, _ = run(capsys, url, "watch", "--for", "0.5")
    assert code == 0
    assert out.count("\x1b[H\x1b[2J") >= 2


def test_every_setter_is_confirmed(url, capsys):
    steps = [
        (("arm",), "armed"),
        (("mode", "GUIDED"), "mode GUIDED"),
        (("rpm", "1500"), "rpm 1500 accepted"),
        (("depth", "3"), "depth 3 m accepted"),
        (("heading", "45"), "heading 45 deg accepted"),
        (("yaw-rate", "-2.5"), "yaw rate -2.5 deg/s accepted"),
        (("pitch", "4"), "pitch 4 deg accepted"),
        (("speed", "1.5"), "speed 1.5 m/s accepted"),
        (("mode", "ALT_HOLD"), "mode ALT_HOLD"),
        (("depth", "2"), "depth 2 m accepted"),
    ]
    for argv, want in steps:
        code, out, err = run(capsys, url, *argv)
        assert code == 0, f"want exit 0 for {argv} got {code}: {err}"
        assert want in out, f"want {want!r} got {out!r}"


def test_vehicle_refusals_are_one_line_with_reason(url, capsys):
    code, _, err = run(capsys, url, "mode", "ACRO")
    assert code == 1
    assert err.count("\n") == 1
    assert err.startswith("remus-ground: error: mode ACRO refused (DENIED): ")
    assert "ACRO" in err.split("DENIED")[1]
    code, _, err = run(capsys, url, "speed", "50")
    assert code == 1
    assert "speed 50 m/s refused (DENIED): " in err
    code, _, err = run(capsys, url, "rpm", "99999")
    assert code == 1
    assert err == "remus-ground: error: rpm 99999 outside +-6000 (the vehicle's max_rpm)\n"


def test_mission_upload_download_start(url, capsys, tmp_path):
    code, out, err = run(capsys, url, "mission", "upload", str(SURVEY))
    assert code == 0, err
    assert out == f"uploaded 8 items from {SURVEY}\n"
    back = tmp_path / "back.waypoints"
    code, out, err = run(capsys, url, "mission", "download", str(back))
    assert code == 0, err
    assert len(back.read_text().splitlines()) == 1 + 8
    assert run(capsys, url, "arm")[0] == 0
    code, out, err = run(capsys, url, "mission", "start")
    assert (code, out) == (0, "mission started\n"), f"want AUTO accepted got {code}: {err}"
    assert "mode      AUTO (ARMED)" in run(capsys, url, "status")[1]
    assert run(capsys, url, "disarm")[:2] == (0, "disarmed\n")
    assert run(capsys, url, "mode", "GUIDED")[0] == 0  # leave AUTO for the next tests


def test_watch_ends_cleanly_on_ctrl_c(url):
    proc = subprocess.Popen(  # -X faulthandler: a hang shows every thread's stack (SIGABRT)
        [sys.executable, "-X", "faulthandler", "-m", "ground", "--url", url, "watch"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
        env={"PYTHONPATH": str(ROOT)}, preexec_fn=default_sigint,
    )  # fmt: skip
    assert proc.stdout is not None
    seen, deadline = "", time.monotonic() + FIRST_FRAME_S
    while "depth" not in seen and time.monotonic() < deadline and proc.poll() is None:
        seen += proc.stdout.readline()  # Ctrl-C only once it is watching, however slow
    proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=STOP_BOUND_S)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        _, err = proc.communicate(timeout=STOP_BOUND_S)
        pytest.fail(f"want an exit within {STOP_BOUND_S:g} s of Ctrl-C got none; "
                    f"where each thread was:\n{err[-4000:]}")  # fmt: skip
    assert "depth" in seen + out, f"want a telemetry frame within {FIRST_FRAME_S:g} s: {err}"
    assert proc.returncode == 0, err
    assert "Traceback" not in err


@pytest.mark.slow
def test_coastal_survey_scenario_spawned_end_to_end(tmp_path):
    import xml.etree.ElementTree as ET

    report = tmp_path / "reports" / "coastal.xml"
    report.parent.mkdir()
    proc = subprocess.run(
        [sys.executable, "-m", "ground", "run", str(ROOT / "scenarios" / "coastal_survey.toml"),
         "--spawn", "--no-record", "--junit", str(report)],
        capture_output=True, text=True, timeout=RUN_BOUND_S, cwd=tmp_path,
        env={"PYTHONPATH": str(ROOT)},
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    assert "coastal_survey: all 3 passed" in proc.stdout
    assert f"JUnit report: {report}" in proc.stdout, proc.stdout[-500:]
    suite = ET.parse(report).getroot().find("testsuite")
    assert suite is not None, f"want a testsuite in {report.read_text()}"
    assert (suite.get("name"), suite.get("failures")) == ("coastal_survey", "0"), suite.attrib
    assert len(suite.findall("testcase")) == int(suite.get("tests", "-1")), "a case per result"


def _shipped(name: str, cwd: Path) -> subprocess.CompletedProcess[str]:
    """``remus-ground run scenarios/NAME.toml --spawn --no-record``."""
    return subprocess.run(
        [sys.executable, "-m", "ground", "run", str(ROOT / "scenarios" / f"{name}.toml"),
         "--spawn", "--no-record"],
        capture_output=True, text=True, timeout=RUN_BOUND_S, cwd=cwd,
        env={"PYTHONPATH": str(ROOT)},
    )  # fmt: skip


@pytest.mark.slow
def test_companion_scenario_hands_an_auto_leg_over_and_takes_it_back(tmp_path):
    """scenarios/companion.toml: NAV_GUIDED_ENABLE, a goto in AUTO, the 120 s limit, on."""
    proc = _shipped("companion", tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    assert "companion: all 6 passed" in proc.stdout
    seq4 = next(line for line in proc.stdout.splitlines() if "PASS waypoint 4 current" in line)
    t_end = float(seq4.rsplit("t=", 1)[1].rstrip(" s"))
    t_start = float(
        next(line for line in proc.stdout.splitlines() if "PASS waypoint 1 reached" in line)
        .rsplit("t=", 1)[1]
        .rstrip(" s")
    )
    assert t_end - t_start == pytest.approx(120.0, abs=0.15), (
        f"want the hand-over 120 s (± 0.15: telemetry at 10 Hz) got {t_end - t_start:.2f} s"
    )
    lines = proc.stdout.splitlines()
    said = [ln.split("] ", 1)[1].strip() for ln in lines if "   says " in ln]
    want = ["says Guided enabled: 120 s, 2..30 m deep, 200 m", "says Guided limit reached: 120 s",
            "says Mission complete: holding at the surface"]  # fmt: skip
    assert [s for s in said if s in want] == want, f"want the vehicle's texts in order got {said}"
    enabled = next(ln for ln in lines if "says Guided enabled" in ln)
    assert enabled.startswith(f"[t={t_start:7.2f} s]"), f"want it at the hand-over: {enabled}"
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"])  # a busy neighbour
    try:
        again = _shipped("companion", tmp_path)
    finally:
        hog.kill()
        hog.wait()
    run_lines = [ln for ln in lines if not ln.startswith("SITL pid ")]
    again_lines = [ln for ln in again.stdout.splitlines() if not ln.startswith("SITL pid ")]
    assert again_lines == run_lines, (
        f"want the same lines, texts among them, beside a CPU hog:\n{proc.stdout}\n--- got\n"
        f"{again.stdout}"
    )


@pytest.mark.slow
def test_the_leak_scenario_surfaces_on_an_injected_leak(tmp_path):
    """scenarios/leak.toml: FS_LEAK_ENABLE 2, SIM_LEAK 1 at 10 m, SURFACE and up."""
    proc = _shipped("leak", tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr
    assert "leak: all 3 passed" in proc.stdout
    assert "[t= 100.00 s]   says CRITICAL: Leak Detected" in proc.stdout, proc.stdout


def test_a_junit_path_that_cannot_be_written_is_refused_before_the_run(tmp_path, capsys):
    plan = tmp_path / "p.toml"
    plan.write_text('[scenario]\nname = "p"\n[[step]]\nat_s = 0\nmode = "GUIDED"\n')
    code = main(["run", str(plan), "--spawn", "--junit", str(tmp_path / "no" / "r.xml")])
    err = capsys.readouterr().err
    assert code == 1, f"want exit 1 got {code}"
    assert "--junit" in err, err
    assert "not a file in an existing directory" in err, err
    assert "Traceback" not in err


def test_run_against_url_reports_failure_exit_1(url, tmp_path, capsys):
    plan = tmp_path / "bad.toml"
    plan.write_text(
        '[scenario]\nname = "bad"\n[[step]]\nat_s = 0\nmode = "GUIDED"\n'
        '[[step.expect]]\nfield = "depth_m"\nnear = 90\ntol = 0.1\nwithin_s = 2\n'
    )
    code, out, err = run(capsys, url, "run", str(plan))
    assert code == 1
    assert "bad: 1 of 1 FAILED" in out
    assert "want depth_m 90 (± 0.1) got " in out
    assert err.count("note: running free against a vehicle that was already running") == 1, err
    assert "results, depend on timing" in err


def test_run_lockstep_against_a_running_sitl_then_lets_it_run(url, tmp_path, capsys):
    plan = tmp_path / "hold.toml"
    plan.write_text(
        '[scenario]\nname = "hold"\n[[step]]\nat_s = 0\nmode = "GUIDED"\n'
        '[[step.expect]]\nfield = "mode"\nequals = "GUIDED"\nwithin_s = 1\n'
        "[[step]]\nat_s = 2.5\nheading_deg = 10\n"
    )
    code, out, err = run(capsys, url, "run", "--lockstep", str(plan))
    assert code == 0, out + err
    assert "hold: all 1 passed" in out
    assert "[t=   2.50 s] step 1 (at_s=2.5)" in out, f"want the step at exactly 2.50 s: {out}"
    assert "note: running free" not in err
    with Vehicle.connect(url, timeout_s=10) as vehicle:
        t0 = vehicle.sim_time_s()
        vehicle.sleep(0.5)  # free-running again: time moves without anyone stepping it
        assert vehicle.sim_time_s() > t0, "want the SITL resumed after the lock-step run"


def test_run_options_are_checked(url, tmp_path, capsys):
    plan = tmp_path / "p.toml"
    plan.write_text('[scenario]\nname = "p"\n[[step]]\nat_s = 0\nmode = "GUIDED"\n')
    code, _, err = run(capsys, url, "run", str(plan), "--record", str(tmp_path / "x.rrd"))
    assert code == 1
    assert err == "remus-ground: error: --speedup, --record and --no-record go with --spawn\n"
    with pytest.raises(SystemExit) as exc:
        main(["--url", url, "run", str(plan), "--spawn", "--speedup", "0"])
    assert exc.value.code == 2
    assert "want a positive number or max, got '0'" in capsys.readouterr().err
