"""Waits in simulated time, decided on every telemetry sample in order.

A *sample* is the vehicle's telemetry right after one message from it was folded in, stamped
with the vehicle's time (the latest ``time_boot_ms``); between samples the values hold (zero
order hold). A wait never looks at "the latest snapshot when it woke up", which would see a
load-dependent subset of the samples: it reads them one by one from a :class:`Samples`
source, either :class:`LiveSamples` (a journal of the free-running link) or the lock-step
driver (:mod:`ground.lockstep`), which makes simulated time advance only as far as the wait
needs. :class:`Hold` is the decision rule ("settled by"): the condition must start holding
by the deadline and then keep holding for ``hold_s``; a break restarts the hold.
"""

from __future__ import annotations

import dataclasses
from collections import deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol

from ground.conditions import Check, compile_check
from ground.errors import LinkLostError, WaitTimeout
from ground.link import Link
from ground.telemetry import Telemetry, TelemetryTracker

#: Wall seconds of silence from the vehicle before a wait gives up (MAVProxy uses 5 s; a
#: vehicle sends HEARTBEAT at >= 1 Hz of wall time however slow its simulation is).
LINK_TIMEOUT_S = 10.0
_FAR_MS = 1 << 62


def ms(tel: Telemetry) -> int:
    """A sample's time in whole milliseconds (exact: it came from ``time_boot_ms``)."""
    return to_ms(tel.time_boot_s)


def to_ms(t_s: float) -> int:
    """A reported time (s, from ``time_boot_ms``) in whole milliseconds, exactly."""
    return round(t_s * 1000.0)


class Samples(Protocol):
    """An ordered source of telemetry samples."""

    wants_mode: bool  # the current wait reads mode / armed (lock-step asks for HEARTBEAT)

    @property
    def has_time(self) -> bool:
        """Whether any sample carried the vehicle's time yet."""
        ...

    def current(self) -> Telemetry:
        """The telemetry at the reader's position (its time is the reader's 'now')."""
        ...

    def next(self, limit_ms: int) -> Telemetry | None:
        """The next sample if its time is <= ``limit_ms``; None once time has passed it."""
        ...


@dataclass(slots=True)
class Hold:
    """Sample-by-sample decision of one wait (times in ms of vehicle time)."""

    deadline_ms: int  # the hold must start by then
    hold_ms: int  # and then last this long without a break
    since_ms: int | None = None
    broke: str = ""

    def feed(self, t_ms: int, ok: bool) -> None:
        """One sample at ``t_ms`` on which the condition is ``ok`` or not."""
        if ok:
            if self.since_ms is None and t_ms <= self.deadline_ms:
                self.since_ms = t_ms
        elif self.since_ms is not None:
            # A break restarts the hold, as the ArduPilot autotest's minimum_duration does:
            # "settles by T" means a hold that starts by T, not the first entry.
            held, lost = self.since_ms / 1000, t_ms / 1000
            self.broke = f" (held from t={held:.2f} s, lost at t={lost:.2f} s)"
            self.since_ms = None

    @property
    def limit_ms(self) -> int:
        """The vehicle time up to which the wait still needs samples."""
        return self.deadline_ms if self.since_ms is None else self.since_ms + self.hold_ms

    def done(self, t_ms: int) -> bool:
        """Whether the hold has lasted long enough at ``t_ms``."""
        return self.since_ms is not None and t_ms - self.since_ms >= self.hold_ms

    def failed(self, t_ms: int) -> bool:
        """Whether the hold cannot start any more at ``t_ms``."""
        return self.since_ms is None and t_ms > self.deadline_ms


@dataclass(frozen=True, slots=True)
class Wait:
    """One condition of several decided together (``Vehicle.wait_all``).

    As ``Vehicle.wait_until``'s arguments: Telemetry field conditions (``fields``, e.g.
    ``{"depth_m": Near(10, tol=0.2)}``) and/or a ``predicate``, which must start holding
    within ``timeout_s`` simulated seconds and then hold ``hold_s``.
    """

    timeout_s: float
    hold_s: float = 0.0
    fields: Mapping[str, Any] = field(default_factory=dict)
    predicate: Callable[[Telemetry], bool] | None = None
    want: str | None = None

    def compiled(self) -> tuple[Check, float, float]:
        """What :func:`wait_all` takes (raises ValueError for an unknown field)."""
        return (
            compile_check(self.predicate, self.fields, want=self.want),
            self.timeout_s,
            self.hold_s,
        )


@dataclass(frozen=True, slots=True)
class Decision:
    """How one of several waits read together ended (:func:`wait_all`).

    ``tel`` is the sample it passed on (after a hold: the held values when the hold was
    complete) or, when it failed, the last sample before it was decided; ``at_s`` is when it
    was decided (vehicle time, s); ``error`` says why it failed (None: it passed).
    """

    tel: Telemetry
    at_s: float
    error: WaitTimeout | None = None

    @property
    def passed(self) -> bool:
        """True when the condition held in time."""
        return self.error is None

    def result(self) -> Telemetry:
        """The telemetry it passed on (what ``wait_until`` returns).

        Raises:
            WaitTimeout: it failed (``error``).
        """
        if self.error is not None:
            raise self.error
        return self.tel


def wait_for(samples: Samples, check: Check, *, timeout_s: float, hold_s: float) -> Telemetry:
    """Read samples until ``check`` has held ``hold_s`` (starting within ``timeout_s``).

    Returns:
        The telemetry at which the wait succeeded: the sample where the condition held, or
        (after a hold) the held values at the moment the hold was complete.

    Raises:
        WaitTimeout: "want X (± tol) got Y at t=..." when the budget ran out.
    """
    (decided,) = wait_all(samples, [(check, timeout_s, hold_s)])
    return decided.result()


def wait_all(samples: Samples, waits: Sequence[tuple[Check, float, float]]) -> list[Decision]:
    """Decide several waits on one reading of the samples, each from the same start.

    Each ``(check, timeout_s, hold_s)`` is decided as :func:`wait_for` alone would decide it
    from here, on every sample, however long the others take: its condition must start
    holding within its own ``timeout_s``. Reading stops when all are decided (in lock-step the
    vehicle then stands at the last decision).

    Returns:
        One decision per wait, in the order given.
    """
    tel = samples.current()
    while not samples.has_time and (first := samples.next(_FAR_MS)) is not None:
        tel = first  # nothing timed yet (just connected): time starts at the first sample
    start = ms(tel)
    holds = [
        Hold(deadline_ms=start + round(t * 1000), hold_ms=round(h * 1000)) for _, t, h in waits
    ]
    out: list[Decision | None] = [None] * len(waits)
    samples.wants_mode = any(check.reads_mode for check, _, _ in waits)

    def fail(i: int, at_ms: int) -> Decision:
        check, budget_s, _ = waits[i]
        why = _timeout(check, tel, holds[i], at_ms=at_ms, start_ms=start, budget_s=budget_s)
        return Decision(tel, at_ms / 1000.0, why)

    def feed() -> None:
        t = ms(tel)
        for i, (check, _, _) in enumerate(waits):
            if out[i] is None:
                hold = holds[i]
                hold.feed(t, check.predicate(tel))
                if hold.done(t):
                    out[i] = Decision(tel, tel.time_boot_s)
                elif hold.failed(t):
                    out[i] = fail(i, t)

    try:
        feed()
        while open_ := [i for i, d in enumerate(out) if d is None]:
            nxt = samples.next(max(holds[i].limit_ms for i in open_))
            t_next = _FAR_MS if nxt is None else ms(nxt)
            for i in open_:  # time passes a limit before the next sample: decided there
                limit = holds[i].limit_ms
                if limit < t_next:
                    if holds[i].since_ms is not None:
                        held = dataclasses.replace(tel, time_boot_s=limit / 1000.0)
                        out[i] = Decision(held, held.time_boot_s)
                    else:
                        out[i] = fail(i, limit)
            if nxt is None:
                break
            tel = nxt
            feed()
        return [d for d in out if d is not None]
    finally:
        samples.wants_mode = False


def _timeout(
    check: Check, tel: Telemetry, hold: Hold, *, at_ms: int, start_ms: int, budget_s: float
) -> WaitTimeout:
    return WaitTimeout(
        f"want {check.describe_want()} got {check.describe_got(tel)} at t={at_ms / 1000:.2f} s"
        f"{hold.broke} (budget {budget_s:g} s from t={start_ms / 1000:.2f} s)"
    )


class LiveSamples:
    """Every message of a free-running link in arrival order, folded from a tracker copy.

    Use as a context manager around one wait; a vehicle silent for ``silence_s`` wall seconds
    raises LinkLostError.
    """

    def __init__(self, link: Link, *, silence_s: float = LINK_TIMEOUT_S) -> None:
        self.wants_mode = False
        self._link, self._silence_s = link, silence_s
        with link.cond:  # the copy and the journal's first message are consecutive
            if link.tracker is None:
                raise LinkLostError("no vehicle connected")
            self._tracker: TelemetryTracker = link.tracker.copy()
            self._journal = link.open_subscription(None)
        self._current = self._tracker.snapshot()
        self._ahead: deque[Telemetry] = deque()  # read past a limit, not yet consumed

    def __enter__(self) -> LiveSamples:
        return self

    def __exit__(self, *exc: object) -> None:
        self._link.close_subscription(self._journal)

    @property
    def has_time(self) -> bool:
        """Whether any message with ``time_boot_ms`` has been folded in."""
        return self._tracker.has_time

    def current(self) -> Telemetry:
        """The telemetry at the reader's position."""
        return self._current

    def next(self, limit_ms: int) -> Telemetry | None:
        """The next sample with time <= ``limit_ms``; None when one later than that arrives."""
        if not self._ahead:
            self._ahead.append(self._receive())
        if ms(self._ahead[0]) > limit_ms:
            return None
        self._current = self._ahead.popleft()
        return self._current

    def _receive(self) -> Telemetry:
        while True:
            msg: Any = self._journal.get(self._silence_s)
            if msg is None:
                raise LinkLostError(
                    f"vehicle on {self._link.url} silent for {self._silence_s:g} s "
                    f"(last t={self._current.time_boot_s:.2f} s)"
                )
            if self._tracker.folds(msg):
                self._tracker.update(msg)
                return self._tracker.snapshot()
