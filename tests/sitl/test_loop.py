"""The run loop's wait for input while paused (``sitl.loop``)."""

from __future__ import annotations

import socket
import threading
import time

from sitl.loop import wait_for_input

#: Far longer than any test: a wait that ran into it would fail the test by its own timeout.
FOREVER_S = 600.0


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
