"""sitl/mavlink/vehicle.py (in process): plant faults, parameters, scripts, MAVFTP, missions."""

from __future__ import annotations

import itertools
import math
from typing import Any

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.link import Link
from sitl.mavlink.script import build_message
from sitl.mavlink.streams import StreamTable
from tests.sitl.sim_harness import Harness, _Capture


def test_plant_fault_gives_safe_state_and_keeps_answering():
    h = Harness()
    h.command(400, 1)
    h.core.s[10] = math.radians(85)  # past the Euler guard
    h.run(0.02)
    assert not h.core.armed
    assert h.core.mode.value == 9
    assert h.core.s[8] < 0.2, "want reset floating at the surface"
    assert any("Plant fault" in t.text for t in h.take("STATUSTEXT"))
    assert h.command(400, 1).result == 0


def test_param_set_applies_gain_to_next_step():
    h = Harness()
    old = h.core.gains.depth_k1
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"NDI_DEP_K1", old * 2.0, 9))
    assert h.core.gains.depth_k1 == pytest.approx(old * 2.0, rel=1e-6)
    (pv,) = h.take("PARAM_VALUE")
    assert pv.param_value == pytest.approx(old * 2.0, rel=1e-6)


def test_param_sets_are_recorded_as_events_but_the_lock_step_clock_is_not():
    h = Harness()
    events: list[str] = []

    class Events(type(h.core.recorder)):  # type: ignore[misc]
        def event(self, t: float, text: str, *, level: str = "INFO") -> None:
            events.append(text)

    h.core.recorder = Events()
    for name, value in ((b"SIM_PAUSE", 1.0), (b"SIM_STEP", 100.0), (b"FS_GCS_ENABLE", 0.0)):
        h.feed(mavlink.MAVLink_param_set_message(1, 1, name, value, 9))
    assert events == ["param SIM_PAUSE = 1", "param FS_GCS_ENABLE = 0"], f"got {events}"


def test_bad_param_set_echoes_old_value_and_explains():
    h = Harness()
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"FS_GCS_ENABLE", 9.0, 2))
    (pv,) = h.take("PARAM_VALUE")
    assert pv.param_value == 2.0
    assert any("refused" in t.text for t in h.take("STATUSTEXT"))


def test_int_params_have_int_types():
    h = Harness()
    h.feed(mavlink.MAVLink_param_request_read_message(1, 1, b"SYSID_THISMAV", -1))
    (pv,) = h.take("PARAM_VALUE")
    assert pv.param_type == 4
    assert pv.param_value == 1.0


def test_script_applies_at_exact_step():
    arm = build_message({"type": "COMMAND_LONG", "command": 400, "param1": 1}, target=(1, 1))
    h = Harness(script=[(50, arm)])
    h.run(0.5)
    assert not h.core.armed
    h.run(0.01)
    assert h.core.armed


def test_mavftp_is_nakked():
    h = Harness()
    payload = [0] * 251
    payload[3] = 4  # OpenFileRO
    h.feed(mavlink.MAVLink_file_transfer_protocol_message(0, 1, 1, payload))
    (ftp,) = h.take("FILE_TRANSFER_PROTOCOL")
    assert ftp.payload[3] == 129
    assert ftp.payload[12] == 10


def test_mission_request_list_counts_home_only():
    h = Harness()
    for mission_type, want in ((0, 1), (1, 0), (2, 0)):
        h.feed(mavlink.MAVLink_mission_request_list_message(1, 1, mission_type))
        (mc,) = h.take("MISSION_COUNT")
        assert mc.count == want, f"type {mission_type}: want {want} got {mc.count}"


def test_timesync_reply_carries_sim_clock():
    h = Harness()
    h.run(1.0)
    h.feed(mavlink.MAVLink_timesync_message(0, 12345))
    (ts,) = h.take("TIMESYNC")
    assert ts.ts1 == 12345
    assert ts.tc1 == round(1.0e9)


def _origin_e7(h):
    o = h.core.origin
    return round(o.lat_deg * 1e7), round(o.lon_deg * 1e7)


def test_gps_global_origin_is_sent_on_request():
    h = Harness()
    h.run(1.0)
    h.feed(mavlink.MAVLink_command_long_message(1, 1, 512, 0, 49, 0, 0, 0, 0, 0, 0))
    (origin,) = h.take("GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == _origin_e7(h)
    assert origin.altitude == round(h.core.origin.alt_m * 1000.0)
    assert origin.time_usec == 1_000_000, "want the simulated clock (us since boot)"


def test_set_gps_global_origin_is_answered_with_the_origin_in_force():
    h = Harness()
    lat, lon = _origin_e7(h)
    h.feed(mavlink.MAVLink_set_gps_global_origin_message(1, lat, lon, 0, 0))
    (origin,) = h.take("GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == (lat, lon)
    assert not h.take("STATUSTEXT"), "want the same origin accepted quietly"
    h.feed(mavlink.MAVLink_set_gps_global_origin_message(1, lat + 10_000, lon, 0, 0))
    (origin,) = h.take("GPS_GLOBAL_ORIGIN")
    assert (origin.latitude, origin.longitude) == (lat, lon), "want the origin unchanged"
    texts = "".join(t.text for t in h.take("STATUSTEXT"))  # its 50-character chunks
    assert "SET_GPS_GLOBAL_ORIGIN refused: the origin is fixed at start" in texts, texts


def test_scaled_pressure2_consistent_with_depth():
    h = Harness()
    h.core.s[8] = 10.0
    msg = h.sim.message_now(137)
    want = 1013.25 + 1030 * 9.81 * 10.0 / 100.0
    assert msg.press_abs == pytest.approx(want, abs=0.01)


def test_blocks_of_steps_send_what_single_steps_send_at_the_same_instants():
    script = [(k, build_message(m, target=(1, 1))) for k, m in (
        (10, {"type": "COMMAND_LONG", "command": 400, "param1": 1}),
        (20, {"type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4}),
        (33, {"type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1,
              "param3": 25}),
        (47, {"type": "SET_POSITION_TARGET_GLOBAL_INT", "coordinate_frame": 6,
              "type_mask": 0x0DFB, "alt": -5.0}),
    )]  # fmt: skip
    single, block = Harness(script=script), Harness(script=script)
    steps = 1200
    for _ in range(steps):
        single.sim.step()
    runs = 0
    while block.core.k < steps:
        block.sim.step(min(50, steps - block.core.k))
        runs += 1
    # 24 blocks of 50, and those the scripted messages and the events they cause end early:
    # telemetry due inside a block (10 Hz and slower) does not end it
    assert runs <= steps // 50 + 6, f"want blocks of 50 steps got {runs} calls for {steps} steps"
    want = [m.get_msgbuf() for m in single.take()]
    got = [m.get_msgbuf() for m in block.take()]
    assert len(got) == len(want), f"want {len(want)} messages got {len(got)}"
    assert got == want, "want the same messages, bytes and order, as single steps"
    assert (block.core.state == single.core.state).all(), "want the same trajectory"


def test_blocks_read_the_network_every_max_steps_steps_or_a_block_later():
    h = Harness()
    reads: list[int] = []
    poll = h.sim.links.poll

    def counted():  # the step each read happens at
        reads.append(h.core.k)
        return poll()

    h.sim.links.poll = counted
    while h.core.k < 2000:
        h.sim.step(50)
    gaps = [b - a for a, b in itertools.pairwise(reads)]
    assert reads[0] == 0, f"want the first read at step 0 got {reads[0]}"
    assert len(gaps) >= 19, f"want a read every 50-99 steps of 2000 got reads at {reads}"
    assert min(gaps) >= 50, f"want reads 50 steps apart or more got gaps {gaps}"
    assert max(gaps) <= 99, f"want reads within 99 steps (a block after 50) got gaps {gaps}"
    reads.clear()
    for _ in range(20):
        h.sim.step()  # single steps (finite speed-ups): every step reads
    assert len(reads) == 20, f"want 20 reads for 20 single steps got {len(reads)}"


def test_held_blocks_send_the_single_steps_messages_in_full_datagrams_of_whole_frames():
    """At --speedup max a block's compiled frames are framed in one call: still <= 1472 B."""
    from sitl.mavlink.framing import MAX_BATCH_BYTES

    single, block = Harness(), Harness()
    block.sim.hold_telemetry(True)
    sizes: list[int] = []
    send = block.cap.send

    def counting(data: bytes, addr: object) -> None:
        sizes.append(len(data))
        send(data, addr)

    block.cap.send = counting  # type: ignore[method-assign]
    for sim in (single.core, block.core):
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_rpm(1500)
    steps = 1200
    for _ in range(steps):
        single.sim.step()
    while block.core.k < steps:
        block.sim.step(min(50, steps - block.core.k))
    block.sim.flush_telemetry()
    want = [m.get_msgbuf() for m in single.take()]
    got = [m.get_msgbuf() for m in block.take()]
    assert got == want, f"want the single steps' {len(want)} messages got {len(got)}, or others"
    assert max(sizes) <= MAX_BATCH_BYTES, f"want <= {MAX_BATCH_BYTES} B got {max(sizes)} B"
    assert len(sizes) * 20 < len(got), f"want full datagrams got {len(sizes)} for {len(got)}"


def _fly_single_and_blocks(
    single: Harness, block: Harness, legs: list[tuple[int, Any]]
) -> tuple[list[Any], list[bytes]]:
    """Each leg run to its step one step at a time and in blocks of 50, then its act on
    both; what each sent: (the single steps' messages, the blocks' frames)."""
    for k_end, act in legs:
        for h in (single, block):
            while h.core.k < k_end:
                if h is single:
                    h.sim.step()
                else:
                    h.sim.step(min(50, k_end - h.core.k))
            act(h)
    for h in (single, block):
        h.sim.flush_telemetry()
    return single.take(), [m.get_msgbuf() for m in block.take()]


def _first_difference(sent: list[Any], got: list[bytes]) -> str | None:
    """None where the frames are the messages' bytes, else the first difference."""
    want = [m.get_msgbuf() for m in sent]
    if len(got) != len(want):
        return f"want {len(want)} messages got {len(got)}"
    first = next((i for i, (w, g) in enumerate(zip(want, got, strict=True)) if w != g), None)
    if first is None:
        return None
    return (f"the {first}th differs: want {sent[first]} got "
            f"{mavlink.MAVLink(None).parse_buffer(got[first])[0]}")  # fmt: skip


def test_blocks_send_what_single_steps_send_through_events_modes_and_rates():
    """Blocks of steps at --speedup max send the single steps' messages, byte for byte.

    Through a goto's arrival (an event on a 10 Hz step), a disarm, a motor test (single
    steps with their own command), ATTITUDE at 50 Hz, SERVO_OUTPUT_RAW at 25 Hz and VFR_HUD
    off, held and not.
    """
    from autopilot.guidance import Point
    from sitl.core import GotoTarget

    single, block = Harness(), Harness()
    interval = lambda msgid, us: build_message(  # noqa: E731
        {"type": "COMMAND_LONG", "command": 511, "param1": msgid, "param2": us}, target=(1, 1)
    )
    legs = [
        (5, lambda h: h.feed(interval(30, 20000))),  # ATTITUDE at 50 Hz
        (7, lambda h: h.feed(interval(74, -1))),  # VFR_HUD off
        (8, lambda h: h.feed(interval(36, 40000))),  # SERVO_OUTPUT_RAW at 25 Hz: the command
        (10, lambda h: (h.core.arm(), h.core.set_mode("GUIDED"), h.core.set_rpm(1500))),
        (60, lambda h: h.core.goto(GotoTarget(position=Point(north=12.0, east=3.0), depth=1.0))),
        (2500, lambda h: h.core.disarm()),
        (2900, lambda h: (h.core.arm(), h.core.motor_test(1, 800.0))),
        (3100, lambda h: h.sim.hold_telemetry(True)),
        (3600, lambda h: None),
    ]
    sent, got = _fly_single_and_blocks(single, block, legs)
    texts = [m.text for m in sent if m.get_type() == "STATUSTEXT"]
    assert any("reached" in t for t in texts), f"want the goto's arrival got {texts}"
    differs = _first_difference(sent, got)
    assert differs is None, f"want the single steps' messages: {differs} ({texts})"
    assert (block.core.state == single.core.state).all(), "want the same trajectory"


def test_kept_blocks_send_what_single_steps_send_through_ticks_rates_and_modes():
    """Blocks whose telemetry is framed from their kept steps send the single steps' bytes.

    Drifting disarmed, then holding depth and heading armed with the pack drawn at every
    10 Hz tick (SYS_STATUS, BATTERY_STATUS), the loop's RTF changing (NAMED_VALUE_FLOAT),
    groups' rates changed (blocks framed step by step until each is due at its multiples),
    a message's own rate, a disarm under way, MANUAL (no pitch target), a disarm; held and
    not, with a second link that has no peer yet (its streams move on, nothing is sent on it).
    """
    single, block = Harness(), Harness()
    second = {}
    for h in (single, block):
        streams = StreamTable(0.01, available=set(ENCODERS))
        h.sim.links.links.append(Link(h.cap, None, ids=h.sim.ids, streams=streams))  # type: ignore[arg-type]
        # a second client on rates of its own: EXTRA1 at 25 Hz, RAW_SENSORS off
        second[id(h)] = cap = _Capture()
        streams = StreamTable(0.01, available=set(ENCODERS))
        streams.request_data_stream(10, 25.0, start=True)
        streams.request_data_stream(1, 0.0, start=True)
        h.sim.links.links.append(Link(cap, ("127.0.0.1", 2), ids=h.sim.ids, streams=streams))  # type: ignore[arg-type]
    kept = [0, 0]
    real = block.core.step_kept

    def counted(n: int, keep: Any) -> Any:
        k = block.core.k
        out = real(n, keep)
        if out is not None:
            kept[0] += 1
            kept[1] += block.core.k - k
        return out

    block.core.step_kept = counted  # type: ignore[method-assign]
    rate = lambda stream, hz: mavlink.MAVLink_request_data_stream_message(  # noqa: E731
        1, 1, stream, hz, 1
    )
    interval = lambda msgid, us: build_message(  # noqa: E731
        {"type": "COMMAND_LONG", "command": 511, "param1": msgid, "param2": us}, target=(1, 1)
    )
    legs = [
        (300, lambda h: h.sim.hold_telemetry(True)),
        (
            310,
            lambda h: (
                h.core.arm(),
                h.core.set_mode("GUIDED"),
                h.core.set_rpm(1500),
                h.core.set_depth(3.0),
                h.core.set_heading(math.radians(60)),
            ),
        ),
        (1207, lambda h: setattr(h.sim, "rtf", 123.4)),
        (1507, lambda h: h.feed(rate(10, 4))),  # EXTRA1 at 4 Hz: ATTITUDE due off phase
        (1607, lambda h: h.feed(rate(2, 10))),  # EXTENDED_STATUS 2 -> 10 Hz: 1650 next
        (1703, lambda h: h.feed(interval(147, 142857))),  # BATTERY_STATUS at 7 Hz
        (2300, lambda h: h.core.disarm()),  # under way: the next block drives no command
        (2500, lambda h: (h.core.arm(), h.core.set_mode("MANUAL"))),
        (2700, lambda h: h.sim.hold_telemetry(False)),
        (2900, lambda h: h.core.disarm()),
        (3300, lambda h: None),
    ]
    sent, got = _fly_single_and_blocks(single, block, legs)
    assert kept[1] > 2500, f"want most steps in kept blocks got {kept[1]} in {kept[0]}"
    packs = {(m.voltages[0], m.energy_consumed, m.current_consumed, m.battery_remaining)
             for m in sent if m.get_type() == "BATTERY_STATUS"}  # fmt: skip
    assert len(packs) > 20, f"want the pack drawn as the telemetry goes got {sorted(packs)}"
    differs = _first_difference(sent, got)
    assert differs is None, f"want the single steps' messages: {differs}"
    other = second[id(single)].received
    differs = _first_difference(other, [m.get_msgbuf() for m in second[id(block)].received])
    assert differs is None, f"want the single steps' messages on the second link: {differs}"
    assert len(other) > len(sent) // 2, f"want the second link's own rates got {len(other)}"
    assert block.core.s.tobytes() == single.core.s.tobytes(), "want the same trajectory"


def test_kept_plans_follow_the_streams_and_stay_bounded():
    """A link's plan is worked out again when its rates change; clients coming and going
    leave at most ``MAX_SPLITS`` plans kept."""
    from sitl.mavlink.vehicle import MAX_SPLITS

    h = Harness()
    v = h.sim
    first = v._kept_plan(h.link)
    assert first is not None, "want the default streams framed from kept steps"
    assert 2 not in first[0].tolist(), f"want no 2-step interval by default got {first[0]}"
    h.link.streams.set_interval(30, 20000)  # ATTITUDE at 50 Hz: every 2nd step
    again = v._kept_plan(h.link)
    assert again is not None, "want the new rates framed from kept steps too"
    assert 2 in again[0].tolist(), f"want the new rate got {again[0]}"
    for i in range(3 * MAX_SPLITS):
        link = Link(h.cap, ("127.0.0.1", 1000 + i), ids=v.ids,  # type: ignore[arg-type]
                    streams=StreamTable(0.01, available=set(ENCODERS)))  # fmt: skip
        assert v._kept_plan(link) is not None
        assert len(v._kept_plans) <= MAX_SPLITS, f"want at most {MAX_SPLITS} plans kept"
