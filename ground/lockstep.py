"""Lock-step: simulated time advances only as far as the client lets it, in whole steps.

remus-sitl paused (``--paused``, or parameter SIM_PAUSE = 1) keeps answering MAVLink but runs
no physics step, so whatever the client sends meanwhile takes effect exactly at the next step;
SIM_STEP = N then runs exactly N steps (at the SIM_SPEEDUP pacing) and stops again.
:class:`LockStep` drives that in chunks of at most ``chunk_s`` simulated seconds and serves
the telemetry as an ordered sample stream (:class:`ground.waits.Samples`). After each chunk:

1. it waits until the vehicle's time is exactly the chunk's end, with TIMESYNC: remus-sitl
   answers with its simulated clock, on the same socket and after everything the steps sent,
   so an answer saying "t = end" means every message of the chunk is in;
2. it folds the chunk's messages, in arrival order, into its own tracker, one sample each;
3. it checks the MAVLink sequence numbers: a lost message would make the samples (and the
   result) differ between runs, so that is an error (:class:`ground.errors.TelemetryLost`).

Unsolicited HEARTBEATs are not folded: besides its phase-locked stream the vehicle sends one
whenever a *wall* second passed without, after whatever step it is at, i.e. at a
load-dependent place in the sequence. Mode and armed come from HEARTBEATs requested at a
chunk's end instead (while a wait reads them, and after commands that change them). Nothing
here depends on the wall clock but the bounds of a wait for an answer.
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.commands import Context, param_name, request_message
from ground.errors import CommandDenied, GroundError, LinkLostError, TelemetryLost, WaitTimeout
from ground.telemetry import Fields, Telemetry, TelemetryTracker
from ground.waits import LINK_TIMEOUT_S, to_ms

ML = mavlink  # the MAVLink 2 dialect, whatever pymavlink's default (MAVLINK20)
DT_MS = 10  # remus-sitl's physics step (ms of simulated time)
#: Default chunk of simulated time per SIM_STEP (s): ~60 telemetry messages at the default
#: rates, far below what a UDP receive buffer holds while this process is descheduled.
DEFAULT_CHUNK_S = 1.0
#: Wall seconds before the next TIMESYNC question while a chunk runs and no message has shown
#: its end: the first wait, doubled after each question up to the longest. A chunk that ends
#: between two telemetry instants (any end off the 10 Hz grid) shows its end only by a
#: question, so a fixed long wait would cost every such chunk that wait.
FIRST_POLL_S = 0.0005
POLL_S = 0.05
#: Wall seconds simulated time may stand still while stepping before that is an error
#: (generous: progress, not speed, is what is checked, so slow machines and speed-ups pass).
STALL_S = 60.0
#: Messages asked for when lock-step starts, so the first samples have a full picture.
SEED_IDS = (
    ML.MAVLINK_MSG_ID_HEARTBEAT, ML.MAVLINK_MSG_ID_SYSTEM_TIME, ML.MAVLINK_MSG_ID_ATTITUDE,
    ML.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, ML.MAVLINK_MSG_ID_VFR_HUD,
)  # fmt: skip
_TOKEN_BASE = 0x4C53_0000_0000  # TIMESYNC ts1 values of ours ("LS"), never 0


def _ms(sample: Fields) -> int:
    """``waits.ms`` of the sample these fields make (``Telemetry.time_boot_s`` is 0.0 unset)."""
    return to_ms(sample.get("time_boot_s", 0.0))


def chunk_steps(chunk_s: float) -> int:
    """Steps in a chunk of ``chunk_s`` simulated seconds; ValueError below one step."""
    if not chunk_s * 1000 >= DT_MS:
        raise ValueError(f"chunk_s must be at least one step ({DT_MS} ms), got {chunk_s!r}")
    return round(chunk_s * 1000 / DT_MS)


class LockStep:
    """A paused remus-sitl stepped by the client; an ordered, repeatable sample stream."""

    def __init__(self, ctx: Context, *, max_rpm: float, chunk_s: float = DEFAULT_CHUNK_S) -> None:
        """Start at the vehicle's current (paused) time; SIM_PAUSE must already be 1.

        Args:
            ctx: the command context.
            max_rpm: the vehicle's propeller limit (rpm), for telemetry's rpm fallback.
            chunk_s: the most simulated time one SIM_STEP runs (s).
        """
        self.wants_mode = False
        self.chunk_steps = chunk_steps(chunk_s)
        self._ctx = ctx
        ids = {"target_system": ctx.target_system, "target_component": ctx.target_component}
        self._tracker = TelemetryTracker(**ids, max_rpm=max_rpm)
        self._journal = ctx.link.open_subscription(None)
        self._inbox: deque[Any] = deque()
        #: The samples not read yet, as the tracker's fields (``Telemetry`` built when read:
        #: most are passed over by ``advance_to`` and ``current``).
        self._pending: deque[Fields] = deque()
        self._solicited: set[int] = set()
        self._token = 0
        self._seen_ms = -1
        try:
            self.vehicle_ms = self._timesync()
            self._inbox.clear()  # telemetry from before the pause is not part of the run
            self._lost = ctx.link.lost
            for msgid in SEED_IDS:
                self._request(msgid)
            self._fold()
        except BaseException:
            self.close()
            raise
        self.now_ms = self.vehicle_ms
        self._last: Fields = self._tracker.fields()  # the last sample read
        self._pending.clear()

    def close(self) -> None:
        """Stop reading the link (the vehicle stays paused)."""
        self._ctx.link.close_subscription(self._journal)

    # -- the sample stream (ground.waits.Samples) ---------------------------------------------

    @property
    def has_time(self) -> bool:
        """Always: the time is known from the start."""
        return True

    def current(self) -> Telemetry:
        """The telemetry at the reader's position, stamped with the reader's time.

        Includes what arrived for that time since (replies to commands sent there).
        """
        self._fold()
        while self._pending and _ms(self._pending[0]) <= self.now_ms:
            self._last = self._pending.popleft()
        return Telemetry(**{**self._last, "time_boot_s": self.now_ms / 1000.0})

    def catch_up(self) -> None:
        """Move the reader to the vehicle's time (before a command: it lands there).

        A wait can end on a sample up to one chunk before the vehicle's time; what the
        program does next happens at the vehicle's time, and so do the waits after it.
        """
        self._fold()
        while self._pending:
            self._last = self._pending.popleft()
        self.now_ms = max(self.now_ms, self.vehicle_ms)

    def latest(self) -> Telemetry:
        """The newest state folded in (after replies to commands just sent)."""
        self._fold()
        return self._tracker.snapshot()

    def next(self, limit_ms: int) -> Telemetry | None:
        """The next sample with time <= ``limit_ms``, stepping the vehicle as far as needed.

        The vehicle never runs past ``limit_ms`` (rounded up to a whole step); None once every
        sample up to it has been read.
        """
        head = self._next_fields(limit_ms)
        return None if head is None else Telemetry(**head)

    def _next_fields(self, limit_ms: int) -> Fields | None:
        """``next`` as the tracker's fields (no ``Telemetry`` built)."""
        while not self._pending:
            if self.vehicle_ms >= limit_ms:
                self.now_ms = max(self.now_ms, limit_ms)
                return None
            steps = -(-(limit_ms - self.vehicle_ms) // DT_MS)
            self._chunk(min(self.chunk_steps, steps))
        head = self._pending[0]
        if _ms(head) > limit_ms:
            self.now_ms = max(self.now_ms, limit_ms)
            return None
        self._last = self._pending.popleft()
        self.now_ms = max(self.now_ms, _ms(head))
        return head

    def advance_to(self, t_ms: int) -> None:
        """Read every sample up to ``t_ms``; the vehicle then stands at ``t_ms`` (if not past)."""
        while self._next_fields(t_ms) is not None:
            pass

    def refresh_mode(self) -> Telemetry:
        """Ask for a HEARTBEAT now and return the newest state with it folded in."""
        self._request(ML.MAVLINK_MSG_ID_HEARTBEAT)
        return self.latest()

    # -- one chunk -----------------------------------------------------------------------------

    def _chunk(self, steps: int) -> None:
        target = self.vehicle_ms + steps * DT_MS
        self._sim_step(steps)
        self._reach(target)
        self.vehicle_ms = target
        if self.wants_mode:
            self._request(ML.MAVLINK_MSG_ID_HEARTBEAT)
        self._fold()
        lost = self._ctx.link.lost - self._lost
        if lost:
            raise TelemetryLost(
                f"{lost} telemetry message(s) from the vehicle lost by t={target / 1000:.2f} s: "
                "the result would depend on timing (machine overloaded?); stopping"
            )

    def _sim_step(self, steps: int) -> None:
        """PARAM_SET SIM_STEP once (it adds to the steps left: never re-sent) and its echo."""
        ctx = self._ctx
        ctx.link.send("param_set", **ctx.target(), param_id=b"SIM_STEP",
                      param_value=float(steps), param_type=ML.MAV_PARAM_TYPE_REAL32)  # fmt: skip
        refusal = None
        deadline = time.monotonic() + ctx.ack_timeout_s
        while (left := deadline - time.monotonic()) > 0:
            for msg in self._pull(left):
                kind = msg.get_type()
                if kind == "STATUSTEXT" and "SIM_STEP" in str(msg.text):
                    refusal = str(msg.text)
                elif kind == "PARAM_VALUE" and param_name(msg) == "SIM_STEP":
                    if refusal is not None:
                        raise CommandDenied(f"SIM_STEP {steps} refused", reason=refusal)
                    return
        raise CommandDenied(
            f"SIM_STEP {steps}: no PARAM_VALUE echo within {ctx.ack_timeout_s:g} s "
            "(lock-step needs remus-sitl)"
        )

    def _reach(self, target_ms: int) -> None:
        """Return once the vehicle's time is ``target_ms`` and everything before it is in."""
        progress_ms, progress_wall = self.vehicle_ms, time.monotonic()
        poll_s = FIRST_POLL_S
        while (t := self._timesync()) != target_ms:
            if t > target_ms:
                raise GroundError(
                    f"simulated time ran past t={target_ms / 1000:.2f} s to t={t / 1000:.2f} s: "
                    "something else is stepping the vehicle or resumed it"
                )
            now = time.monotonic()
            if t > progress_ms:
                progress_ms, progress_wall = t, now
            elif now - progress_wall > STALL_S:
                raise WaitTimeout(
                    f"want t={target_ms / 1000:.2f} s got t={t / 1000:.2f} s: simulated time "
                    f"has not moved for {STALL_S:g} s (paused by another client?)"
                )
            deadline = now + poll_s
            poll_s = min(2.0 * poll_s, POLL_S)
            while self._seen_ms < target_ms and (left := deadline - time.monotonic()) > 0:
                self._pull(left)  # the chunk's last telemetry ends this early

    def _timesync(self) -> int:
        """The vehicle's time (ms) from a TIMESYNC answer (remus-sitl: its simulated clock)."""
        self._token += 1
        token = _TOKEN_BASE + self._token
        self._ctx.link.send("timesync", tc1=0, ts1=token)
        deadline = time.monotonic() + LINK_TIMEOUT_S
        while (left := deadline - time.monotonic()) > 0:
            for msg in self._pull(left):
                if msg.get_type() == "TIMESYNC" and msg.ts1 == token:
                    return round(float(msg.tc1) / 1e6)
        raise LinkLostError(
            f"no TIMESYNC answer from the vehicle on {self._ctx.link.url} within "
            f"{LINK_TIMEOUT_S:g} s (lock-step needs remus-sitl)"
        )

    # -- the journal ---------------------------------------------------------------------------

    def _pull(self, timeout_s: float) -> list[Any]:
        """Move what the link received into the inbox (waiting up to ``timeout_s`` for one)."""
        got = []
        msg = self._journal.get(timeout_s)
        while msg is not None:
            got.append(msg)
            self._seen_ms = max(self._seen_ms, getattr(msg, "time_boot_ms", -1))
            msg = self._journal.get(0.0)
        self._inbox.extend(got)
        return got

    def _request(self, msgid: int) -> None:
        reply = request_message(self._ctx, msgid)
        if msgid == ML.MAVLINK_MSG_ID_HEARTBEAT:
            self._solicited.add(id(reply))  # still referenced by the inbox until folded

    def _fold(self) -> None:
        self._pull(0.0)
        while self._inbox:
            msg = self._inbox.popleft()
            if msg.get_type() == "HEARTBEAT" and id(msg) not in self._solicited:
                continue
            if self._tracker.folds(msg):
                self._tracker.update(msg)
                self._pending.append(self._tracker.fields())
        self._solicited.clear()
