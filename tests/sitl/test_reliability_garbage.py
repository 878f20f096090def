"""Garbage on the port: the SITL keeps flying, keeps its rate, counts and refuses what is bad.

One SITL at --speedup 1; everything is sent from the test client's own socket (so ACKs come
back to it), paced below the per-step parse budget so no datagram is dropped unparsed, and
each burst answered before the next so none is lost in a full socket buffer on a busy machine.
"""

from __future__ import annotations

import math
import random
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.reliability import (
    clock_pair,
    drain,
    encoder,
    fast_clock,
    frame,
    param,
    send_raw,
    unknown_id_frame,
    wait_wall,
)
from tests.sitl.sitl_client import vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

N_RANDOM, N_TRUNCATED, N_CORRUPTED, N_UNKNOWN, N_FUZZ = 300, 150, 150, 50, 300
#: Datagrams sent per pacing slice and the slice (s): 2,000 per second, under the budget.
BURST, SLICE_S = 10, 0.005
#: Simulated time must keep pace with wall time within this fraction at --speedup 1.
RTF_MIN = 0.98
DENIED = mavlink.MAV_RESULT_DENIED
#: The ping after each burst: a parameter no garbage or fuzz frame asks for, and its wall bound.
PING_PARAM, PING_WALL_S = b"SYSID_THISMAV", 10.0


def _valid_frames(mav) -> list[bytes]:
    msgs = [
        mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3),
        mavlink.MAVLink_param_request_read_message(1, 1, b"SYSID_THISMAV", -1),
        mavlink.MAVLink_command_long_message(1, 1, 510, 0, 30, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0),
    ]
    return [frame(m, mav) for m in msgs]


def _paced(v, datagrams: list[bytes], mav) -> list:
    """Send in bursts, each followed by a ping whose answer says the SITL has read the burst;
    returns every message received meanwhile.

    A SITL starved of CPU (a loaded machine) reads nothing for a while; without the ping,
    datagrams would pile up in its socket's receive buffer and the kernel would drop the
    overflow unseen (neither STAT_BADPKT nor STAT_DROPPKT could count them).
    """
    seen = []
    for n, i in enumerate(range(0, len(datagrams), BURST)):
        for d in datagrams[i : i + BURST]:
            send_raw(v, d)
        ping = mavlink.MAVLink_param_request_read_message(1, 1, PING_PARAM, -1)
        send_raw(v, frame(ping, mav))
        end = time.monotonic() + PING_WALL_S
        while (msg := v.recv(0.05)) is None or not _is_ping_answer(msg):
            seen.extend([] if msg is None else [msg])
            assert time.monotonic() < end, (
                f"want the SITL to answer the ping after burst {n} within {PING_WALL_S:g} s"
            )
        time.sleep(SLICE_S)
    return seen


def _is_ping_answer(msg) -> bool:
    return msg.get_type() == "PARAM_VALUE" and msg.param_id == PING_PARAM.decode()


def _bad_field_commands() -> list[tuple[int, tuple[float, ...]]]:
    nan, inf = math.nan, math.inf
    return [
        (400, (nan,)), (400, (inf,)), (400, (5.0,)), (400, (-inf,)),
        (176, (1.0, 9999.0)), (176, (0.0, 4.0)), (176, (1.0, 2.5)), (176, (nan, 4.0)),
        (115, (720.0, 0, 0, 0)), (115, (90.0, -5.0, 0, 0)), (115, (90.0, 0, 3.0, 0)),
        (178, (1.0, nan, -1.0)), (178, (7.0, 1.0, -1.0)), (178, (1.0, -1.0, 500.0)),
        (178, (1.0, 1e9, -1.0)), (511, (30.0, -50.0)), (21, (inf,)),
    ]  # fmt: skip


def test_garbage_is_counted_and_refused_and_the_physics_keeps_its_rate():
    rng = random.Random(9)
    with vehicle(speedup="1") as v:
        v.heartbeat()
        mav = encoder()
        assert param(v, "STAT_BADPKT") == 0
        valid = _valid_frames(mav)
        fast_clock(v)
        t_sim0, t_wall0 = clock_pair(v)

        # 1. framing garbage: every datagram counts once
        junk = [rng.randbytes(rng.randint(1, 300)) for _ in range(N_RANDOM)]
        junk += [f[: rng.randint(1, len(f) - 1)] for f in rng.choices(valid, k=N_TRUNCATED)]
        for f in rng.choices(valid, k=N_CORRUPTED):
            b = bytearray(f)
            i = rng.randrange(len(b))
            b[i] ^= rng.randint(1, 255)
            junk.append(bytes(b))
        junk += [unknown_id_frame(rng.randint(60000, 0xFFFFFF), rng.randbytes(rng.randint(0, 40)))
                 for _ in range(N_UNKNOWN)]  # fmt: skip
        # MAVLink 1 and 2 mixed: valid either way, answered, not counted
        mixed = [frame(mavlink.MAVLink_param_request_read_message(1, 1, b"FS_GCS_ENABLE", -1),
                       mav, v1=i % 2 == 0) for i in range(20)]  # fmt: skip
        datagrams = junk + mixed
        rng.shuffle(datagrams)
        seen = _paced(v, datagrams, mav)
        answers = [m for m in seen + drain(v, 0.5)
                   if m.get_type() == "PARAM_VALUE" and m.param_id == "FS_GCS_ENABLE"]  # fmt: skip
        assert len(answers) >= 18, (
            f"want ~20 answers to v1/v2 PARAM_REQUEST_READ got {len(answers)}"
        )
        badpkt = param(v, "STAT_BADPKT")
        want = N_RANDOM + N_TRUNCATED + N_CORRUPTED + N_UNKNOWN
        assert badpkt == want, f"want STAT_BADPKT {want} (one per garbage datagram) got {badpkt:g}"
        assert param(v, "STAT_DROPPKT") == 0

        # 2. valid frames with NaN / inf / out-of-range fields: one DENIED ACK per command
        cmds = _bad_field_commands()
        acks = []
        for command, params in cmds:
            p = list(params) + [0.0] * (7 - len(params))
            send_raw(v, frame(mavlink.MAVLink_command_long_message(1, 1, command, 0, *p), mav))
            ack = wait_wall(v, "COMMAND_ACK", lambda m, c=command: m.command == c, wall_s=2.0)
            assert ack is not None, f"want a COMMAND_ACK for command {command} {params}"
            acks.append(ack.result)
        assert acks == [DENIED] * len(cmds), f"want all DENIED got {acks}"
        send_raw(v, frame(mavlink.MAVLink_set_mode_message(1, 1, 12345), mav))
        ack = wait_wall(v, "COMMAND_ACK", lambda m: m.command == 11, wall_s=2.0)
        assert ack is not None, "want a SET_MODE ACK"
        assert ack.result == DENIED, "want SET_MODE 12345 DENIED"
        send_raw(v, frame(mavlink.MAVLink_manual_control_message(1, 30000, 0, 500, 0, 0), mav))
        send_raw(v, frame(mavlink.MAVLink_param_set_message(1, 1, b"FS_GCS_TIMEOUT", math.nan, 9),
                          mav))  # fmt: skip
        echo = wait_wall(v, "PARAM_VALUE", lambda m: m.param_id == "FS_GCS_TIMEOUT", wall_s=2.0)
        assert echo is not None, "want the refused PARAM_SET echoed"
        assert echo.param_value == pytest.approx(5.0), "want old value echoed"
        for alt in (math.nan, math.inf):
            send_raw(v, frame(mavlink.MAVLink_set_position_target_global_int_message(
                0, 1, 1, 6, 0x0DFB, 0, 0, alt, 0, 0, 0, 0, 0, 0, 0, 0), mav))  # fmt: skip

        # 3. fuzz: well-formed frames of every handled type with random payloads
        fuzz_types = [mavlink.MAVLINK_MSG_ID_COMMAND_LONG, mavlink.MAVLINK_MSG_ID_COMMAND_INT,
                      mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_LOCAL_NED,
                      mavlink.MAVLINK_MSG_ID_SET_POSITION_TARGET_GLOBAL_INT,
                      mavlink.MAVLINK_MSG_ID_SET_ATTITUDE_TARGET,
                      mavlink.MAVLINK_MSG_ID_MANUAL_CONTROL, mavlink.MAVLINK_MSG_ID_PARAM_SET,
                      mavlink.MAVLINK_MSG_ID_MISSION_ITEM_INT, mavlink.MAVLINK_MSG_ID_MISSION_COUNT,
                      mavlink.MAVLINK_MSG_ID_REQUEST_DATA_STREAM,
                      mavlink.MAVLINK_MSG_ID_FILE_TRANSFER_PROTOCOL,
                      mavlink.MAVLINK_MSG_ID_SET_MODE]  # fmt: skip
        fuzz = []
        for _ in range(N_FUZZ):
            cls = mavlink.mavlink_map[rng.choice(fuzz_types)]
            payload = bytearray(rng.randbytes(cls.unpacker.size))
            msg = cls.__new__(cls)
            msg = mav.decode(bytearray(_wrap(cls, payload, mav)))
            fuzz.append(frame(msg, mav))
        tail = _paced(v, fuzz, mav) + drain(v, 1.0)
        t_sim1, t_wall1 = clock_pair(v)

        # 4. still flying, at its rate, in the state it was in
        assert v.proc.poll() is None, "want the SITL still running"
        rtf = (t_sim1 - t_sim0) / (t_wall1 - t_wall0)
        assert rtf >= RTF_MIN, f"want real-time factor >= {RTF_MIN} got {rtf:.3f}"
        beats = [m for m in tail if m.get_type() == "HEARTBEAT"]
        assert beats, "want HEARTBEATs after the garbage"
        assert (beats[-1].base_mode, beats[-1].custom_mode) == (81, 19), "want disarmed MANUAL"
        accepted = sum(m.result == 0 for m in tail if m.get_type() == "COMMAND_ACK")
        total = param(v, "STAT_BADPKT")
        print(
            f"\ngarbage: {len(junk)} framing-garbage datagrams -> {badpkt:g} counted; "
            f"{len(cmds) + 1} bad-field commands -> {len(cmds) + 1} DENIED; {N_FUZZ} fuzz "
            f"frames -> {accepted} ACCEPTED commands; STAT_BADPKT {total:g}; RTF {rtf:.3f}"
        )
        assert total > badpkt + len(cmds), "want bad-field messages counted too"


def _wrap(cls, payload: bytearray, mav) -> bytes:
    """A valid MAVLink 2 frame carrying ``payload`` for message class ``cls``."""
    import struct

    from pymavlink.generator.mavcrc import x25crc

    n = len(payload)
    while n > 1 and payload[n - 1] == 0:
        n -= 1
    body = bytes(payload[:n])
    head = struct.pack("<BBBBBBBHB", 0xFD, len(body), 0, 0, 0, 255, 190,
                       cls.id & 0xFFFF, cls.id >> 16)  # fmt: skip
    crc = x25crc(head[1:] + body)
    crc.accumulate_str(struct.pack("B", cls.crc_extra))
    return head + body + struct.pack("<H", crc.crc)
