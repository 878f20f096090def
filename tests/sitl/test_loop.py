"""The run loop (``sitl.loop``): its wait for input while paused, and for a slow local client."""

from __future__ import annotations

import socket
import sys
import threading
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.loop import wait_for_input
from tests.sitl.sitl_client import vehicle

#: Far longer than any test: a wait that ran into it would fail the test by its own timeout.
FOREVER_S = 600.0
#: Wall seconds the slow client reads for.
SLOW_CLIENT_S = 1.5


def test_a_paused_wait_ends_when_a_datagram_arrives_not_at_its_timeout():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:  # fmt: skip
        rx.bind(("127.0.0.1", 0))
        sender = threading.Timer(0.05, tx.sendto, (b"SIM_STEP", rx.getsockname()))
        sender.start()
        t0 = time.monotonic()
        wait_for_input([rx.fileno()], FOREVER_S)
        took = time.monotonic() - t0
        sender.join()
        assert rx.recv(64) == b"SIM_STEP", "want the datagram still there for the vehicle"
    assert took < FOREVER_S / 2, f"want the wait ended by the datagram, got {took:.1f} s"


def test_a_paused_wait_without_sockets_sleeps_its_timeout():
    t0 = time.monotonic()
    wait_for_input([], 0.05)
    assert time.monotonic() - t0 >= 0.05, "want the full timeout slept (nothing to wake it)"


@pytest.mark.integration
@pytest.mark.timeout(90)
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux's sock_diag")
def test_at_max_speed_a_slow_local_client_loses_nothing():
    """A client reading a datagram a millisecond (a tenth of what the SITL sends at
    ``--speedup max``, its socket buffer the system's default): the SITL waits for it, so
    every frame arrives (no gap in the sequence numbers), and simulated time still runs."""
    parser = mavlink.MAVLink(None)
    lost = frames = 0
    last_seq: int | None = None
    first_ms = last_ms = None
    with vehicle(speedup="max") as v:
        v.heartbeat()
        sock = v.conn.port
        sock.settimeout(1.0)
        end = time.monotonic() + SLOW_CLIENT_S
        while time.monotonic() < end:
            data = sock.recv(65535)
            for msg in parser.parse_buffer(data) or []:
                if msg.get_srcSystem() != 1:
                    continue
                frames += 1
                seq = msg.get_seq()
                if last_seq is not None:
                    lost += (seq - last_seq - 1) % 256
                last_seq = seq
                if hasattr(msg, "time_boot_ms"):
                    first_ms = msg.time_boot_ms if first_ms is None else first_ms
                    last_ms = msg.time_boot_ms
            time.sleep(0.001)
    assert frames > 500, f"want the client to have read telemetry got {frames} frames"
    assert lost == 0, f"want no frame lost got {lost} of {frames + lost}"
    span_ms = (last_ms or 0) - (first_ms or 0)
    assert span_ms > 5000, f"want simulated time running got {first_ms} -> {last_ms} ms"
