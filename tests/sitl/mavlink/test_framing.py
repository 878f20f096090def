"""sitl/mavlink/framing.py: the same bytes as pymavlink's pack, batched into datagrams."""

from __future__ import annotations

import struct
from dataclasses import replace
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink import framing
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.framing import MAX_BATCH_BYTES, Values, batches, frame, message, pack, values_of
from sitl.mavlink.live_snapshot import LiveSnapshot
from sitl.mavlink.snapshot import FenceView
from tests.sitl.sim_harness import Harness, flying

KEY = bytes(range(32))


def _streamed_messages() -> list[Any]:
    """Every message the vehicle can stream, from a flying vehicle (armed, GUIDED, AUTO off)."""
    h = flying(2.0)
    out: list[Any] = []
    for msgid in sorted(ENCODERS):
        msg = h.sim.message_now(msgid)
        out.extend(msg if isinstance(msg, tuple) else [] if msg is None else [msg])
    return out


def test_frames_equal_pymavlink_pack_for_every_streamed_message_and_sequence():
    msgs = _streamed_messages()
    assert len(msgs) >= len(ENCODERS) - 2, f"want nearly every encoder to give one got {len(msgs)}"
    for seq in (0, 1, 200, 255):
        for sysid in (1, 42):
            ours = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
            theirs = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=1)
            ours.seq = theirs.seq = seq
            for m in msgs:
                want, got = m.pack(theirs), pack(m, ours)
                assert got == want, f"{m.get_type()} seq {seq}: want {want.hex()} got {got.hex()}"


def _wire_values() -> list[tuple[int, Values]]:
    """Every encoder's wire values: flying in the default environment and in an ocean (with
    the DVL's bottom lock for DISTANCE_SENSOR)."""
    ocean = Harness(environment="coastal_survey", seed=3)
    ocean.core.arm()
    ocean.core.set_mode("GUIDED")
    ocean.core.set_rpm(1500)
    ocean.core.set_depth(5.0)
    ocean.run(2.0)
    full = ocean.sim.snapshot()
    assert full.nav is not None
    locked = replace(full, nav=replace(full.nav, altitude_m=15.08, altitude_range_m=(0.5, 30.0)),
                     fence=FenceView(on=2, breached=2, count=3, breach_ms=1500))  # fmt: skip
    out: list[tuple[int, Values]] = []
    for sn in (LiveSnapshot(flying(2.0).sim), LiveSnapshot(ocean.sim), locked):
        for msgid, enc in sorted(ENCODERS.items()):
            got = enc(sn)
            out.extend(
                (msgid, v) for v in (got if isinstance(got, list) else [got]) if v is not None
            )
    return out


def test_wire_frames_equal_pymavlink_pack_for_every_encoder_and_sequence():
    items = _wire_values()
    kinds = {m for m, _ in items}
    assert kinds == set(ENCODERS), (
        f"want every encoder to give values, none from {set(ENCODERS) - kinds}"
    )
    for seq in (0, 1, 200, 255):
        for sysid, compid in ((1, 1), (42, 191)):
            theirs = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid)
            theirs.seq = seq
            for msgid, values in items:
                want = message(msgid, values).pack(theirs)
                got = frame(msgid, values, seq, sysid, compid)
                assert got == want, f"{msgid} seq {seq}: want {want.hex()} got {got.hex()}"


def test_wire_order_arrays_and_extension_defaults_come_from_the_dialect():
    # BATTERY_STATUS: reordered on the wire (int32 first), a uint16[10] array, and the
    # extensions (voltages_ext, mode, fault_bitmask) left to their defaults.
    volts = [29612] + [65535] * 9
    values = (0, 0, 3, 32767, volts, 150, 12346, 13320, 63, 3600, 2)
    (back,) = mavlink.MAVLink(None).parse_buffer(frame(147, values, 9, 1, 1))
    assert back.voltages == volts, f"want {volts} got {back.voltages}"
    assert (back.current_consumed, back.energy_consumed) == (12346, 13320), f"got {back}"
    assert (back.time_remaining, back.charge_state, back.mode) == (3600, 2, 0)
    assert list(back.voltages_ext) == [0, 0, 0, 0]
    with pytest.raises(TypeError, match="BATTERY_STATUS: want 14 values got 8"):
        frame(147, values[:8], 0, 1, 1)  # battery_remaining has no default
    with pytest.raises(TypeError, match="ATTITUDE: want 7 values got 8"):
        frame(30, (0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0, 1, 1)


REPLIES = [
    mavlink.MAVLink_statustext_message(4, b"Frame: REMUS 100 torpedo", 0, 0),
    mavlink.MAVLink_statustext_message(6, b"x" * 50, 7, 2),  # a full chunk: no NUL at all
    mavlink.MAVLink_param_value_message(b"NDI_DEP_K1", 0.25, 9, 310, 12),
    mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190),
    mavlink.MAVLink_mission_item_int_message(
        1, 1, 3, 3, 16, 0, 1, 0.0, 2.0, 0.0, 0.0, 338100000, -1183900000, 5.0, 0
    ),
    mavlink.MAVLink_mission_ack_message(255, 190, 0, 0),
    mavlink.MAVLink_timesync_message(123456789, -5),
    mavlink.MAVLink_mission_item_reached_message(4),
    mavlink.MAVLink_autopilot_version_message(
        0xFFFF, 0x04050000, 0, 0, 0, b"abcdefgh", b"\0" * 8, b"12345678", 0, 0, 42, b"u" * 18
    ),
]


def test_replies_frame_as_pymavlink_packs_them_and_their_values_rebuild_them():
    for msg in REPLIES:
        for seq in (0, 77):
            theirs, ours = (mavlink.MAVLink(None, srcSystem=3, srcComponent=1) for _ in "ab")
            theirs.seq = ours.seq = seq
            want, got = msg.pack(theirs), pack(msg, ours)
            assert got == want, f"{msg.get_type()} seq {seq}: want {want.hex()} got {got.hex()}"
        again = message(msg.get_msgId(), values_of(msg))
        assert again.to_dict() == msg.to_dict(), f"want {msg} rebuilt got {again}"


def _signed_round_trip(msg: Any) -> Any:
    """``msg`` packed on a signing link, then parsed back by a peer with the same key."""
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.signing.secret_key, mav.signing.sign_outgoing, mav.signing.timestamp = KEY, True, 1
    parser = mavlink.MAVLink(None)
    parser.signing.secret_key = KEY
    (back,) = parser.parse_buffer(pack(msg, mav))
    assert back.get_signed(), "want a signed frame on a signing link"
    return back


def test_a_signed_link_keeps_pymavlink_framing():
    (msg,) = [m for m in _streamed_messages() if m.get_type() == "ATTITUDE"]
    back = _signed_round_trip(msg)
    assert back.pitch == pytest.approx(msg.pitch, rel=1e-6), f"want {msg} got {back}"
    assert back.time_boot_ms == msg.time_boot_ms


def test_a_signed_link_sends_a_value_outside_its_field_saturated_and_signed():
    wide = message(mavlink.MAVLINK_MSG_ID_RAW_IMU, (5, 40000, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1500))
    back = _signed_round_trip(wide)
    assert (back.time_usec, back.xacc, back.temperature) == (5, 32767, 1500), f"got {back}"


def test_batches_keep_order_and_stay_within_one_ethernet_frame():
    msgs = _streamed_messages() * 3
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    frames = []
    for m in msgs:
        frames.append(pack(m, mav))
        mav.seq = (mav.seq + 1) % 256
    out = batches(frames)
    assert b"".join(out) == b"".join(frames), "want every frame, in order"
    assert len(out) > 1, "want the batch split"
    assert max(map(len, out)) <= MAX_BATCH_BYTES, f"want <= {MAX_BATCH_BYTES} B datagrams"
    parser = mavlink.MAVLink(None)
    got = [m.get_type() for d in out for m in parser.parse_buffer(d) or []]
    assert got == [m.get_type() for m in msgs], "want a receiver to read them all, in order"


def test_values_outside_their_fields_are_sent_saturated_with_one_warning(caplog, monkeypatch):
    """RAW_IMU's int16 accelerations, uint8 id, a float beyond float32: clamped, not raised."""
    monkeypatch.setattr(framing, "PAYLOAD_PACKERS", {})  # framers not yet built: no warning yet
    monkeypatch.setattr(framing, "WIRE_FRAMERS", {})
    wide = (123, 40000, -40000, 5, 0, 0, 0, 0, 0, 0, 300, 1500)  # RAW_IMU: xacc, yacc, id
    clamped = (123, 32767, -32768, 5, 0, 0, 0, 0, 0, 0, 255, 1500)
    with caplog.at_level("WARNING", logger="sitl.mavlink.framing"):
        got = frame(mavlink.MAVLINK_MSG_ID_RAW_IMU, wide, 7, 1, 1)
        frame(mavlink.MAVLINK_MSG_ID_RAW_IMU, wide, 8, 1, 1)
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.seq = 7
    assert got == bytes(message(mavlink.MAVLINK_MSG_ID_RAW_IMU, clamped).pack(mav))
    texts = [r.getMessage() for r in caplog.records if "RAW_IMU" in r.getMessage()]
    assert texts == ["RAW_IMU: xacc, yacc, id out of range, sent saturated (first time only)"]
    huge = (1, 1e39, -1e39, 3.0e38, 0.0, 0.0, 0.0)  # ATTITUDE: the last fits a float32
    msg = mavlink.MAVLink(None).parse_buffer(frame(mavlink.MAVLINK_MSG_ID_ATTITUDE, huge, 0, 1, 1))
    assert (msg[0].roll, msg[0].pitch) == (float("inf"), float("-inf")), f"got {msg[0]}"
    assert msg[0].yaw == pytest.approx(3.0e38, rel=1e-7)
    with pytest.raises(struct.error):  # a wrong type is a bug, not a wide value
        frame(mavlink.MAVLINK_MSG_ID_RAW_IMU, (1, "x", *clamped[2:]), 0, 1, 1)
