"""sitl/mavlink/goto.py (in process): MAVProxy's guided request and DO_REPOSITION, their ACKs."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.geo import lat_lon_e7
from tests.sitl.sim_harness import HOME, Harness

ACCEPTED, DENIED = 0, 2
M_ACCEPTED, M_ERROR, M_UNSUPPORTED_FRAME = 0, 1, 2
TARGET_NE = (60.0, -20.0)
E7_TOL = 2  # degE7 (~2 cm)


def _item(lat, lon, alt, *, current=2, frame=3):
    return mavlink.MAVLink_mission_item_int_message(1, 1, 0, frame, 16, current, 0, 0, 0, 0, 0,
                                                     lat, lon, alt)  # fmt: skip


def _target():
    return lat_lon_e7(*TARGET_NE, origin=HOME)


def test_guided_request_acks_and_the_target_is_echoed_with_x_y_valid():
    h = Harness()
    lat, lon = _target()
    h.feed(_item(lat, lon, -6.0))
    (ack,) = h.take("MISSION_ACK")
    assert ack.type == M_ERROR, "want MAV_MISSION_ERROR outside GUIDED, as ArduSub"
    assert any("GUIDED only" in m.text for m in h.take("STATUSTEXT"))
    assert h.command(176, 1, 4).result == ACCEPTED
    h.feed(_item(lat, lon, -6.0))
    (ack,) = h.take("MISSION_ACK")
    assert (ack.type, ack.target_system, ack.target_component) == (M_ACCEPTED, 255, 190)
    h.run(0.2)
    pt = h.sim.message_now(mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT)
    assert abs(pt.lat_int - lat) <= E7_TOL
    assert abs(pt.lon_int - lon) <= E7_TOL
    assert pt.type_mask & 0b11 == 0, "want x/y valid"
    assert pt.alt == pytest.approx(-6.0)
    nco = h.sim.message_now(mavlink.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT)
    assert nco.wp_dist == round(math.hypot(*TARGET_NE))


def test_depth_change_request_and_terrain_frames():
    h = Harness()
    h.command(176, 1, 4)
    lat, lon = _target()
    h.feed(_item(0, 0, -4.0, current=3))
    assert h.take("MISSION_ACK")[0].type == M_ACCEPTED
    h.run(0.01)
    assert h.core.targets().depth == 4.0
    h.feed(_item(lat, lon, 5.0, frame=10))
    assert h.take("MISSION_ACK")[0].type == M_UNSUPPORTED_FRAME


def test_reposition_needs_guided_or_the_change_mode_flag():
    h = Harness()
    lat, lon = _target()

    def reposition(flags, alt=-3.0, radius=math.nan):
        h.take()
        h.feed(mavlink.MAVLink_command_int_message(1, 1, 6, 192, 0, 0, -1, flags, radius,
                                                   math.nan, lat, lon, alt))  # fmt: skip
        return h.take("COMMAND_ACK")[0].result

    assert reposition(0) == DENIED
    assert reposition(1, radius=25.0) == ACCEPTED
    assert h.core.mode.name == "GUIDED"
    assert h.core.guided.target.radius_m == 25.0
    h.core.set_depth(7.0)
    assert reposition(0, alt=math.nan) == ACCEPTED
    assert h.core.guided.target.depth == 7.0, "want alt NaN to keep the depth target"
