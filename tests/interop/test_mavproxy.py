"""MAVProxy (unmodified, default modules, headless, commands on stdin) drives the SITL.

Every assertion is on MAVProxy's own console output. One MAVProxy session per module, started
against a fresh real-time SITL; each test sends its commands and waits for MAVProxy's answer.
"""

from __future__ import annotations

import contextlib
import math
import re
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

from tests.interop.conftest import (
    SURVEY,
    Proc,
    client_env,
    free_udp_port,
    require,
    start_sitl,
)

pytestmark = pytest.mark.interop

CONNECT_S = 60.0  # wall: SITL up -> "Detected vehicle" (MAVProxy's start-up on a slow machine)
#: MAVFTP is NAKed, so PARAM_REQUEST_LIST follows after ~2 s instead of the 12 s FTP time-out.
PARAMS_AFTER_CONNECT_S = 5.0
ANSWER_S = 15.0  # wall: command -> MAVProxy prints the result (a slow, loaded machine)
TEST_BOUND_S = 300  # wall: pytest-timeout's hard stop for one test
GAIN, GAIN_VALUE = "NDI_DEP_K1", 1.375
#: The mode names MAVProxy offers for an ArduSub vehicle (pymavlink's submarine table).
ARDUSUB_MODE_NAMES = "STABILIZE, ACRO, ALT_HOLD, AUTO, GUIDED, CIRCLE, SURFACE, POSHOLD, MANUAL"
FALSE_WARNINGS = ("fence breach", "Arming checks disabled", "no link", "link 1 down",
                  "Traceback", "GPS lock lost")  # fmt: skip
#: MAVProxy's `wp list` line: "CMD FRAME LAT LON ALT p1=.. p2=.. p3=.. p4=.. cur=.. auto=..".
WP_LINE = re.compile(
    r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) (-?[\d.]+) p1=(\S+) p2=(\S+) p3=(\S+) p4=(\S+) cur="
)
COORD_TOL_DEG = 1e-7
ALT_TOL_M = 1e-3
SERVO_FULL_AHEAD = 1900  # us: rc 5 1900 passes straight through in MANUAL
#: ``guided``: 33 m north of the interop home (41.524, -70.671), 5 m down.
GUIDED_TARGET = (41.5243, -70.671)
GUIDED_DEPTH_M = 5.0
GUIDED_DISTANCE_M = 33.4
FORWARD_M = 30.0
#: The vehicle moves and turns between the position MAVProxy prints and the command: 3 m is
#: 6 deg of heading at 30 m (a wrong frame is 30 m or 60 m off).
FORWARD_TOL_M = 3.0
M_PER_DEG = 111_319.5  # ArduPilot's metres per degree of latitude
KEPT, KEPT_VALUE = "FS_GCS_TIMEOUT", 8.5


@pytest.fixture(scope="module")
def mavproxy(sitl_factory, module_tmp: Path) -> Iterator[Proc]:  # type: ignore[no-untyped-def]
    require("MAVProxy")
    port = free_udp_port()
    state = module_tmp / "mavproxy"
    state.mkdir()
    argv = [sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpin:127.0.0.1:{port}",
            f"--state-basedir={state}"]  # fmt: skip
    # The SITL first: MAVProxy reports "link 1 down" at its first link check if nothing has
    # arrived by then, which a SITL started after it (slowly, on a loaded machine) can miss.
    sitl_factory(port, speedup=1.0)
    mp = Proc.start(
        "mavproxy", argv, env=client_env(home=state), cwd=state, prompt=r"^(?:[A-Z0-9_]+> )+"
    )
    try:
        mp.expect(r"Detected vehicle 1:1", timeout=CONNECT_S)
        yield mp
    finally:
        if mp.popen.poll() is None and mp.popen.stdin is not None:
            mp.popen.stdin.close()  # EOF on stdin: MAVProxy unloads its modules and exits
            with contextlib.suppress(subprocess.TimeoutExpired):
                mp.popen.wait(5.0)  # stop() below kills it otherwise
        mp.stop()


def arm_in(mp: Proc, mode: str) -> None:
    """``mode MODE`` then ``arm throttle``, each ACCEPTED."""
    command(mp, f"mode {mode}", r"DO_SET_MODE: ACCEPTED")
    since = mp.mark()
    mp.send("arm throttle")
    mp.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", timeout=ANSWER_S, since=since)


def command(mp: Proc, text: str, answer: str, *, timeout: float = ANSWER_S) -> re.Match[str]:
    """Send one console command and wait for the line MAVProxy answers with."""
    since = mp.mark()
    mp.send(text)
    return mp.expect(answer, timeout=timeout, since=since)


@pytest.mark.timeout(TEST_BOUND_S)
def test_connects_and_names_vehicle_and_modes(mavproxy: Proc) -> None:
    mavproxy.expect(r"online system 1", timeout=ANSWER_S)
    mavproxy.expect(r"Mode MANUAL", timeout=ANSWER_S)
    hb = command(mavproxy, "status HEARTBEAT", r"HEARTBEAT \{type : (\d+), autopilot : (\d+)")
    assert hb.groups() == ("12", "3"), f"want type 12 (SUBMARINE) autopilot 3 got {hb.group(0)}"
    modes = command(mavproxy, "mode", r"Available modes:\s+(.*)$")
    assert modes.group(1).strip() == ARDUSUB_MODE_NAMES


@pytest.mark.timeout(TEST_BOUND_S)
def test_downloads_all_parameters_within_seconds(mavproxy: Proc) -> None:
    got = mavproxy.expect(r"Received (\d+) parameters", timeout=CONNECT_S)
    t_connect = mavproxy.time_of(r"Detected vehicle 1:1")
    t_params = mavproxy.time_of(r"Received \d+ parameters")
    assert t_connect is not None
    assert t_params is not None
    took = t_params - t_connect
    assert took <= PARAMS_AFTER_CONNECT_S, (
        f"want all parameters within {PARAMS_AFTER_CONNECT_S} s of connecting (MAVFTP NAK), "
        f"got {took:.1f} s"
    )
    count = int(got.group(1))
    shown = command(mavproxy, "param show ARMING_CHECK", r"^ARMING_CHECK\s+(\S+)")
    assert float(shown.group(1)) == 1.0
    since = mavproxy.mark()
    mavproxy.send("param show *")
    mavproxy.expect(r"^WP_SPD\s", timeout=ANSWER_S, since=since)
    mavproxy.settle(quiet_s=0.5, timeout=ANSWER_S)
    names = re.findall(r"^([A-Z0-9_]+)\s+-?[\d.]+", mavproxy.text(since), flags=re.M)
    assert len(set(names)) == count, f"want {count} in 'param show *' got {len(set(names))}"
    assert "NDI_DEP_K1" in names


@pytest.mark.timeout(TEST_BOUND_S)
def test_param_set_of_a_gain_then_show(mavproxy: Proc) -> None:
    mavproxy.expect(r"Received \d+ parameters", timeout=CONNECT_S)
    since = mavproxy.mark()
    mavproxy.send(f"param watch {GAIN}")  # prints every PARAM_VALUE of the gain it receives
    echo = command(mavproxy, f"param set {GAIN} {GAIN_VALUE}", rf"^> {GAIN}=(\S+)")
    assert float(echo.group(1)) == pytest.approx(GAIN_VALUE, abs=1e-6)
    # re-read from the vehicle (PARAM_REQUEST_READ), not MAVProxy's cache
    fetched = command(mavproxy, f"param fetch {GAIN}", rf"^{GAIN} = (\S+)")
    assert float(fetched.group(1)) == pytest.approx(GAIN_VALUE, abs=1e-6)
    shown = command(mavproxy, f"param show {GAIN}", rf"^{GAIN}\s+(\S+)")
    assert float(shown.group(1)) == pytest.approx(GAIN_VALUE, abs=1e-6)
    assert mavproxy.find(r"Failed to set", since=since) is None, mavproxy.tail(since)


@pytest.mark.timeout(TEST_BOUND_S)
def test_mode_guided_and_arm_throttle(mavproxy: Proc) -> None:
    command(mavproxy, "mode GUIDED", r"DO_SET_MODE: ACCEPTED")
    mavproxy.expect(r"Mode GUIDED", timeout=ANSWER_S)
    since = mavproxy.mark()
    mavproxy.send("arm throttle")
    mavproxy.expect(r"COMPONENT_ARM_DISARM: ACCEPTED", timeout=ANSWER_S, since=since)
    mavproxy.expect(r"^ARMED", timeout=ANSWER_S, since=since)


def _file_items(path: Path) -> list[list[float]]:
    rows = [ln.split("\t") for ln in path.read_text().splitlines()[1:] if ln.strip()]
    return [[float(r[3]), float(r[2]), float(r[8]), float(r[9]), float(r[10]),
             *(float(v) for v in r[4:8])] for r in rows]  # fmt: skip


def wp_load(mp: Proc, *, count: int | None = None) -> None:
    """``wp load`` of the survey, until its MISSION_ACK ACCEPTED (with ``count`` items sent)."""
    since = mp.mark()
    mp.send(f"wp load {SURVEY}")
    if count is not None:
        mp.expect(rf"Sent all {count} waypoints", timeout=ANSWER_S, since=since)
    mp.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", timeout=ANSWER_S, since=since)


def wp_list(mp: Proc, count: int) -> list[list[float]]:
    """``wp list``: the ``count`` items MAVProxy prints, as ``_file_items`` gives them."""
    since = mp.mark()
    mp.send("wp list")
    mp.expect(rf"Saved {count} waypoints", timeout=ANSWER_S, since=since)
    return [[float(v) for v in m.groups()] for ln in mp.text(since).splitlines()
            if (m := WP_LINE.match(ln))]  # fmt: skip


@pytest.mark.timeout(TEST_BOUND_S)
def test_wp_load_then_wp_list_returns_the_mission(mavproxy: Proc) -> None:
    want = _file_items(SURVEY)
    wp_load(mavproxy, count=len(want))
    got = wp_list(mavproxy, len(want))
    assert len(got) == len(want), f"want {len(want)} items in 'wp list' got {len(got)}"
    assert got[0][0] == 16, f"want item 0 = home got {got[0]}"
    assert got[0][2:4] == pytest.approx(want[0][2:4], abs=COORD_TOL_DEG)
    for seq, (g, w) in enumerate(zip(got[1:], want[1:], strict=True), start=1):
        assert g[:2] == w[:2], f"item {seq}: want cmd/frame {w[:2]} got {g[:2]}"
        assert g[2:4] == pytest.approx(w[2:4], abs=COORD_TOL_DEG), f"item {seq} lat/lon"
        assert g[4] == pytest.approx(w[4], abs=ALT_TOL_M), f"item {seq} alt"
        assert g[5:] == pytest.approx(w[5:], abs=1e-6), f"item {seq} params"


@pytest.mark.timeout(TEST_BOUND_S)
def test_wp_changealt_edits_the_mission_with_a_partial_write(mavproxy: Proc) -> None:
    """MAVProxy's ``wp changealt``: MISSION_WRITE_PARTIAL_LIST, then the vehicle's requests."""
    want = _file_items(SURVEY)
    wp_load(mavproxy)
    since = mavproxy.mark()
    mavproxy.send("wp changealt 3 -12")  # a partial write of items 3..4 (MAVProxy's range)
    mavproxy.expect(r"Got MISSION_ACK: TYPE_MISSION: ACCEPTED", timeout=ANSWER_S, since=since)
    got = wp_list(mavproxy, len(want))
    assert len(got) == len(want), f"want {len(want)} items (none added) got {len(got)}"
    assert got[3][4] == pytest.approx(-12.0, abs=ALT_TOL_M), f"want item 3 at -12 got {got[3]}"
    for seq in (2, 4, 5):
        assert got[seq][4] == pytest.approx(want[seq][4], abs=ALT_TOL_M), f"item {seq} alt"


@pytest.mark.timeout(TEST_BOUND_S)
def test_mode_auto_after_wp_load(mavproxy: Proc) -> None:
    wp_load(mavproxy)
    since = mavproxy.mark()
    mavproxy.send("mode AUTO")
    ack = mavproxy.expect(r"DO_SET_MODE: (\w+)", timeout=ANSWER_S, since=since)
    assert ack.group(1) == "ACCEPTED", mavproxy.tail(since)
    mavproxy.expect(r"Mode AUTO", timeout=ANSWER_S, since=since)


@pytest.mark.timeout(TEST_BOUND_S)
def test_no_false_warnings(mavproxy: Proc) -> None:
    mavproxy.expect(r"Received \d+ parameters", timeout=CONNECT_S)
    # the fence module judges SYS_STATUS: with the geofence on (its 300 m circle holds the
    # survey), "fence enabled" proves the breach check is live
    command(mavproxy, "param set FENCE_ENABLE 1", r"^fence enabled")
    command(mavproxy, "param show ARMING_CHECK", r"^ARMING_CHECK\s")  # the arm module's source
    out = mavproxy.text()
    for warning in FALSE_WARNINGS:
        assert warning.lower() not in out.lower(), f"MAVProxy printed {warning!r}:\n{out}"


@pytest.mark.timeout(60)
def test_rc_override_moves_the_propeller_and_rc_channels_echo_it(mavproxy: Proc) -> None:
    arm_in(mavproxy, "MANUAL")
    mavproxy.send("rc 5 1900")  # ArduSub's forward channel; MAVProxy re-sends at 10 Hz
    deadline = time.monotonic() + ANSWER_S
    while True:  # the propeller follows within a step; MAVProxy's cache within a stream period
        servo = command(mavproxy, "status SERVO_OUTPUT_RAW", r"servo3_raw : (\d+)")
        if int(servo.group(1)) == SERVO_FULL_AHEAD or time.monotonic() > deadline:
            break
        time.sleep(0.3)
    assert int(servo.group(1)) == SERVO_FULL_AHEAD, "want servo3 (propeller) at 1900 us"
    rc = command(mavproxy, "status RC_CHANNELS", r"chan5_raw : (\d+)")
    assert int(rc.group(1)) == SERVO_FULL_AHEAD
    mavproxy.send("rc 5 0")  # release
    command(mavproxy, "disarm", r"COMPONENT_ARM_DISARM: ACCEPTED")


@pytest.mark.timeout(60)
def test_guided_goes_to_the_point_and_echoes_it(mavproxy: Proc) -> None:
    arm_in(mavproxy, "GUIDED")
    lat, lon = GUIDED_TARGET
    # MAVProxy 1.8.75 sends DO_REPOSITION (QGC's "go to location") by default ...
    ack = command(mavproxy, f"guided {lat} {lon} -{GUIDED_DEPTH_M}",
                  r"Got COMMAND_ACK: DO_REPOSITION: (\w+)")  # fmt: skip
    assert ack.group(1) == "ACCEPTED", mavproxy.tail()
    # ... and MISSION_ITEM_INT with current = 2 (older MAVProxy, ArduPilot's guided request)
    mavproxy.send("set guided_use_reposition False")
    ack = command(mavproxy, f"guided {lat} {lon} -{GUIDED_DEPTH_M}",
                  r"Got MISSION_ACK: TYPE_MISSION: (\w+)")  # fmt: skip
    assert ack.group(1) == "ACCEPTED", mavproxy.tail()
    mavproxy.send("set guided_use_reposition True")
    time.sleep(1.0)  # one EXT_STAT period and a bit: the echo
    pt = command(mavproxy, "status POSITION_TARGET_GLOBAL_INT",
                 r"lat_int : (-?\d+), lon_int : (-?\d+), alt : (-?[\d.]+)")  # fmt: skip
    assert abs(int(pt.group(1)) - round(lat * 1e7)) <= 1
    assert abs(int(pt.group(2)) - round(lon * 1e7)) <= 1
    assert float(pt.group(3)) == pytest.approx(-GUIDED_DEPTH_M)
    first = int(command(mavproxy, "status NAV_CONTROLLER_OUTPUT", r"wp_dist : (\d+)").group(1))
    assert first == pytest.approx(GUIDED_DISTANCE_M, abs=3)
    time.sleep(4.0)  # real time: about 5 m closer at 1.5 m/s
    later = int(command(mavproxy, "status NAV_CONTROLLER_OUTPUT", r"wp_dist : (\d+)").group(1))
    assert later < first, f"want the vehicle closing on the point: {first} m then {later} m"
    command(mavproxy, "disarm", r"COMPONENT_ARM_DISARM: ACCEPTED")


@pytest.mark.timeout(60)
def test_guided_forward_goes_to_the_point_ahead_at_the_depth_held(mavproxy: Proc) -> None:
    arm_in(mavproxy, "GUIDED")
    pos = command(mavproxy, "status GLOBAL_POSITION_INT",
                  r"lat : (-?\d+), lon : (-?\d+).*relative_alt : (-?\d+).*hdg : (\d+)")  # fmt: skip
    lat, lon, rel_alt_mm, hdg_cdeg = (int(g) for g in pos.groups())
    # SET_POSITION_TARGET_LOCAL_NED in BODY_NED, x = 30 m: ArduSub measures it from the bow
    mavproxy.send(f"guided forward {FORWARD_M}")
    time.sleep(1.0)  # one EXT_STAT period and a bit: the echo
    pt = command(mavproxy, "status POSITION_TARGET_GLOBAL_INT",
                 r"lat_int : (-?\d+), lon_int : (-?\d+), alt : (-?[\d.]+)")  # fmt: skip
    heading = math.radians(hdg_cdeg / 100.0)
    dn = (int(pt.group(1)) - lat) * 1e-7 * M_PER_DEG
    de = (int(pt.group(2)) - lon) * 1e-7 * M_PER_DEG * math.cos(math.radians(lat * 1e-7))
    ahead = dn * math.cos(heading) + de * math.sin(heading)
    aside = -dn * math.sin(heading) + de * math.cos(heading)
    assert ahead == pytest.approx(FORWARD_M, abs=FORWARD_TOL_M), (dn, de, mavproxy.tail())
    assert abs(aside) < FORWARD_TOL_M, (dn, de)
    assert float(pt.group(3)) == pytest.approx(rel_alt_mm / 1000.0, abs=0.1), (
        "want the depth held (z = 0 is an offset in BODY_NED), not the surface"
    )
    command(mavproxy, "disarm", r"COMPONENT_ARM_DISARM: ACCEPTED")


@pytest.mark.timeout(60)
def test_reboot_is_acked_then_the_vehicle_restarts_on_the_same_link(mavproxy: Proc) -> None:
    command(mavproxy, "disarm", r"COMPONENT_ARM_DISARM: ACCEPTED")  # a reboot needs disarmed
    since = mavproxy.mark()
    mavproxy.send("reboot")
    mavproxy.expect(r"PREFLIGHT_REBOOT_SHUTDOWN: ACCEPTED", timeout=ANSWER_S, since=since)
    mavproxy.expect(r"rebooted \(boot 1\)", timeout=ANSWER_S, since=since)
    mavproxy.expect(r"Mode MANUAL", timeout=ANSWER_S, since=since)
    assert mavproxy.find(r"no link|link 1 down", since=since) is None, mavproxy.tail(since)


@pytest.mark.timeout(90)
def test_parameters_persist_across_a_sitl_restart(tmp_path: Path) -> None:
    require("MAVProxy")
    port = free_udp_port()
    state = tmp_path / "mavproxy"
    state.mkdir()
    store = tmp_path / "vehicle.parm"
    argv = [sys.executable, "-m", "MAVProxy.mavproxy", f"--master=udpin:127.0.0.1:{port}",
            f"--state-basedir={state}"]  # fmt: skip
    mp = Proc.start("mavproxy", argv, env=client_env(home=state), cwd=state,
                    prompt=r"^(?:[A-Z0-9_]+> )+")  # fmt: skip
    sitls = []
    try:
        sitls.append(start_sitl(port, speedup=1.0, cwd=tmp_path, extra=("--params", str(store))))
        mp.expect(r"Received \d+ parameters", timeout=CONNECT_S)
        mp.send(f"param watch {KEPT}")
        echo = command(mp, f"param set {KEPT} {KEPT_VALUE}", rf"^> {KEPT}=(\S+)")
        assert float(echo.group(1)) == KEPT_VALUE
        sitls.pop().stop()
        assert f"{KEPT} {KEPT_VALUE}" in store.read_text()
        since = mp.mark()
        sitls.append(start_sitl(port, speedup=1.0, cwd=tmp_path, extra=("--params", str(store))))
        # MAVProxy (udpin) learns the new process's address from its first packet: ask again
        deadline, fetched = time.monotonic() + CONNECT_S, None
        while fetched is None and time.monotonic() < deadline:
            mp.send(f"param fetch {KEPT}")
            with contextlib.suppress(AssertionError):
                fetched = mp.expect(rf"^{KEPT} = (\S+)", timeout=2.0, since=since)
        assert fetched is not None, f"want {KEPT} fetched after the restart:\n{mp.tail(since)}"
        assert float(fetched.group(1)) == KEPT_VALUE, mp.tail(since)
        boots = command(mp, "param fetch STAT_BOOTCNT", r"^STAT_BOOTCNT = (\S+)")
        assert float(boots.group(1)) == 2.0
    finally:
        for proc in sitls:
            proc.stop()
        if mp.popen.poll() is None and mp.popen.stdin is not None:
            mp.popen.stdin.close()
            with contextlib.suppress(subprocess.TimeoutExpired):
                mp.popen.wait(5.0)
        mp.stop()
