"""sitl/mavlink/framing.py: the same bytes as pymavlink's pack, batched into datagrams."""

from __future__ import annotations

from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.framing import MAX_BATCH_BYTES, batches, pack
from tests.sitl.sim_harness import flying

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


def test_a_signed_link_keeps_pymavlink_framing():
    (msg,) = [m for m in _streamed_messages() if m.get_type() == "ATTITUDE"]
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    mav.signing.secret_key, mav.signing.sign_outgoing, mav.signing.timestamp = KEY, True, 1
    parser = mavlink.MAVLink(None)
    parser.signing.secret_key = KEY
    (back,) = parser.parse_buffer(pack(msg, mav))
    assert back.get_signed(), "want a signed frame on a signing link"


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
