"""GCS failsafe over UDP: FS_GCS_ENABLE actions, wall-clock timeout, clearing, FS_GCS_SIMTIME.

The SITL runs at --speedup 20, so a timeout measured in simulated time trips between two
heartbeats sent every 0.1 s of wall time (2 simulated seconds); the default wall-clock timeout
must not.
"""

from __future__ import annotations

import time

import pytest

from tests.sitl.reliability import set_param, wait_wall
from tests.sitl.sitl_client import Vehicle, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

TIMEOUT_S = 0.5  # FS_GCS_TIMEOUT used here (wall s)
HB_PERIOD_S = 0.1  # our GCS heartbeat while "connected" (wall s)
#: The loop checks every 0.1 s: the failsafe must fire within timeout + this (wall s).
TRIP_SLACK_S = 0.6
SPEEDUP = "20"
MODE_MANUAL, MODE_ALT_HOLD, MODE_SURFACE = 19, 2, 9
MAV_STATE_CRITICAL = 5


def _beat(v: Vehicle, wall_s: float, period_s: float = HB_PERIOD_S) -> list:
    """Send GCS heartbeats for wall_s; return the STATUSTEXTs seen meanwhile."""
    texts, end, nxt = [], time.monotonic() + wall_s, 0.0
    while (now := time.monotonic()) < end:
        if now >= nxt:
            v.mav.heartbeat_send(6, 8, 0, 0, 4)
            nxt = now + period_s
        m = v.recv(0.02)
        if m is not None and m.get_type() == "STATUSTEXT":
            texts.append(m.text)
    return texts


def _silence_until_failsafe(v: Vehicle) -> tuple[str | None, float]:
    t0 = time.monotonic()
    msg = wait_wall(v, "STATUSTEXT", lambda m: "heartbeat lost" in m.text,
                    wall_s=TIMEOUT_S + 1.0)  # fmt: skip
    return (None if msg is None else msg.text), time.monotonic() - t0


def test_gcs_heartbeat_loss_does_what_fs_gcs_enable_says():
    with vehicle(speedup=SPEEDUP) as v:
        v.heartbeat()
        assert set_param(v, "FS_GCS_TIMEOUT", TIMEOUT_S) == pytest.approx(TIMEOUT_S)
        for action in (1, 2, 3, 4):
            _round(v, action)


def _round(v: Vehicle, action: int) -> None:
    assert set_param(v, "FS_GCS_ENABLE", action, 2) == action
    assert v.set_mode(MODE_MANUAL) == 0
    assert v.arm() == 0
    texts = _beat(v, 2 * TIMEOUT_S)  # 20 simulated seconds pass: no trip (wall clock)
    assert not [t for t in texts if "heartbeat lost" in t], texts
    text, took = _silence_until_failsafe(v)
    assert text is not None, f"want a 'heartbeat lost' STATUSTEXT (action {action})"
    assert TIMEOUT_S - HB_PERIOD_S - 0.05 <= took <= TIMEOUT_S + TRIP_SLACK_S, (
        f"want failsafe {TIMEOUT_S} s (+{TRIP_SLACK_S}) after the last heartbeat got {took:.2f}"
    )
    want = {1: "warn", 2: "disarm", 3: "depth hold", 4: "surface"}[action]
    assert want in text, f"want '{want}' in {text!r}"
    hb = wait_wall(v, "HEARTBEAT", wall_s=2.0)
    armed = bool(hb.base_mode & 128)
    assert armed == (action != 2), f"want armed={action != 2} got base_mode {hb.base_mode}"
    mode = {3: MODE_ALT_HOLD, 4: MODE_SURFACE}.get(action, MODE_MANUAL)
    assert hb.custom_mode == mode, f"want mode {mode} got {hb.custom_mode}"
    assert hb.system_status == MAV_STATE_CRITICAL, "want system_status CRITICAL"
    texts = _beat(v, 0.5)
    assert "GCS Failsafe Cleared" in texts, f"want 'GCS Failsafe Cleared' got {texts}"
    hb = wait_wall(v, "HEARTBEAT", lambda m: m.system_status != MAV_STATE_CRITICAL,
                       wall_s=2.0)  # fmt: skip
    assert hb is not None, "want system_status back from CRITICAL"


def test_disabled_or_disarmed_does_nothing_and_simtime_counts_simulated_seconds():
    with vehicle(speedup=SPEEDUP) as v:
        v.heartbeat()
        set_param(v, "FS_GCS_TIMEOUT", TIMEOUT_S)
        _beat(v, 0.3)  # disarmed: silence is no failsafe
        text, _ = _silence_until_failsafe(v)
        assert text is None, f"want no failsafe while disarmed got {text!r}"
        assert set_param(v, "FS_GCS_ENABLE", 0, 2) == 0
        assert v.arm() == 0
        _beat(v, 0.3)
        text, _ = _silence_until_failsafe(v)
        assert text is None, f"want no failsafe with FS_GCS_ENABLE 0 got {text!r}"
        # FS_GCS_SIMTIME 1 at 20x: 5 simulated s pass between two heartbeats 0.25 s apart
        set_param(v, "FS_GCS_ENABLE", 1, 2)
        set_param(v, "FS_GCS_TIMEOUT", 1.0)
        set_param(v, "FS_GCS_SIMTIME", 1, 2)
        texts = _beat(v, 1.0, period_s=0.25)
        assert [t for t in texts if "heartbeat lost" in t], (
            f"want the simulated-time timeout to trip at speed-up {SPEEDUP} got {texts}"
        )
