"""Flood: a second client sends 5,000 messages/s for 10 s at --speedup 1.

Simulated time keeps pace with wall time (real-time factor >= 0.98 over the flood, measured
from 100 Hz ATTITUDE telemetry), telemetry keeps flowing to the well-behaved client, and the
SITL's resident memory stays bounded.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.reliability import (
    clock_pair,
    encoder,
    fast_clock,
    frame,
    param,
    rss_kib,
    sitl_address,
)
from tests.sitl.sitl_client import vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

FLOOD_RATE_HZ = 5000
FLOOD_S = 10.0
SLICE_S = 0.002  # 10 datagrams every 2 ms
RTF_MIN = 0.98
#: Resident memory may grow by at most this much over the flood (KiB).
RSS_GROWTH_MAX_KIB = 16 * 1024
#: ATTITUDE at 100 Hz simulated: at least this fraction must arrive during the flood.
TELEMETRY_MIN_FRACTION = 0.9


def _flood_frames() -> list[bytes]:
    mav = encoder(sysid=42)
    msgs = [
        mavlink.MAVLink_manual_control_message(1, 100, 0, 500, 0, 0),
        mavlink.MAVLink_manual_control_message(1, 0, 0, 500, 0, 0),
        mavlink.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3),
        mavlink.MAVLink_set_position_target_global_int_message(
            0, 1, 1, 6, 0x0DFB, 0, 0, -5.0, 0, 0, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_param_request_read_message(1, 1, b"SYSID_THISMAV", -1),
        mavlink.MAVLink_command_long_message(1, 1, 510, 0, 30, 0, 0, 0, 0, 0, 0),
        mavlink.MAVLink_timesync_message(0, 123),
        mavlink.MAVLink_request_data_stream_message(1, 1, 0, 4, 1),
        mavlink.MAVLink_manual_control_message(1, -100, 0, 500, 0, 0),
        mavlink.MAVLink_heartbeat_message(18, 8, 0, 0, 4, 3),
    ]  # fmt: skip
    return [frame(m, mav) for m in msgs]


class Flooder(threading.Thread):
    """Send pre-packed frames at a fixed rate from its own socket (a second peer)."""

    def __init__(self, addr: tuple[str, int]) -> None:
        super().__init__(daemon=True)
        self.addr, self.frames, self.sent = addr, _flood_frames(), 0
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.setblocking(False)

    def run(self) -> None:
        per_slice = round(FLOOD_RATE_HZ * SLICE_S)
        start = time.monotonic()
        end, k = start + FLOOD_S, 0
        while (now := time.monotonic()) < end:
            due = int((now - start) * FLOOD_RATE_HZ)
            while self.sent < due:
                with contextlib.suppress(BlockingIOError):
                    self.sock.sendto(self.frames[k], self.addr)
                self.sent += 1
                k = (k + 1) % len(self.frames)
            try:  # replies to the flooder: read and discard
                while self.sock.recv(4096):
                    pass
            except BlockingIOError:
                pass
            time.sleep(SLICE_S / per_slice * 5)
        self.sock.close()


def test_flood_5000_per_s_keeps_real_time_telemetry_and_memory():
    with vehicle(speedup="1") as v:
        v.heartbeat()
        fast_clock(v)
        time.sleep(1.0)
        rss0 = rss_kib(v.proc.pid)
        flooder = Flooder(sitl_address(v))
        t_sim0, t_wall0 = clock_pair(v)
        flooder.start()
        attitude = heartbeats = 0
        while flooder.is_alive():
            msg = v.recv(0.1)
            if msg is None:
                continue
            attitude += msg.get_type() == "ATTITUDE"
            heartbeats += msg.get_type() == "HEARTBEAT"
        t_sim1, t_wall1 = clock_pair(v)
        flooder.join(5)
        rss1 = rss_kib(v.proc.pid)
        rtf = (t_sim1 - t_sim0) / (t_wall1 - t_wall0)
        rtf_param = [m.value for m in [v.wait("NAMED_VALUE_FLOAT", lambda m: m.name == "RTF")]
                     if m is not None]  # fmt: skip
        dropped, bad = param(v, "STAT_DROPPKT"), param(v, "STAT_BADPKT")
        print(
            f"\nflood: {flooder.sent} datagrams in {FLOOD_S:g} s "
            f"({flooder.sent / FLOOD_S:.0f}/s), dropped unparsed {dropped:g}, rejected {bad:g}; "
            f"RTF {rtf:.4f} (SITL's own {rtf_param}); ATTITUDE {attitude}, HEARTBEAT "
            f"{heartbeats}; RSS {rss0} -> {rss1} KiB"
        )
        assert v.proc.poll() is None, "want the SITL still running"
        assert flooder.sent >= 0.95 * FLOOD_RATE_HZ * FLOOD_S, f"flooder sent only {flooder.sent}"
        assert rtf >= RTF_MIN, f"want real-time factor >= {RTF_MIN} got {rtf:.4f}"
        want = TELEMETRY_MIN_FRACTION * 100 * FLOOD_S
        assert attitude >= want, f"want >= {want:.0f} ATTITUDE during the flood got {attitude}"
        assert heartbeats >= FLOOD_S - 1, f"want ~1 Hz HEARTBEAT got {heartbeats}"
        assert rss1 - rss0 <= RSS_GROWTH_MAX_KIB, (
            f"want RSS growth <= {RSS_GROWTH_MAX_KIB} KiB got {rss1 - rss0} ({rss0} -> {rss1})"
        )
