"""Stock pymavlink helpers (what ArduSub scripts use) against the SITL, client in its own process.

Asserts on what pymavlink itself reports: ``wait_heartbeat``, ``mode_mapping()``,
``flightmode``, ``motors_armed()``, and the depth it decodes from GLOBAL_POSITION_INT against
the simulated ``time_boot_ms``.
"""

from __future__ import annotations

import pytest

from tests.interop.conftest import JsonRun, free_udp_port, run_json_client

pytestmark = pytest.mark.interop

SPEEDUP = 10.0  # the dive is judged in simulated time; 60 s sim in about 6 s wall
DEPTH_M = 3.0
DEPTH_TOL_M = 0.3
DIVE_SIM_S = 40.0  # sim seconds within which the depth must be reached
HOLD_SIM_S = 10.0  # and then held (the last this-many sim seconds of the run)
SURFACE_TOL_M = 0.3  # the ignored 0xdfe target must leave the vehicle at the surface
CLIENT_WALL_S = 300.0  # wall: the whole client script on a slow machine
WALL_BUDGET_S = 150.0  # wall: the client's own bound for the dive (judged in sim time)
TEST_BOUND_S = 600  # wall: pytest-timeout's hard stop (the module's client run included)
#: pymavlink's mode_mapping_sub: ArduSub's mode numbers.
ARDUSUB_MODES = {"STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "CIRCLE": 7,
                 "SURFACE": 9, "POSHOLD": 16, "MANUAL": 19}  # fmt: skip


@pytest.fixture(scope="module")
def run(sitl_factory) -> JsonRun:  # type: ignore[no-untyped-def]
    port = free_udp_port()
    sitl = sitl_factory(port, speedup=SPEEDUP)
    args = ["--url", f"udpin:127.0.0.1:{port}", "--depth", str(DEPTH_M), "--sim-seconds",
            str(DIVE_SIM_S + HOLD_SIM_S), "--wall-budget", str(WALL_BUDGET_S)]  # fmt: skip
    return run_json_client("pymavlink_client.py", args, sitl=sitl, timeout=CLIENT_WALL_S)


@pytest.mark.timeout(TEST_BOUND_S)
def test_wait_heartbeat_sees_an_ardusub_vehicle(run: JsonRun) -> None:
    hb = run.step("heartbeat")
    assert (hb["type"], hb["autopilot"]) == (12, 3), f"want SUBMARINE/ARDUPILOTMEGA got {hb}"
    assert hb["custom_mode"] == 19, f"want MANUAL boot got {hb}"
    assert hb["flightmode"] == "MANUAL"
    assert hb["target_system"] == 1, f"want target_system 1 got {hb}"


@pytest.mark.timeout(TEST_BOUND_S)
def test_mode_mapping_is_ardusubs(run: JsonRun) -> None:
    assert run.step("mode_mapping")["mapping"] == ARDUSUB_MODES


@pytest.mark.timeout(TEST_BOUND_S)
def test_arducopter_arm_then_motors_armed(run: JsonRun) -> None:
    got = run.step("arm")
    assert got["armed"], f"want motors_armed() after arducopter_arm {got}"
    assert got["motors_armed"]
    assert not run.step("disarm")["motors_armed"], "want disarmed after arducopter_disarm"


@pytest.mark.timeout(TEST_BOUND_S)
def test_set_mode_alt_hold(run: JsonRun) -> None:
    got = run.step("set_mode")
    assert got["ok"], f"want ALT_HOLD in HEARTBEAT got {got}"
    assert got["flightmode"] == "ALT_HOLD"


@pytest.mark.timeout(TEST_BOUND_S)
def test_documented_depth_target_is_reached_in_sim_time(run: JsonRun) -> None:
    assert run.step("speed")["result"] == 0, "want DO_CHANGE_SPEED accepted (way on)"
    dive = run.step("dive")
    samples = dive["samples"]
    assert samples, f"want GLOBAL_POSITION_INT samples, got none\n{run.log}"
    t0 = samples[0][0]
    assert samples[-1][0] - t0 >= DIVE_SIM_S + HOLD_SIM_S - 1.0, f"run too short: {samples[-1]}"
    reached = next((t for t, d in samples if abs(d - DEPTH_M) <= DEPTH_TOL_M), None)
    last = f"got {samples[-1][1]} m at t={samples[-1][0] - t0:.1f}"
    assert reached is not None, f"want depth {DEPTH_M} (± {DEPTH_TOL_M}) m, {last}"
    assert reached - t0 <= DIVE_SIM_S, f"want depth reached within {DIVE_SIM_S} s, {last}"
    for t, d in samples:
        if t >= samples[-1][0] - HOLD_SIM_S:
            assert abs(d - DEPTH_M) <= DEPTH_TOL_M, (
                f"want depth {DEPTH_M} (± {DEPTH_TOL_M}) m held, got {d} m at t={t - t0:.1f}"
            )
    assert dive["position_target_alt"] == pytest.approx(-DEPTH_M, abs=1e-3), (
        f"want POSITION_TARGET_GLOBAL_INT.alt = -{DEPTH_M} got {dive['position_target_alt']}"
    )
    assert dive["mode"] == "ALT_HOLD"


@pytest.mark.timeout(TEST_BOUND_S)
def test_old_doc_mask_0xdfe_is_ignored_as_on_ardusub(run: JsonRun) -> None:
    """0xdfe sets Z_IGNORE; ArduSub's handler (``if (!z_ignore && ALT_HOLD)``) ignores it."""
    got = run.step("old_mask")
    text = "".join(got["statustexts"])
    assert "Z_IGNORE" in text, f"want a STATUSTEXT naming Z_IGNORE got {text!r}"
    assert "0x0DFB" in text
    first = run.step("dive")["samples"][0]
    assert abs(first[1]) <= SURFACE_TOL_M, f"want still at the surface, got {first[1]} m"
