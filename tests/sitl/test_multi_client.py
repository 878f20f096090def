"""Several clients at once: own replies, own stream rates, one leaving affects nobody; -I N."""

from __future__ import annotations

import contextlib
import os
import random
import socket
import subprocess
import sys
import time
from collections.abc import Iterator

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_client import REPO

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

SPEEDUP = 5
RATE_TOL_HZ = 1.0  # simulated-time Hz
QUIET_S = 0.5  # wall s to listen for replies that must not arrive


def _client() -> mavutil.mavudp:
    return mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                      source_component=190)  # fmt: skip


@contextlib.contextmanager
def _sitl(*args: str) -> Iterator[subprocess.Popen]:
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--no-record", "--no-params", *args],
                            cwd=REPO,
                            env=dict(os.environ, PYTHONPATH=str(REPO)),
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)  # fmt: skip
    try:
        yield proc
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=5)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()


def _collect(conns: dict[str, mavutil.mavudp], wall_s: float) -> dict[str, list]:
    out: dict[str, list] = {k: [] for k in conns}
    end = time.monotonic() + wall_s
    while time.monotonic() < end:
        for name, c in conns.items():
            while (m := c.recv_match(blocking=False)) is not None:
                if m.get_type() != "BAD_DATA":
                    out[name].append(m)
        time.sleep(0.005)
    return out


def _rate(msgs: list, kind: str) -> float:
    times = sorted({m.time_boot_ms for m in msgs if m.get_type() == kind})
    if len(times) < 2:
        return 0.0
    return (len(times) - 1) / ((times[-1] - times[0]) / 1000.0)


def test_two_ground_stations_and_an_api_client_each_get_their_own():
    conns = {"gcs1": _client(), "gcs2": _client(), "api": _client()}
    outs = [f"udpout:127.0.0.1:{c.port.getsockname()[1]}" for c in conns.values()]
    args = ["--speedup", str(SPEEDUP)] + [a for o in outs for a in ("--out", o)]
    try:
        with _sitl(*args) as proc:
            for name, c in conns.items():
                assert c.wait_heartbeat(timeout=20) is not None, f"{name}: no HEARTBEAT"
            # own stream rates: ATTITUDE 50 Hz / off / default 10 Hz
            wanted = {"gcs1": 20000, "gcs2": -1}
            for name, interval in wanted.items():
                conns[name].mav.command_long_send(1, 1, 511, 0, 30, interval, 0, 0, 0, 0, 0)
            # own replies: each asks for a different parameter
            asked = {"gcs1": b"FS_GCS_ENABLE", "gcs2": b"SYSID_THISMAV", "api": b"ARMING_CHECK"}
            for name, pname in asked.items():
                conns[name].mav.param_request_read_send(1, 1, pname, -1)
            _collect(conns, 0.3)
            got = _collect(conns, 1.5)
            for name, msgs in got.items():
                params = {m.param_id for m in msgs if m.get_type() == "PARAM_VALUE"}
                acks = [m for m in msgs if m.get_type() == "COMMAND_ACK"]
                assert not acks, f"{name}: want no late ACKs of others got {acks}"
                assert params <= {asked[name].decode()}, f"{name}: got others' params {params}"
            rates = {n: _rate(m, "ATTITUDE") for n, m in got.items()}
            for name, want in (("gcs1", 50.0), ("gcs2", 0.0), ("api", 10.0)):
                assert abs(rates[name] - want) < RATE_TOL_HZ, f"{name}: want {want} Hz got {rates}"
            # gcs1 goes away (its port closes: ICMP port unreachable for the SITL's sends)
            conns.pop("gcs1").close()
            conns["api"].mav.command_long_send(1, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
            got = _collect(conns, 2.0)
            assert proc.poll() is None, "want the SITL still running"
            after = {n: _rate(m, "ATTITUDE") for n, m in got.items()}
            assert abs(after["api"] - 10.0) < RATE_TOL_HZ, after
            assert after["gcs2"] == 0.0, after
            assert any(m.get_type() == "AUTOPILOT_VERSION" for m in got["api"])
            assert not any(m.get_type() == "AUTOPILOT_VERSION" for m in got["gcs2"])
            assert sum(m.get_type() == "HEARTBEAT" for m in got["gcs2"]) >= 2
    finally:
        for c in conns.values():
            c.close()


def _bind_instance_ports(instance: int) -> list[socket.socket] | None:
    socks = []
    for base in (14550, 14540):
        s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            s.bind(("127.0.0.1", base + 10 * instance))
        except OSError:
            s.close()
            for t in socks:
                t.close()
            return None
        s.settimeout(0.2)
        socks.append(s)
    return socks


def test_instances_side_by_side_ports_plus_10n_sysid_plus_n():
    rng = random.Random()
    picked: dict[int, list[socket.socket]] = {}
    for n in rng.sample(range(60, 100), 40):
        if (socks := _bind_instance_ports(n)) is not None:
            picked[n] = socks
        if len(picked) == 2:
            break
    assert len(picked) == 2, "no two free instance port pairs in 60..99"
    try:
        with contextlib.ExitStack() as stack:
            for n in picked:
                stack.enter_context(_sitl("-I", str(n), "--speedup", "5"))
            for n, socks in picked.items():
                for s in socks:
                    sysids = set()
                    parser = mavutil.mavlink.MAVLink(None)
                    end = time.monotonic() + 15
                    while time.monotonic() < end and len(sysids) == 0:
                        with contextlib.suppress(TimeoutError):
                            data, addr = s.recvfrom(65535)
                            assert addr[0] == "127.0.0.1"
                            for m in parser.parse_buffer(data) or []:
                                if m.get_type() == "HEARTBEAT":
                                    sysids.add(m.get_srcSystem())
                    _collect_more(s, parser, sysids)
                    port = s.getsockname()[1]
                    assert sysids == {1 + n}, f"port {port}: want only sysid {1 + n} got {sysids}"
    finally:
        for socks in picked.values():
            for s in socks:
                s.close()


def _collect_more(s: socket.socket, parser, sysids: set) -> None:
    end = time.monotonic() + 0.5
    while time.monotonic() < end:
        with contextlib.suppress(TimeoutError):
            data, _ = s.recvfrom(65535)
            sysids.update(m.get_srcSystem() for m in parser.parse_buffer(data) or []
                          if m.get_type() != "BAD_DATA")  # fmt: skip
