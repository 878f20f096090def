"""sitl/mavlink/endpoints.py: the receive queues of the clients on this host."""

from __future__ import annotations

import socket
import sys

import pytest

from sitl.mavlink.endpoints import is_loopback, local_queues

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="Linux's sock_diag")


@linux
def test_a_local_queue_is_counted_until_it_is_read():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as rx, \
            socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as tx:  # fmt: skip
        rx.bind(("127.0.0.1", 0))
        port = rx.getsockname()[1]
        buffer = rx.getsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF)
        assert local_queues(frozenset({port})) == {port: (0, buffer)}, "want an empty queue"
        for _ in range(40):
            tx.sendto(bytes(1000), ("127.0.0.1", port))
        queued, capacity = local_queues(frozenset({port}))[port]
        assert queued >= 40 * 1000, f"want at least the 40 kB sent counted got {queued} B"
        assert capacity == buffer, f"want the socket's buffer {buffer} B got {capacity}"
        rx.setblocking(False)
        for _ in range(40):
            rx.recv(2048)
        assert local_queues(frozenset({port}))[port][0] == 0, "want the queue read empty"


@linux
def test_ports_without_a_local_socket_are_left_out():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        free = s.getsockname()[1]
    assert local_queues(frozenset({free})) == {}, f"want nothing for port {free}"


def test_loopback_peers_are_told_from_others():
    assert is_loopback(("127.0.0.1", 14550))
    assert is_loopback(("::1", 14550))
    assert not is_loopback(("192.168.1.20", 14550))
    assert not is_loopback(("not an address", 14550))
