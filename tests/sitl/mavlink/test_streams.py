"""sitl/mavlink/streams.py: ArduSub default rates, group requests, sticky SET_MESSAGE_INTERVAL."""

from __future__ import annotations

from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.streams import StreamTable

DT = 0.01


def count(table, msgid, steps=1000, start=0):
    return sum(msgid in table.due(k) for k in range(start, start + steps))


def test_ardusub_defaults_over_10_s():
    t = StreamTable(DT, available=ENCODERS)
    got = {m: 0 for m in (0, 1, 30, 33, 74, 137, 2)}
    for k in range(1000):
        for m in t.due(k):
            if m in got:
                got[m] += 1
    want = {0: 10, 1: 20, 30: 100, 33: 31, 74: 100, 137: 20, 2: 31}  # 3 Hz = every 33rd step
    assert got == want, f"want {want} got {got}"


def test_set_message_interval_is_sticky_over_group_requests():
    t = StreamTable(DT, available=ENCODERS)
    assert t.set_interval(30, 20000)
    t.request_data_stream(0, 4.0, start=True)
    assert count(t, 30) == 500
    assert count(t, 74, start=1000) == 40
    assert t.interval_us(30) == 20000


def test_interval_zero_restores_group_rate_and_minus_one_disables():
    t = StreamTable(DT, available=ENCODERS)
    t.set_interval(30, -1)
    assert count(t, 30) == 0
    assert t.interval_us(30) == -1
    t.set_interval(30, 0)
    assert count(t, 30, start=1000) == 100


def test_unavailable_message_refused():
    assert not StreamTable(DT, available=ENCODERS).set_interval(
        246, 1000
    )  # ADSB_VEHICLE: in the dialect, never sent


def test_phase_locked_to_step_zero():
    t = StreamTable(DT, available=ENCODERS)
    for k in range(37):
        t.due(k)
    t.set_interval(32, 50000)
    steps = [k for k in range(37, 200) if 32 in t.due(k)]
    assert all(k % 5 == 0 for k in steps), steps
