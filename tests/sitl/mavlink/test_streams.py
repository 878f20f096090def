"""sitl/mavlink/streams.py: ArduSub default rates, group requests, sticky SET_MESSAGE_INTERVAL."""

from __future__ import annotations

import numpy as np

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


def test_locked_cohorts_and_skip_to_are_what_due_at_every_step_gives():
    """Where ``locked_after`` gives the cohorts, ``due(j)`` is the ids of those whose interval
    divides j; ``skip_to`` leaves the table as ``due`` at every step before it: through
    random group rates, message intervals and blocks of random lengths."""
    rng = np.random.default_rng(7)
    stepped = StreamTable(0.01, available=set(ENCODERS))
    skipped = StreamTable(0.01, available=set(ENCODERS))
    k, locked = 0, 0
    for _ in range(300):
        change = int(rng.integers(4))
        stream = int(rng.choice([1, 2, 3, 6, 10, 11, 12]))
        hz = float(rng.choice([0.0, 1.0, 2.0, 3.0, 4.0, 7.0, 10.0]))
        msgid = int(rng.choice([30, 74, 147, 0]))
        us = float(rng.choice([-1.0, 0.0, 20000.0, 142857.0]))
        for t in (stepped, skipped):
            if change == 0:
                t.request_data_stream(stream, hz, start=True)
            elif change == 1:
                t.set_interval(msgid, us)
        cohorts = skipped.locked_after(k)
        n = int(rng.integers(1, 120))
        for j in range(k + 1, k + n):
            got = set(stepped.due(j))
            if cohorts is not None:
                want = {m for iv, ids in cohorts if j % iv == 0 for m in ids}
                assert got == want, f"want {sorted(want)} due at step {j} got {sorted(got)}"
        locked += cohorts is not None
        skipped.skip_to(k + n)
        k += n
        assert skipped.next_due == stepped.next_due, f"want the next due step alike at {k}"
        assert set(skipped.due(k)) == set(stepped.due(k)), f"want the same ids due at {k}"
    assert 50 < locked < 300, f"want locked and unlocked tables both met got {locked} of 300"
