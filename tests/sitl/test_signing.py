"""Access: loopback-only endpoints by default; optional MAVLink 2 signing (--signing-key)."""

from __future__ import annotations

import contextlib
import hashlib
import os
import socket
import subprocess
import sys
import time

import pytest
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.cli import main as ground_main
from tests.sitl.reliability import (
    encoder,
    frame,
    free_udp_port,
    param,
    sitl_address,
    udp_bindings,
    wait_wall,
)
from tests.sitl.sitl_client import REPO, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

PASSPHRASE = "remus reliability test"
KEY = hashlib.sha256(PASSPHRASE.encode()).digest()
QUIET_S = 0.7  # wall s in which a refused command must stay unanswered


def _attack(addr, data: bytes) -> list:
    """Send from a fresh socket (another peer); return whatever comes back within QUIET_S."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        s.settimeout(0.05)
        s.sendto(data, addr)
        parser, got, end = mavlink.MAVLink(None), [], time.monotonic() + QUIET_S
        while time.monotonic() < end:
            with contextlib.suppress(TimeoutError):
                got += parser.parse_buffer(s.recv(65535)) or []
        return [m for m in got if m.get_type() == "COMMAND_ACK"]


def test_signing_refuses_unsigned_and_wrongly_signed_input_and_signs_telemetry():
    arm = mavlink.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)
    with vehicle("--signing-key", PASSPHRASE, speedup="10") as v:
        v.conn.setup_signing(KEY, sign_outgoing=True)  # no allow_unsigned: strict receiver
        hb = v.heartbeat()
        assert hb.get_signed(), "want signed telemetry"
        addr = sitl_address(v)
        attempts = {
            "unsigned": frame(arm, encoder()),
            "wrong key": frame(arm, encoder(signing_key=hashlib.sha256(b"guess").digest())),
            "MAVLink 1": frame(arm, encoder(), v1=True),
            "unsigned GCS heartbeat": frame(
                mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3), encoder()
            ),
        }
        for name, data in attempts.items():
            assert _attack(addr, data) == [], f"{name}: want no COMMAND_ACK"
        radio = frame(mavlink.MAVLink_radio_status_message(200, 190, 80, 50, 40, 0, 0), encoder())
        _attack(addr, radio)  # the one message allowed unsigned (as ArduPilot)
        badsig = param(v, "STAT_BADSIG")
        assert badsig == len(attempts), f"want STAT_BADSIG {len(attempts)} got {badsig:g}"
        hb = wait_wall(v, "HEARTBEAT", wall_s=2.0)
        assert hb.get_signed(), "want signed telemetry"
        assert not hb.base_mode & 128, "want still disarmed"
        assert v.arm() == 0, "want the signed client's ARM accepted"
        print(
            f"\nsigning: {len(attempts)} unsigned/wrongly signed frames -> 0 ACKs, "
            f"STAT_BADSIG {badsig:g}; signed ARM accepted"
        )


@pytest.mark.sitl_signing_key(PASSPHRASE)
def test_fixture_and_ground_vehicle_with_the_same_key(sitl):
    sitl.arm()
    sitl.set_mode("GUIDED")
    sitl.set_rpm(1500)
    tel = sitl.wait_until(armed=True, mode="GUIDED", timeout_s=5)
    assert tel.armed


def test_ground_cli_with_the_passphrase(capsys):
    port = free_udp_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-record", "--no-params", "--speedup", "10",
         "--signing-key", KEY.hex(), "--out", f"udpout:127.0.0.1:{port}"],
        cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        url = f"udpin:127.0.0.1:{port}"
        assert ground_main(["--url", url, "--signing-key", PASSPHRASE, "arm"]) == 0
        out = capsys.readouterr()
        assert "armed" in out.out, out
    finally:
        proc.terminate()
        proc.wait(timeout=10)


def test_default_endpoints_bind_and_send_only_to_loopback():
    for n in range(97, 60, -1):  # -I N: default ports 14550/14540 + 10 N, away from real ones
        gcs = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            gcs.bind(("127.0.0.1", 14550 + 10 * n))
            break
        except OSError:
            gcs.close()
    else:
        pytest.skip("no free instance port")
    in_port = free_udp_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-record", "--no-params", "-I", str(n)],
        cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    proc2 = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-record", "--no-params", "--out", f"udpin::{in_port}"],
        cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)),
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        gcs.settimeout(30)
        _, sender = gcs.recvfrom(65535)
        assert sender[0] == "127.0.0.1", f"want telemetry from loopback got {sender}"
        for p, want in ((proc, 2), (proc2, 1)):
            end = time.monotonic() + 20
            while len(bound := udp_bindings(p.pid)) < want and time.monotonic() < end:
                time.sleep(0.1)
            assert len(bound) == want, f"want {want} UDP sockets got {bound}"
            assert all(ip == "127.0.0.1" for ip, _ in bound), f"want loopback only got {bound}"
        assert ("127.0.0.1", in_port) in udp_bindings(proc2.pid)
    finally:
        gcs.close()
        for p in (proc, proc2):
            p.terminate()
            p.wait(timeout=10)
