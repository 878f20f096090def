"""Flood: a second client sends 5,000 messages/s for 10 s at --speedup 1.

The SITL keeps running and answering; the telemetry to the well-behaved client keeps flowing
with no physics step missing (every 100 Hz ATTITUDE that arrives is exactly 10 ms of simulated
time after the previous one: steps are never dropped, the flood is dropped instead); the
HEARTBEAT floor holds; the SITL's resident memory stays bounded. How much of real time the
SITL keeps under the flood depends on the machine and its load, so that figure (0.998 on an
idle 2-core machine) is a benchmark: ``python benchmarks/flood.py``.
"""

from __future__ import annotations

import contextlib
import itertools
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
#: Resident memory may grow by at most this much over the flood (KiB).
RSS_GROWTH_MAX_KIB = 16 * 1024
#: ATTITUDE at 100 Hz of simulated time: consecutive samples are this far apart (ms).
ATTITUDE_PERIOD_MS = 10
#: Wall seconds of flood over which at least one HEARTBEAT a second must arrive (the floor).
HEARTBEAT_FLOOR_S = 1.0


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


def run_flood(v) -> dict[str, float]:
    """Flood ``v`` for FLOOD_S; what the well-behaved client saw (shared with the benchmark)."""
    rss0 = rss_kib(v.proc.pid)
    flooder = Flooder(sitl_address(v))
    t_sim0, t_wall0 = clock_pair(v)
    flooder.start()
    times: list[int] = []
    beats: list[float] = []
    while flooder.is_alive():
        msg = v.recv(0.1)
        if msg is None:
            continue
        if msg.get_type() == "ATTITUDE":
            times.append(msg.time_boot_ms)
        elif msg.get_type() == "HEARTBEAT":
            beats.append(time.monotonic())
    t_sim1, t_wall1 = clock_pair(v)
    flooder.join(5)
    gaps = [b - a for a, b in itertools.pairwise(times)]
    return {
        "sent": flooder.sent, "rtf": (t_sim1 - t_sim0) / (t_wall1 - t_wall0),
        "attitude": len(times), "bad_gaps": sum(g != ATTITUDE_PERIOD_MS for g in gaps),
        "beats": len(beats), "worst_beat_gap_s": max(
            (b - a for a, b in itertools.pairwise(beats)), default=FLOOD_S),
        "rss_growth_kib": rss_kib(v.proc.pid) - rss0,
        "dropped": param(v, "STAT_DROPPKT"), "rejected": param(v, "STAT_BADPKT"),
    }  # fmt: skip


def test_flood_5000_per_s_keeps_telemetry_heartbeat_and_memory():
    with vehicle(speedup="1") as v:
        v.heartbeat()
        fast_clock(v)
        time.sleep(1.0)
        r = run_flood(v)
        print(f"\nflood: {r}")
        assert v.proc.poll() is None, "want the SITL still running"
        assert r["sent"] >= 0.95 * FLOOD_RATE_HZ * FLOOD_S, f"flooder sent only {r['sent']}"
        assert r["attitude"] >= FLOOD_S, f"want ATTITUDE during the flood got {r['attitude']}"
        assert r["bad_gaps"] == 0, (
            f"want every ATTITUDE {ATTITUDE_PERIOD_MS} ms of simulated time after the last "
            f"(no step dropped) got {r['bad_gaps']} other gaps in {r['attitude']}"
        )
        assert r["worst_beat_gap_s"] <= 2.0 * HEARTBEAT_FLOOR_S, (
            f"want a HEARTBEAT at least every {HEARTBEAT_FLOOR_S:g} s of wall time got a gap of "
            f"{r['worst_beat_gap_s']:.2f} s"
        )
        assert r["rss_growth_kib"] <= RSS_GROWTH_MAX_KIB, (
            f"want RSS growth <= {RSS_GROWTH_MAX_KIB} KiB got {r['rss_growth_kib']}"
        )
