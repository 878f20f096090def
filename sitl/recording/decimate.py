"""Which physics steps a decimated recording keeps (pure; no rerun).

At ``--record-hz N`` the series are a sample of the true ones at exact step times: the first
step of every 1/N s slot, never an average. Besides the grid, a step where something jumps is
kept exactly, together with the step just before it, so the plots show the jump at its own step
(not rounded to the grid) as a vertical edge between two true samples:

* the vehicle mode or arming changed;
* a setpoint channel switched mode (depth <-> pitch <-> manual, heading <-> yaw rate, rpm <->
  speed), or an active channel jumped by its ``STEP_TOLERANCE`` or more between two
  consecutive steps. Guidance that moves a setpoint a little every step (LOS headings in
  AUTO, a depth nudged by the stick) is a continuous signal: it is sampled, not kept.
"""

from __future__ import annotations

import math
from typing import Any

#: A change of an active setpoint channel between two consecutive steps of at least this is a
#: step (SI: m, rad, rad/s, rpm, m/s, rad). Each is at most the tolerance below which
#: ``remus-ground review`` does not call a change a step (depth 0.05 m, pitch 0.5 deg, heading
#: 1 deg, yaw rate 0.2 deg/s, speed 0.02 m/s, rpm 10), so the review of a decimated file has
#: the same rows at the same times. Guidance moves a setpoint less per update: the AUTO
#: executor's LOS heading mostly well under 1 deg per 0.1 s tick (up to 1.1 deg in a tight
#: turn, then kept), the stick nudges the depth 5 mm a step.
STEP_TOLERANCE = {
    "depth": 0.01,
    "pitch": math.radians(0.1),
    "heading": math.radians(0.999),
    "yaw_rate": math.radians(0.1),
    "rpm": 1.0,
    "speed": 0.01,
    "delta_s": math.radians(0.1),
    "delta_r": math.radians(0.1),
}
#: The channel each setpoint mode uses (mode names of ``autopilot.types``).
_CHANNEL = {
    "DEPTH": "depth",
    "PITCH": "pitch",
    "HEADING": "heading",
    "YAW_RATE": "yaw_rate",
    "RPM": "rpm",
    "SPEED": "speed",
}
_MANUAL = {"pitch_mode": "delta_s", "yaw_mode": "delta_r"}


def stride(record_hz: float | None, dt: float) -> int:
    """Physics steps per recorded sample.

    Args:
        record_hz: Recording rate (Hz); None records every step.
        dt: Physics step (s).

    Returns:
        1 for every step, else 1 / (record_hz * dt).

    Raises:
        ValueError: the rate is not positive, above the physics rate, or 1/rate is not a
            whole number of physics steps.
    """
    if record_hz is None:
        return 1
    physics_hz = 1.0 / dt
    steps = physics_hz / record_hz if record_hz > 0 else math.inf
    if not (math.isfinite(steps) and steps >= 1.0 - 1e-9 and abs(steps - round(steps)) < 1e-6):
        raise ValueError(
            f"--record-hz {record_hz:g}: want a rate that divides the {physics_hz:g} Hz physics "
            f"rate (e.g. {physics_hz:g}, {physics_hz / 2:g}, {physics_hz / 10:g}, 1)"
        )
    return round(steps)


def _channels(sp: Any) -> list[tuple[str, float]]:
    """(channel, value) of each channel the setpoint's modes use."""
    out = []
    for attr in ("pitch_mode", "yaw_mode", "speed_mode"):
        name = getattr(getattr(sp, attr), "name", str(getattr(sp, attr)))
        channel = _CHANNEL.get(name) or _MANUAL.get(attr)
        if channel is not None:
            out.append((channel, float(getattr(sp, channel))))
    return out


def is_step(prev: Any, new: Any) -> bool:
    """Whether the setpoint jumped between two consecutive physics steps.

    Args:
        prev: Setpoint of the previous step (None: nothing in force, e.g. disarmed).
        new: Setpoint of this step.

    Returns:
        True on a change of presence or of any mode, or when an active channel moved by
        ``STEP_TOLERANCE`` or more (headings compared across north).
    """
    if prev is None or new is None:
        return prev is not new
    if (prev.pitch_mode, prev.yaw_mode, prev.speed_mode) != (
        new.pitch_mode,
        new.yaw_mode,
        new.speed_mode,
    ):
        return True
    for (channel, a), (_, b) in zip(_channels(prev), _channels(new), strict=True):
        d = math.remainder(b - a, 2.0 * math.pi) if channel == "heading" else b - a
        if abs(d) >= STEP_TOLERANCE[channel]:
            return True
    return False


#: A buffered step: (t, wall ns, state, controller state, command, setpoint, mode, armed).
Step = tuple[float, int, Any, Any, Any, Any, Any, bool]


class Sampler:
    """Which of a decimated recording's steps to buffer, one step at a time.

    The first step of each 1/hz slot, and at a jump (``is_step``, a mode or arming change)
    the step itself with the one before it, which is held back (``held``) until the next step
    says whether it is needed.
    """

    __slots__ = ("_hz", "_last", "_slot", "held")

    def __init__(self, hz: float) -> None:
        """A sampler at ``hz`` (the recording rate)."""
        self._hz = hz
        self._last: tuple[Any, Any, bool] = (None, None, True)  # setpoint, mode, armed
        self._slot = -1
        #: The latest step, when it was not buffered (the end of a run buffers it too).
        self.held: Step | None = None

    def keep(self, step: Step) -> tuple[Step, ...]:
        """The steps to buffer now, in order, for this step (none, it, or the held one and it)."""
        t, setpoint, mode, armed = step[0], step[5], step[6], step[7]
        sp0, mode0, armed0 = self._last
        jumped = (
            mode != mode0 or armed != armed0 or (setpoint is not sp0 and is_step(sp0, setpoint))
        )
        self._last = (setpoint, mode, armed)
        slot = int(t * self._hz + 1e-6)
        held = self.held
        if jumped or slot != self._slot:
            self._slot, self.held = slot, None
            # the step before a jump: a vertical edge in the plots
            return (held, step) if jumped and held is not None else (step,)
        self.held = step  # kept aside, with its own wall time, in case the next step jumps
        return ()
