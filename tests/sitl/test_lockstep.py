"""Lock-step over MAVLink: --paused, SIM_PAUSE and SIM_STEP (sitl/loop.py, sitl/pacing.py).

With simulated time stopped, a command arriving at any wall time takes effect exactly at the
next step, so a client that commands, then advances N steps, gets the same trajectory at any
speed-up and however slow it is itself.
"""

from __future__ import annotations

import time
from typing import Any

import pytest

from tests.sitl.sitl_client import Vehicle, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(90)]

QUIET_WALL_S = 0.6  # how long a paused vehicle must stay silent apart from heartbeats
STEPS = 300  # 3.0 s of simulated time
DT_MS = 10


def set_param(v: Vehicle, name: str, value: float) -> Any:
    v.mav.param_set_send(v.conn.target_system, 1, name.encode(), value, 0)
    reply = v.wait("PARAM_VALUE", lambda m: m.param_id == name, sim_s=5.0)
    assert reply is not None, f"want a PARAM_VALUE echo of {name}"
    return reply


def latest_time_ms(v: Vehicle, wall_s: float) -> int:
    """Largest time_boot_ms received over wall_s seconds of wall time (-1 if none)."""
    latest, end = -1, time.monotonic() + wall_s
    while time.monotonic() < end:
        msg = v.recv(timeout=0.1)
        if msg is not None and hasattr(msg, "time_boot_ms"):
            latest = max(latest, msg.time_boot_ms)
    return latest


def advance(v: Vehicle, steps: int) -> list[Any]:
    """SIM_STEP = steps; returns the ATTITUDE messages until time stops again."""
    before = v.t
    set_param(v, "SIM_STEP", steps)
    out, end = [], time.monotonic() + 30.0
    want_t = round(before * 1000) + steps * DT_MS
    while time.monotonic() < end:
        msg = v.recv(timeout=0.2)
        if msg is not None and msg.get_type() == "ATTITUDE":
            out.append(msg)
            if msg.time_boot_ms >= want_t:
                break
    return out


def flight(speedup: str) -> list[tuple[int, float, float, float]]:
    """Commands sent while paused, then 3 s of lock-step: (t ms, roll, pitch, yaw) at 10 Hz."""
    with vehicle("--paused", speedup=speedup) as v:
        v.heartbeat()
        assert set_param(v, "SIM_PAUSE", 1).param_value == 1.0
        assert v.arm() == 0
        assert v.set_mode(4) == 0  # GUIDED
        assert v.command(178, 1, -1, 25.0) == 0  # 1500 rpm (throttle 25 %)
        v.depth(3.0)
        v.mav.command_long_send(v.conn.target_system, 1, 115, 0, 40.0, 0, 1, 0, 0, 0, 0)
        time.sleep(0.3)  # wall time passes; simulated time must not
        atts = advance(v, STEPS)
        return [(m.time_boot_ms, m.roll, m.pitch, m.yaw) for m in atts]


def test_paused_vehicle_answers_but_time_stands_still() -> None:
    with vehicle("--paused", speedup="max") as v:
        v.heartbeat()
        got = latest_time_ms(v, QUIET_WALL_S)
        assert got <= 0, f"want time to stand at t=0 while paused got t={got} ms"
        hb = v.wait("HEARTBEAT", sim_s=0.0)
        assert hb is not None, "want HEARTBEATs (1 Hz wall) while paused"
        assert set_param(v, "SIM_PAUSE", 1).param_value == 1.0
        atts = advance(v, 250)
        assert atts, "want ATTITUDE once SIM_STEP runs steps"
        assert atts[-1].time_boot_ms == 2500, f"want time to stop at t=2.500 s got {atts[-1]}"
        got = latest_time_ms(v, QUIET_WALL_S)
        assert got <= 2500, f"want time to stop again at t=2500 ms got t={got} ms"


def test_sim_step_is_refused_while_running() -> None:
    with vehicle(speedup="max") as v:
        v.heartbeat()
        # At --speedup max the streams (rates in simulated time) send far more than pymavlink
        # parses: the client's socket buffer would overflow and could drop the echo. Off
        # (HEARTBEAT only), the SITL still runs as fast, and the echo is read at once.
        v.mav.request_data_stream_send(v.conn.target_system, 1, 0, 0, 0)
        v.drain()
        reply = set_param(v, "SIM_STEP", 100)
        assert reply.param_value == 0.0, f"want the old value echoed got {reply.param_value}"
        assert v.statustext_containing("SIM_STEP needs SIM_PAUSE") is not None


def test_lockstep_gives_the_same_flight_at_any_speedup() -> None:
    fast, real_time = flight("max"), flight("1")
    assert len(fast) >= STEPS // 10, f"want a 10 Hz ATTITUDE stream got {len(fast)} samples"
    assert fast[-1][0] == STEPS * DT_MS, f"want the run to stop at t=3.000 s got {fast[-1]}"
    assert len(fast) == len(real_time), f"want {len(fast)} samples got {len(real_time)}"
    for a, b in zip(fast, real_time, strict=True):
        assert a == b, f"want {a} got {b} at t={a[0] / 1000:.2f} s"
