"""A first run with nothing compiled yet: the first HEARTBEAT still means "ready".

The numba kernels compile on the first run after an install (seconds on a slow machine). The
SITL does that before it speaks, so the first command a client sends after the first
HEARTBEAT is answered within the client's ordinary ACK timeout.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from tests.sitl.sitl_client import REPO, stop_process

pytestmark = [pytest.mark.integration, pytest.mark.slow]

#: The ground client's ordinary ACK timeout (wall s), ground.Vehicle's default.
ACK_TIMEOUT_S = 3.0
#: Generous bound for the cold compile before the first HEARTBEAT (wall s, 5x slow machines).
FIRST_HEARTBEAT_S = 180.0


def test_cold_compile_cache_first_command_acked_in_ordinary_timeout(tmp_path):
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                      source_component=190)  # fmt: skip
    port = conn.port.getsockname()[1]
    cache = tmp_path / "numba-cache"  # empty: every kernel compiles in this run
    env = dict(
        os.environ,
        PYTHONPATH=str(REPO),
        NUMBA_CACHE_DIR=str(cache),
        REMUS_KERNEL_DIR=str(tmp_path / "no-kernels"),
    )  # nothing ahead of time
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-record", "--no-params", "--speedup", "max",
         "--out", f"udpout:127.0.0.1:{port}"],
        cwd=REPO, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
    )  # fmt: skip
    try:
        hb = conn.wait_heartbeat(timeout=FIRST_HEARTBEAT_S)
        assert hb is not None, f"want a HEARTBEAT within {FIRST_HEARTBEAT_S:g} s of a cold start"
        assert any(cache.rglob("*.nbi")), "want the kernels compiled into the empty cache"
        sent = time.monotonic()
        conn.mav.command_long_send(hb.get_srcSystem(), 0, 400, 0, 1, 0, 0, 0, 0, 0, 0)
        ack = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=ACK_TIMEOUT_S)
        took = time.monotonic() - sent
        assert ack is not None, (
            f"want the first command (arm) ACKed within {ACK_TIMEOUT_S:g} s of the first "
            f"HEARTBEAT got nothing after {took:.2f} s"
        )
        assert ack.result == 0, f"want arm ACCEPTED got result {ack.result}"
    finally:
        stop_process(proc)
        conn.close()
