"""Helpers for the reliability tests: raw frames, wall-time waits, parameters, process facts."""

from __future__ import annotations

import os
import socket
import struct
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from tests.sitl.sitl_client import Vehicle

GCS_SYSID, GCS_COMPID = 255, 190


def encoder(*, signing_key: bytes | None = None, sysid: int = GCS_SYSID) -> Any:
    """A pymavlink packer (own sequence numbers), signing when a key is given."""
    mav = mavlink.MAVLink(None, srcSystem=sysid, srcComponent=GCS_COMPID)
    if signing_key is not None:
        mav.signing.secret_key, mav.signing.sign_outgoing = signing_key, True
        mav.signing.timestamp = int((time.time() - 1420070400) * 100_000)
    return mav


def frame(msg: Any, mav: Any, *, v1: bool = False) -> bytes:
    """Pack one message (MAVLink 1 when v1)."""
    buf = msg.pack(mav, force_mavlink1=v1)
    mav.seq = (mav.seq + 1) % 256
    return bytes(buf)


def unknown_id_frame(msgid: int, payload: bytes, seq: int = 0) -> bytes:
    """A MAVLink 2 frame with a message id no dialect knows (CRC of zeros)."""
    head = struct.pack("<BBBBBBBHB", 0xFD, len(payload), 0, 0, seq, GCS_SYSID, GCS_COMPID,
                       msgid & 0xFFFF, msgid >> 16)  # fmt: skip
    return head + payload + b"\x00\x00"


def sitl_address(v: Vehicle) -> tuple[str, int]:
    """The SITL's source address as seen by the test client (after its first HEARTBEAT)."""
    clients = sorted(v.conn.clients)
    assert len(clients) == 1, f"want one SITL address got {clients}"
    return clients[0]


def send_raw(v: Vehicle, data: bytes) -> None:
    """Send one datagram to the SITL from the test client's own socket (same peer)."""
    v.conn.port.sendto(data, sitl_address(v))


def wait_wall(v: Vehicle, kind: str, cond: Callable[[Any], bool] = lambda m: True, *,
              wall_s: float) -> Any:  # fmt: skip
    """First message of a type satisfying cond within wall_s wall seconds (None if none)."""
    end = time.monotonic() + wall_s
    while time.monotonic() < end:
        msg = v.recv(0.05)
        if msg is not None and msg.get_type() == kind and cond(msg):
            return msg
        if v.proc.poll() is not None:
            raise AssertionError(f"sitl exited: {v.proc.stderr.read().decode()[-2000:]}")
    return None


def drain(v: Vehicle, wall_s: float) -> list[Any]:
    """Everything received for wall_s wall seconds."""
    out, end = [], time.monotonic() + wall_s
    while time.monotonic() < end:
        msg = v.recv(0.05)
        if msg is not None:
            out.append(msg)
    return out


def param(v: Vehicle, name: str, *, wall_s: float = 5.0) -> float:
    """Read one parameter over MAVLink (PARAM_REQUEST_READ)."""
    end = time.monotonic() + wall_s
    while time.monotonic() < end:
        v.mav.param_request_read_send(v.conn.target_system or 1, 1, name.encode(), -1)
        got = wait_wall(v, "PARAM_VALUE", lambda m: m.param_id == name, wall_s=1.0)
        if got is not None:
            return float(got.param_value)
    raise AssertionError(f"want PARAM_VALUE {name} within {wall_s} s got nothing")


def set_param(v: Vehicle, name: str, value: float, ptype: int = 9) -> float:
    """PARAM_SET and return the echoed value."""
    v.mav.param_set_send(v.conn.target_system or 1, 1, name.encode(), value, ptype)
    got = wait_wall(v, "PARAM_VALUE", lambda m: m.param_id == name, wall_s=5.0)
    assert got is not None, f"want PARAM_VALUE echo for {name}"
    return float(got.param_value)


def rss_kib(pid: int) -> int:
    """Resident set size (KiB) from /proc/<pid>/status."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    raise AssertionError(f"no VmRSS for pid {pid}")


def udp_bindings(pid: int) -> list[tuple[str, int]]:
    """(local IPv4 address, port) of every UDP socket the process holds (from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    out = []
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] in inodes:
                host, port = cols[1].split(":")
                if len(host) == 8:
                    ip = socket.inet_ntoa(bytes.fromhex(host)[::-1])
                else:
                    ip = "ipv6:" + host
                out.append((ip, int(port, 16)))
    return out


def rerun_cli() -> list[str]:
    """The rerun CLI of this interpreter's environment."""
    exe = Path(sys.executable).parent / "rerun"
    return [str(exe)] if exe.exists() else [sys.executable, "-m", "rerun_cli"]


def free_udp_port() -> int:
    """A loopback UDP port that was free a moment ago."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def fast_clock(v: Vehicle) -> None:
    """ATTITUDE at every physics step (100 Hz sim), so ``v.t`` is fresh within 10 ms."""
    assert v.command(511, 30, 10000) == 0, "want SET_MESSAGE_INTERVAL ATTITUDE accepted"


def clock_pair(v: Vehicle) -> tuple[float, float]:
    """(simulated s, wall s) now: drain what is queued, then take the next message's time."""
    while v.conn.recv_match(blocking=False) is not None:
        pass
    msg = wait_wall(v, "ATTITUDE", wall_s=2.0)
    assert msg is not None, "want ATTITUDE telemetry"
    return msg.time_boot_ms / 1000.0, time.monotonic()
