"""ground/waits.py: waits decided on every sample in order, and the free-running journal."""

from __future__ import annotations

import itertools
import random
from collections import deque

import pytest

from ground.conditions import Below, Check, Near, compile_check
from ground.errors import WaitTimeout
from ground.telemetry import Telemetry
from ground.waits import Hold, LiveSamples, ms, wait_all, wait_for

TIME_TOL_S = 1e-9


class Script:
    """A Samples source from a list of (time s, depth m): what a lock-step stream serves."""

    def __init__(self, samples: list[tuple[float, float]]) -> None:
        self.wants_mode = False
        self.modes_asked: list[bool] = []
        self._queue = deque(Telemetry(time_boot_s=t, depth_m=d) for t, d in samples)
        self._current = self._queue.popleft()
        self.read: list[float] = [self._current.time_boot_s]

    @property
    def has_time(self) -> bool:
        return True

    def current(self) -> Telemetry:
        return self._current

    def next(self, limit_ms: int) -> Telemetry | None:
        self.modes_asked.append(self.wants_mode)
        if not self._queue or ms(self._queue[0]) > limit_ms:
            return None
        self._current = self._queue.popleft()
        self.read.append(self._current.time_boot_s)
        return self._current


def _wait(samples: Script, *, timeout_s: float, hold_s: float = 0.0) -> Telemetry:
    check = compile_check(None, {"depth_m": Near(10.0, 0.1)})
    return wait_for(samples, check, timeout_s=timeout_s, hold_s=hold_s)


def test_a_sample_between_wakeups_is_not_missed():
    # One sample in band, between two out of band: a snapshot taken on waking up can miss it.
    samples = Script([(0.0, 5.0), (0.1, 9.0), (0.2, 10.05), (0.3, 11.0)])
    tel = _wait(samples, timeout_s=1.0)
    assert abs(tel.time_boot_s - 0.2) <= TIME_TOL_S, f"want t=0.2 s got t={tel.time_boot_s}"
    assert samples.read == [0.0, 0.1, 0.2], f"want samples read in order got {samples.read}"


def test_a_hold_passes_when_time_reaches_its_end_with_no_break():
    # Samples at 0.3 s apart: the hold of 0.5 s from t=0.2 ends at t=0.7 between samples.
    samples = Script([(0.0, 5.0), (0.2, 10.0), (0.5, 10.02), (0.8, 10.01), (1.1, 10.0)])
    tel = _wait(samples, timeout_s=1.0, hold_s=0.5)
    assert abs(tel.time_boot_s - 0.7) <= TIME_TOL_S, f"want t=0.70 s got t={tel.time_boot_s}"
    assert tel.depth_m == 10.02, f"want the held value of t=0.5 s got {tel.depth_m}"
    assert samples.read[-1] == 0.5, f"want no sample read past the hold got {samples.read}"


def test_a_break_restarts_the_hold_and_a_late_break_fails_at_its_time():
    ok = Script([(0.0, 10.0), (0.3, 12.0), (0.6, 10.0), (1.0, 10.0), (1.6, 10.0)])
    tel = _wait(ok, timeout_s=1.0, hold_s=1.0)
    assert abs(tel.time_boot_s - 1.6) <= TIME_TOL_S, f"want t=1.60 s got t={tel.time_boot_s}"
    late = Script([(0.0, 5.0), (0.9, 10.0), (1.5, 12.0), (2.0, 10.0)])
    with pytest.raises(WaitTimeout) as info:
        _wait(late, timeout_s=1.0, hold_s=1.0)
    want = "got 12 at t=1.50 s (held from t=0.90 s, lost at t=1.50 s) (budget 1 s from t=0.00 s)"
    assert want in str(info.value), f"want {want!r} got {info.value}"


def test_a_budget_ends_at_its_deadline_not_at_the_next_sample():
    samples = Script([(0.0, 5.0), (0.4, 6.0), (3.0, 10.0)])
    with pytest.raises(WaitTimeout, match=r"want depth_m 10 \(± 0\.1\) got 6 at t=1\.00 s"):
        _wait(samples, timeout_s=1.0)
    assert samples.read == [0.0, 0.4], f"want nothing read past the deadline got {samples.read}"


def test_only_waits_that_read_mode_ask_for_it():
    samples = Script([(0.0, 5.0), (0.1, 10.0)])
    _wait(samples, timeout_s=1.0)
    assert samples.modes_asked == [False], f"want no HEARTBEAT asked got {samples.modes_asked}"
    samples = Script([(0.0, 5.0), (0.1, 10.0)])
    check = compile_check(None, {"armed": False, "depth_m": Near(10.0, 0.1)})
    wait_for(samples, check, timeout_s=1.0, hold_s=0.0)
    assert samples.modes_asked == [True], f"want HEARTBEAT asked got {samples.modes_asked}"
    assert samples.wants_mode is False, "want the request switched off after the wait"


def _alone(
    samples: Script, check: Check, timeout_s: float, hold_s: float
) -> Telemetry | WaitTimeout:
    try:
        return wait_for(samples, check, timeout_s=timeout_s, hold_s=hold_s)
    except WaitTimeout as exc:
        return exc


def test_waits_read_together_each_decide_as_alone_from_the_same_start():
    rng = random.Random(5)
    for trial in range(200):
        times = sorted({round(rng.uniform(0.0, 4.0), 2) for _ in range(rng.randint(2, 25))})
        script = [(0.0, 9.0), *((t, rng.choice([9.0, 10.0, 10.05, 11.0])) for t in times if t)]
        waits = [(compile_check(None, {"depth_m": Near(rng.choice([9.0, 10.0, 11.0]), 0.1)}),
                  rng.choice([0.0, 0.5, 1.0, 2.5]), rng.choice([0.0, 0.3, 1.0]))
                 for _ in range(rng.randint(1, 4))]  # fmt: skip
        together = wait_all(Script(script), waits)
        for (check, timeout_s, hold_s), got in zip(waits, together, strict=True):
            alone = _alone(Script(script), check, timeout_s, hold_s)
            if isinstance(alone, WaitTimeout):
                assert str(got.error) == str(alone), f"trial {trial}: want {alone} got {got}"
            else:
                want = (True, alone, alone.time_boot_s)
                assert (got.passed, got.tel, got.at_s) == want, (
                    f"trial {trial}: want {want} got {got}"
                )


def test_a_short_budget_fails_at_its_deadline_while_a_longer_wait_goes_on():
    # A mission that ends at t=34.5 with the vehicle surfaced: "complete within 120 s"
    # passes, "at the surface within 30 s" fails at t=30 although it is true at 34.5.
    samples = Script([(0.0, 5.0), (20.0, 2.0), (30.5, 1.0), (34.5, 0.55), (40.0, 0.5)])
    complete = compile_check(lambda t: t.depth_m < 0.6, {}, want="mission complete")
    surface = compile_check(None, {"depth_m": Below(0.6)})
    done, up = wait_all(samples, [(complete, 120.0, 0.0), (surface, 30.0, 0.0)])
    assert (done.passed, done.at_s) == (True, 34.5), f"want complete at t=34.50 s got {done}"
    assert (up.passed, up.at_s) == (False, 30.0), f"want the surface check failed at t=30 got {up}"
    assert "got 2 at t=30.00 s (budget 30 s from t=0.00 s)" in str(up.error), str(up.error)
    assert up.tel.time_boot_s == 20.0, f"want its last sample before the deadline got {up.tel}"
    assert samples.read[-1] == 34.5, f"want reading to stop at the last decision {samples.read}"


def test_hold_rule_is_settled_by():
    hold = Hold(deadline_ms=1000, hold_ms=500)
    hold.feed(1200, True)  # too late to start
    assert hold.since_ms is None
    assert hold.failed(1200)
    hold = Hold(deadline_ms=1000, hold_ms=500)
    hold.feed(1000, True)  # exactly at the deadline still counts
    assert hold.limit_ms == 1500
    assert hold.done(1500)
    assert not hold.done(1490)


def test_live_samples_fold_every_message_of_the_link(fake):
    vehicle, fv = fake
    fv.depth_ref = 3.0
    with LiveSamples(vehicle._link) as samples:
        # From the first sample on: the reader may start with no time yet (t=0), and on a
        # busy machine the fake is seconds on by the first timed message.
        times: list[float] = []
        while (tel := samples.next(ms(samples.current()) + 2000 if times else 2**31)) is not None:
            times.append(tel.time_boot_s)
            if tel.time_boot_s - times[0] >= 1.0:
                break
    gaps = [b - a for a, b in itertools.pairwise(times)]
    assert times, "want samples from the live link"
    assert min(gaps) >= 0.0, f"want samples in time order got gaps {gaps}"
    # The fake sends SYSTEM_TIME, ATTITUDE, GLOBAL_POSITION_INT, RPM every 0.1 s (sim).
    per_tick = max(times.count(t) for t in times)
    assert per_tick >= 3, f"want every message of a tick as its own sample got {per_tick}"
