"""MAVSDK (``mavsdk`` v4 Python binding, unmodified) drives the SITL.

The client runs in its own process (``mavsdk_client.py``; a native crash cannot take pytest
down) and prints what the MAVSDK API returned; every assertion is on those values.
"""

from __future__ import annotations

import math

import pytest

from tests.interop.conftest import (
    HOME,
    HOME_HEADING_DEG,
    SURVEY,
    JsonRun,
    free_udp_port,
    require,
    run_json_client,
)

pytestmark = pytest.mark.interop

SPEEDUP = 4.0  # MAVSDK times out on wall time; 4x keeps its 3 s heartbeat window easy
CLIENT_WALL_S = 300.0  # wall: the whole client script on a slow machine
TEST_BOUND_S = 600  # wall: pytest-timeout's hard stop (the module's client run included)
DEPTH_M = 2.0
DEPTH_TOL_M = 0.3
REL_ALT_VS_NED_TOL_M = 0.05  # relative altitude and NED down come from two messages
HEADING_TOL_DEG = 1.0
COURSE_TOL_DEG = 3.0
SPEED_M_S = 1.5  # the client's --speed default: the dive's, then the velocity's
SPEED_TOL_M_S = 0.3
#: In the 32 simulated seconds of the stream, starting across the course: a turn, then about
#: 1.5 m/s toward the point.
MIN_CLOSED_M = 10.0
LEVEL_TOL_DEG = 3.0
HOME_TOL_DEG = 1e-6
GCS_IDS = (245, 190)  # MAVSDK's own sysid/compid: replies must be addressed to them
#: MAVSDK decodes ArduSub modes through its Copter table: 2 ALTCTL, 4 OFFBOARD, 0 STABILIZED.
MAVSDK_MODE_NAMES = {2: "ALTCTL", 4: "OFFBOARD", 0: "STABILIZED"}
HOME_LAT, HOME_LON = (float(v) for v in HOME.split(",")[:2])


@pytest.fixture(scope="module")
def run(sitl_factory) -> JsonRun:  # type: ignore[no-untyped-def]
    require("mavsdk")
    port = free_udp_port()
    sitl = sitl_factory(port, speedup=SPEEDUP)
    args = ["--url", f"udpin://127.0.0.1:{port}", "--gain", "NDI_DEP_K1",
            "--mission", str(SURVEY), "--depth", str(DEPTH_M)]  # fmt: skip
    return run_json_client("mavsdk_client.py", args, sitl=sitl, timeout=CLIENT_WALL_S)


@pytest.mark.timeout(TEST_BOUND_S)
def test_discovers_a_submarine_on_ardupilot(run: JsonRun) -> None:
    assert run.step("start")["mavsdk_version"].startswith("4."), run.log
    run.step("discover")
    ident = run.step("identity")
    assert (ident["vehicle_type"], ident["autopilot_type"]) == ("SUBMARINE", "ARDUPILOT"), ident
    assert ident["system_id"] == 1
    assert ident["connected"]


@pytest.mark.timeout(TEST_BOUND_S)
def test_telemetry_at_the_surface(run: JsonRun) -> None:
    tel = run.step("telemetry")
    pos, att = tel["position"], tel["attitude"]
    assert pos["lat"] == pytest.approx(HOME_LAT, abs=HOME_TOL_DEG)
    assert pos["lon"] == pytest.approx(HOME_LON, abs=HOME_TOL_DEG)
    assert -DEPTH_TOL_M <= pos["rel_alt_m"] <= 0.0, f"want floating (rel alt ~ 0 m) got {pos}"
    assert abs(att["roll_deg"]) < LEVEL_TOL_DEG, att
    assert abs(att["pitch_deg"]) < LEVEL_TOL_DEG, att
    assert tel["heading_deg"] == pytest.approx(HOME_HEADING_DEG, abs=HEADING_TOL_DEG)
    assert att["yaw_deg"] == pytest.approx(HOME_HEADING_DEG, abs=HEADING_TOL_DEG)
    assert tel["battery"]["voltage_v"] > 0.0
    assert 0.0 < tel["battery"]["remaining_percent"] <= 100.0, tel["battery"]
    assert tel["health"] == {"is_global_position_ok": True, "is_local_position_ok": True,
                             "is_home_position_ok": True, "is_armable": True}  # fmt: skip
    assert tel["home"]["lat"] == pytest.approx(HOME_LAT, abs=HOME_TOL_DEG)
    assert tel["armed"] is False


@pytest.mark.timeout(TEST_BOUND_S)
def test_relative_altitude_is_minus_depth_when_submerged(run: JsonRun) -> None:
    dive = run.step("dive")
    assert dive["speed_ack"]["result"] == 0, f"want DO_CHANGE_SPEED accepted got {dive}"
    assert (dive["speed_ack"]["target_system"], dive["speed_ack"]["target_component"]) == GCS_IDS
    assert -dive["rel_alt_m"] == pytest.approx(DEPTH_M, abs=DEPTH_TOL_M), (
        f"want relative altitude -{DEPTH_M} (± {DEPTH_TOL_M}) m got {dive['rel_alt_m']}"
    )
    assert dive["rel_alt_m"] == pytest.approx(-dive["ned_down_m"], abs=REL_ALT_VS_NED_TOL_M)
    sub = run.step("telemetry_submerged")
    assert sub["position"]["rel_alt_m"] < -0.5 * DEPTH_M, sub
    assert sub["armed"] is True
    assert sub["heading_deg"] == pytest.approx(HOME_HEADING_DEG, abs=HEADING_TOL_DEG)


@pytest.mark.timeout(TEST_BOUND_S)
def test_info_returns_a_version(run: JsonRun) -> None:
    v = run.step("version")
    assert v["major"] == 4, f"want an ArduSub 4.x-compatible version got {v}"
    assert (v["major"], v["minor"], v["patch"]) != (0, 0, 0)


@pytest.mark.timeout(TEST_BOUND_S)
def test_param_reads_and_writes_a_gain(run: JsonRun) -> None:
    p = run.step("param")
    assert math.isfinite(p["before"])
    assert p["wanted"] != p["before"]
    assert p["after"] == pytest.approx(p["wanted"], abs=1e-6), p
    assert p["restored"] == pytest.approx(p["before"], abs=1e-6), p


@pytest.mark.timeout(TEST_BOUND_S)
def test_mission_raw_upload_then_download(run: JsonRun) -> None:
    m = run.step("mission")
    up, down = m["uploaded"], m["downloaded"]
    assert len(down) == len(up), f"want {len(up)} items downloaded got {len(down)}"
    assert down[0][2] == 16, f"want item 0 = home (NAV_WAYPOINT) got {down[0]}"
    assert down[0][3:5] == [round(HOME_LAT * 1e7), round(HOME_LON * 1e7)], down[0]
    assert down[1:] == up[1:], "want every uploaded item back unchanged"


@pytest.mark.timeout(TEST_BOUND_S)
def test_action_arm_and_disarm(run: JsonRun) -> None:
    assert run.step("arm")["armed"] is True
    assert run.step("disarm")["armed"] is False


@pytest.mark.timeout(TEST_BOUND_S)
@pytest.mark.parametrize("mode", sorted(MAVSDK_MODE_NAMES))
def test_mode_change_through_mavlink_direct(run: JsonRun, mode: int) -> None:
    got = run.step(f"mode_{mode}")
    ack = got["ack"]
    assert (ack["command"], ack["result"]) == (176, 0), f"want DO_SET_MODE ACCEPTED got {ack}"
    assert (ack["target_system"], ack["target_component"]) == GCS_IDS, ack
    assert got["flight_mode"] == MAVSDK_MODE_NAMES[mode], (
        f"want MAVSDK flight mode {MAVSDK_MODE_NAMES[mode]} after mode {mode} got {got}"
    )


@pytest.mark.timeout(TEST_BOUND_S)
def test_offboard_velocity_ned_steers_the_course_without_warnings(run: JsonRun) -> None:
    got = run.step("velocity")
    assert "error" not in got, got
    assert abs(got["heading_deg"] - 90.0) < COURSE_TOL_DEG, (
        f"want heading east (90 ± {COURSE_TOL_DEG} deg) after the stream got {got}"
    )
    assert got["east_m_s"] == pytest.approx(SPEED_M_S, abs=SPEED_TOL_M_S), got
    assert abs(got["north_m_s"]) < SPEED_TOL_M_S, got
    assert not [t for t in got["texts"] if "ignored" in t], (
        f"want the yaw on its course taken without a warning got {got['texts']}"
    )


@pytest.mark.timeout(TEST_BOUND_S)
def test_offboard_position_ned_is_a_goto_there(run: JsonRun) -> None:
    got = run.step("position")
    assert "error" not in got, got
    closed = got["start_m"] - got["end_m"]
    assert closed > MIN_CLOSED_M, (
        f"want the vehicle > {MIN_CLOSED_M} m closer to the point after the stream got {got}"
    )
    assert any(t.startswith("Going to ") for t in got["texts"]), got["texts"]
    assert not [t for t in got["texts"] if "ignored" in t], got["texts"]
