"""sitl/mavlink/state_telemetry.py: plan rows from the dialect, a step's inputs, the vehicle."""

from __future__ import annotations

import itertools
import math
from collections import defaultdict

import numpy as np
import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.guidance import Point
from autopilot.mission_executor import Surface, Waypoint
from autopilot.state import I_THETA
from sitl.mavlink import state_frames as sf
from sitl.mavlink import vehicle as vehicle_module
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.live_snapshot import LiveSnapshot
from sitl.mavlink.pilot_telemetry import DEFAULT_SERVO_FUNCTIONS
from sitl.mavlink.state_telemetry import (
    BITS,
    OCEAN_IDS,
    SLOT_IDS,
    StateFramer,
    framed_bits,
    inputs,
    plan_row,
    servo_outputs,
)
from sitl.vehicle.guided import GotoTarget
from tests.sitl.sim_harness import Harness


def test_a_plan_row_is_the_dialects_wire_order_types_and_crc_extra():
    row = plan_row(mavlink.MAVLINK_MSG_ID_VFR_HUD)  # wire order: the floats first
    cls = mavlink.MAVLink_vfr_hud_message
    assert row[sf.P_CRC_EXTRA] == cls.crc_extra, f"want {cls.crc_extra} got {row[sf.P_CRC_EXTRA]}"
    n = row[sf.P_N]
    wire = [cls.fieldnames[i] for i in row[sf.P_INDEX : sf.P_INDEX + n]]
    assert wire == list(cls.ordered_fieldnames), f"want {cls.ordered_fieldnames} got {wire}"
    types = list(row[sf.P_TYPE : sf.P_TYPE + n])
    want = [sf.T_F32] * 4 + [sf.T_I16, sf.T_U16]  # airspeed..climb, heading, throttle
    assert types == want, f"want {want} got {types}"


def test_arrays_are_flattened_in_wire_order_and_chars_are_bytes():
    row = plan_row(mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET)  # q[4] after time_boot_ms on the wire
    n = row[sf.P_N]
    assert n == 10, f"want 7 fields with q flattened to 4 (10) got {n}"
    got = list(row[sf.P_INDEX : sf.P_INDEX + n])
    want = [0, 2, 3, 4, 5, 6, 7, 8, 9, 1]  # time, q0..q3, rates, thrust, then type_mask
    assert got == want, f"want the values' indexes {want} got {got}"
    row = plan_row(mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT)  # time, value, name[10]
    types = list(row[sf.P_TYPE : sf.P_TYPE + row[sf.P_N]])
    assert types == [sf.T_U32, sf.T_F32] + [sf.T_U8] * 10, f"got {types}"


def test_messages_longer_than_a_row_are_refused():
    with pytest.raises(ValueError, match="a row holds"):
        plan_row(mavlink.MAVLINK_MSG_ID_STATUSTEXT)  # text[50]


def test_inputs_add_the_estimated_current_in_an_ocean():
    calm = Harness().core
    ocean = Harness(environment="coastal_survey", seed=1).core
    ocean.step(200)
    c = inputs(calm, 5, 5000, servo_outputs(DEFAULT_SERVO_FUNCTIONS))
    o = inputs(ocean, 5, 5000, servo_outputs(DEFAULT_SERVO_FUNCTIONS))
    assert c[15:17] == (0.0, 0.0), f"want no current in still water got {c[15:17]}"
    assert (o[0] == ocean.measurement).all(), "want the state the vehicle knows (its estimate)"
    assert o[0] is not ocean.measurement, "want a copy: a block may frame it later"
    assert np.hypot(*o[15:17]) > 0.0, f"want the estimated current in an ocean got {o[15:17]}"


def test_inputs_carry_the_truth_the_command_and_the_outputs():
    calm = Harness().core
    ocean = Harness(environment="coastal_survey", seed=1).core
    for sim in (calm, ocean):
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_rpm(1200)
        sim.step(150)
    c = inputs(calm, 5, 5000, servo_outputs([33, 19]))
    o = inputs(ocean, 5, 5000, servo_outputs(DEFAULT_SERVO_FUNCTIONS))
    assert c[1] is c[0], "want the state itself as the truth without an ocean (no second copy)"
    assert (o[1] == ocean.s).all(), "want the truth"
    assert o[1] is not ocean.s, "want a copy of the truth: a block may frame it later"
    assert not (o[1] == o[0]).all(), "want the truth beside the estimate in an ocean"
    cmd = ocean.command
    assert o[4:7] == (cmd.delta_s, cmd.delta_r, cmd.n), f"want {cmd} got {o[4:7]}"
    assert list(c[17]) == [33, 19, 0, 0, 0, 0, 0, 0], f"want 8 outputs, padded got {c[17]}"
    assert c[18] is calm.model.coeffs, "want the plant's coefficients (the IMU)"


def test_an_ocean_leaves_the_depth_sensor_and_the_gps_to_python():
    calm = framed_bits(Harness().core)
    ocean = framed_bits(Harness(environment="coastal_survey", seed=1).core)
    assert set(calm) == set(SLOT_IDS), f"want every slot without an ocean got {sorted(calm)}"
    assert set(calm) - set(ocean) == OCEAN_IDS, f"want {sorted(OCEAN_IDS)} left to Python"


def _fly(h: Harness) -> list:
    """MANUAL with a pilot, GUIDED, a goto, AUTO, a low battery and a failsafe; returns what
    the vehicle sent."""
    sim = h.core
    sim.rc_override([1600, None, 1450, None, 1700])  # MANUAL: no target echoes, RC not trims
    h.run(1.2)
    assert sim.arm().ok
    assert sim.set_mode("GUIDED").ok
    sim.set_rpm(1400)
    sim.set_depth(4.0)
    h.run(2.0)
    assert sim.goto(GotoTarget(position=Point(north=60.0, east=20.0), depth=3.0)).ok
    h.run(2.0)  # the goto's guidance and waypoint
    sim.set_mission((Waypoint(position=Point(north=-40.0, east=30.0), depth=2.0), Surface()))
    assert sim.start_mission().ok
    h.run(2.0)  # AUTO: the mission's item and guidance
    assert sim.set_battery_charge(0.05).ok
    sim.set_failsafe("gcs", active=True)
    h.run(1.5)  # CRITICAL, nearly empty
    return h.take()


def _by_id(msgs: list) -> dict[int, list[bytes]]:
    out: dict[int, list[bytes]] = defaultdict(list)
    for m in msgs:
        out[m.get_msgId()].append(bytes(m.get_payload()))
    return out


@pytest.mark.parametrize("environment", [None, "coastal_survey"])
def test_the_vehicle_sends_what_the_python_encoders_send(monkeypatch, environment):
    got = _fly(Harness(environment=environment, seed=3))
    monkeypatch.setattr(vehicle_module, "STATE_BITS", {})
    want = _fly(Harness(environment=environment, seed=3))
    assert len(got) == len(want), f"want {len(want)} messages got {len(got)}"
    g, w = _by_id(got), _by_id(want)
    for msgid in SLOT_IDS:  # 8.7 s: at least 6 of a 1 Hz message
        assert len(w[msgid]) >= 6, f"want the message {msgid} streamed got {len(w[msgid])}"
    hb = [(m.custom_mode, m.system_status) for m in want if m.get_type() == "HEARTBEAT"]
    assert {19, 4, 3} <= {mode for mode, _ in hb}, f"want MANUAL, GUIDED and AUTO got {hb}"
    assert hb[-1][1] == mavlink.MAV_STATE_CRITICAL, f"want the failsafe got {hb}"
    differ = [m for m in w if g[m] != w[m]]
    assert not differ, f"want the same payloads of every message got different {differ}"
    seqs = [m.get_seq() for m in got]
    gaps = [(a, b) for a, b in itertools.pairwise(seqs) if b != (a + 1) % 256]
    assert not gaps, f"want consecutive sequence numbers got jumps {gaps[:5]}"


def test_a_frame_left_out_takes_no_sequence_number():
    """RAW_IMU and SCALED_IMU2 at the pitch guard (no reading): the next message is seq + 1."""
    h = Harness()
    h.run(0.5)
    h.take()
    sim, link = h.core, h.link
    step = inputs(sim, 500, 0, servo_outputs(DEFAULT_SERVO_FUNCTIONS))
    step[1][I_THETA] = math.radians(85.0)  # x is the truth here: the state beyond the guard
    mask = BITS[mavlink.MAVLINK_MSG_ID_RAW_IMU] | BITS[mavlink.MAVLINK_MSG_ID_SCALED_IMU2]
    mask |= BITS[mavlink.MAVLINK_MSG_ID_ATTITUDE]
    seq = link.mav.seq
    link.send_state(StateFramer(), [(mask, step)])
    link.send_values([(mavlink.MAVLINK_MSG_ID_HEARTBEAT, ENCODERS[0](LiveSnapshot(h.sim)))])
    got = [(m.get_type(), m.get_seq()) for m in h.take()]
    want = [("ATTITUDE", seq), ("HEARTBEAT", (seq + 1) % 256)]
    assert got == want, f"want {want} got {got}"


def test_a_step_with_compiled_and_python_messages_leaves_in_one_datagram():
    h = Harness()  # a finite speed-up: every step's telemetry is sent at once
    datagrams: list[bytes] = []
    send = h.cap.send

    def counting(data: bytes, addr: object) -> None:
        datagrams.append(data)
        send(data, addr)

    h.cap.send = counting  # type: ignore[method-assign]
    while h.core.k % 50 != 49:
        h.sim.step()
    datagrams.clear()
    h.sim.step()  # k = 50n: the 2 Hz and 10 Hz groups, compiled and Python messages
    ids = {m.get_msgId() for m in h.take()}
    assert {mavlink.MAVLINK_MSG_ID_ATTITUDE, mavlink.MAVLINK_MSG_ID_SYS_STATUS} <= ids, (
        f"want both kinds at step {h.core.k} got {sorted(ids)}"
    )
    assert len(datagrams) == 1, f"want one datagram at step {h.core.k} got {len(datagrams)}"


def test_parameters_reach_the_compiled_frames_at_once():
    """SERVO1_FUNCTION and SURFACE_DEPTH change what the framer streams (no cached copy)."""
    h = Harness()  # floating disarmed at 8.5 cm: within the default 50 cm of SURFACE_DEPTH
    h.run(1.0)
    before = h.take()
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"SERVO1_FUNCTION", 0.0, 4))
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"SURFACE_DEPTH", -5.0, 9))
    h.run(1.0)
    after = h.take()

    def last(msgs: list, kind: str) -> object:
        found = [m for m in msgs if m.get_type() == kind]
        assert found, f"want {kind} streamed at t={h.core.t:.2f} s"
        return found[-1]

    assert last(before, "SERVO_OUTPUT_RAW").servo1_raw == 1500, "want the stern plane centred"
    assert last(after, "SERVO_OUTPUT_RAW").servo1_raw == 0, "want output 1 off (function 0)"
    assert last(before, "GPS_RAW_INT").fix_type == 3, "want a fix within 50 cm"
    got = last(after, "GPS_RAW_INT").fix_type
    assert got == 1, f"want no fix below SURFACE_DEPTH -5 cm got {got} at t={h.core.t:.2f} s"
