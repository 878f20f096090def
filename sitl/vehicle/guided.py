"""GUIDED goto and the circling holds (CIRCLE, POSHOLD): executor-flown guidance (pure of I/O).

A torpedo cannot hover, so "go to" (MAVProxy's ``guided``: MISSION_ITEM_INT with current = 2;
QGC's "go to location": MAV_CMD_DO_REPOSITION) is a two-item mission flown by the AUTO
executor (``autopilot.mission_executor``): a waypoint at the point (LOS along the leg from
where the vehicle is, captured within the acceptance radius or passed), then an endless
loiter circle around it at the same depth (clockwise unless asked otherwise). The runner
owns the horizontal channel, the depth and the speed while it runs:

* a depth setpoint changes the goto's depth, a speed setpoint its speed (they compose);
* a heading or yaw-rate setpoint, a turn, leaving GUIDED or a new goto ends it;
* in AUTO handed to an external controller (a mission's NAV_GUIDED_ENABLE,
  ``ModeLogic.in_guided``) it is the same, and the hand-over's end ends it too;
* it runs at the executor's 10 Hz, phase-locked to k = 0 (deterministic), and at once on start.

Events: "Reached command #1" style is the mission's; a goto says "Guided: reached target,
loitering" once on the circle's capture.

``CircleHold`` is the same machinery for ArduSub's CIRCLE and POSHOLD, which a torpedo flies
as an endless circle (NAV_LOITER_UNLIM) at the depth target of the mode, whose vertical stick
still moves it: the runner owns heading and speed only, and ends when the mode does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from autopilot import mission_executor as mx
from autopilot.guidance import Point
from sitl.vehicle.auto import EXECUTOR_PERIOD_S, QUIET
from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.events import Event, Notice
from sitl.vehicle.modes import Mode
from sitl.vehicle.ticks import next_tick


@dataclass(frozen=True, slots=True, kw_only=True)
class GotoTarget:
    """Where to go (NED, m) and at what depth (m, positive down).

    Attributes:
        position: The point (NED, m).
        depth: Depth there (m).
        speed_m_s: Speed through the water (m/s), or None for the speed target in force
            (else the cruise speed).
        radius_m: Loiter radius (m), or None for the executor's default.
        is_clockwise: Loiter direction seen from above.
    """

    position: Point
    depth: float
    speed_m_s: float | None = None
    radius_m: float | None = None
    is_clockwise: bool = True


class _Flown:
    """Items the executor flies at 10 Hz while the mode logic stays in one mode."""

    def __init__(self, logic: ModeLogic, *, dt: float, emit: Callable[[Event], None]) -> None:
        self._logic, self._emit = logic, emit
        self._divisor = max(1, round(EXECUTOR_PERIOD_S / dt))
        self.reference: mx.MissionReference | None = None
        self._items: tuple[mx.MissionItem, ...] = ()
        self._state: mx.ExecutorState | None = None
        self._params = mx.ExecutorParams()
        self._mode: Mode | None = None  # the mode it flies in (None: not flying)

    def _fly(self, items: tuple[mx.MissionItem, ...], mode: Mode, s: np.ndarray, t: float, *,
             speed_m_s: float) -> None:  # fmt: skip
        """Fly ``items`` (item 0 unused) from state ``s`` at time ``t`` while in ``mode``."""
        self._items, self._mode = items, mode
        self._params = mx.ExecutorParams(cruise_speed_m_s=speed_m_s)
        self._state = mx.start(self._items, nav=mx.nav_from_state(s), params=self._params)
        self._tick(s, t)

    def stop(self) -> None:
        """End it (the channels keep their last references)."""
        self.reference, self._state, self._mode = None, None, None

    def set_speed(self, speed_m_s: float) -> None:
        """A speed setpoint while it flies (m/s)."""
        if self._state is not None:
            self._state = replace(self._state, speed_m_s=speed_m_s)

    def _holds(self) -> bool:
        """Whether what it flies still holds: the mode logic is still in its mode."""
        return self._logic.mode is self._mode

    def quiet_until(self, k: int) -> int:
        """The first step from ``k`` at which ``update`` may do something (``k``: now)."""
        if self._mode is None:
            return QUIET
        if not self._holds():
            return k
        return next_tick(k, self._divisor)

    def update(self, k: int, s: np.ndarray, t: float) -> None:
        """Once per physics step: end outside its mode, else run when due (10 Hz)."""
        if self._mode is None:
            return
        if not self._holds():
            self.stop()
            return
        if k % self._divisor == 0:
            self._tick(s, t)

    def _depth(self, ref: mx.MissionReference) -> float:
        """The depth the vertical channel holds: the reference's."""
        return ref.depth

    def _tick(self, s: np.ndarray, t: float) -> None:
        state = self._state
        assert state is not None
        out = mx.step(state, items=self._items, nav=mx.nav_from_state(s), t_s=t,
                      params=self._params)  # fmt: skip
        self._reached(out.reached, t)
        self._state, self.reference = out.state, out.reference
        ref = out.reference
        self._logic.auto_reference(heading=ref.heading, depth=self._depth(ref), speed=ref.speed)

    def _reached(self, reached: tuple[mx.Reached, ...], t: float) -> None:
        """What the items reached in a step say (nothing, unless a subclass speaks)."""


class GuidedGoto(_Flown):
    """The goto of one vehicle in GUIDED (or in AUTO handed to an external controller)."""

    def __init__(self, logic: ModeLogic, *, dt: float, emit: Callable[[Event], None]) -> None:
        super().__init__(logic, dt=dt, emit=emit)
        self.target: GotoTarget | None = None

    @property
    def is_active(self) -> bool:
        """Whether a goto is being flown."""
        return self.target is not None

    @property
    def is_loitering(self) -> bool:
        """Whether the vehicle is past the point and on (or joining) its circle."""
        return self._state is not None and self._state.current >= 2

    def start(self, target: GotoTarget, s: np.ndarray, t: float, *, speed_m_s: float) -> None:
        """Fly to ``target`` from state ``s`` at time ``t`` (s), at ``speed_m_s`` (m/s)."""
        here = Point(north=0.0, east=0.0)  # item 0 is never flown; its position is unused
        items = (
            mx.Home(position=here),
            mx.Waypoint(position=target.position, depth=target.depth),
            mx.Loiter(center=target.position, depth=target.depth, radius_m=target.radius_m,
                      is_clockwise=target.is_clockwise),
        )  # fmt: skip
        self.target = target
        self._fly(items, self._logic.mode, s, t, speed_m_s=speed_m_s)

    def _holds(self) -> bool:
        return super()._holds() and self._logic.in_guided

    def stop(self) -> None:
        """End the goto (the channels keep their last references)."""
        super().stop()
        self.target = None

    def set_depth(self, depth_m: float) -> None:
        """A depth setpoint during the goto: the new depth for the point and the circle."""
        if self.target is None:
            return
        self.target = replace(self.target, depth=depth_m)
        self._items = tuple(
            replace(item, depth=depth_m) if isinstance(item, mx.Waypoint | mx.Loiter) else item
            for item in self._items
        )

    def _reached(self, reached: tuple[mx.Reached, ...], t: float) -> None:
        if any(r.seq == 2 for r in reached):
            self._emit(Notice(t=t, text="Guided: reached target, loitering"))


class CircleHold(_Flown):
    """CIRCLE and POSHOLD of one vehicle: an endless circle at the mode's depth target."""

    @property
    def is_active(self) -> bool:
        """Whether a hold is being flown."""
        return self._mode is not None

    @property
    def mode(self) -> Mode | None:
        """The mode it holds in (None: none)."""
        return self._mode

    def start(self, mode: Mode, center: Point, s: np.ndarray, t: float, *, radius_m: float,
              is_clockwise: bool, speed_m_s: float) -> None:  # fmt: skip
        """Circle ``center`` (NED, m) at ``radius_m`` from state ``s`` while in ``mode``."""
        items = (
            mx.Home(position=Point(north=0.0, east=0.0)),
            mx.Loiter(center=center, depth=self._logic.depth_target, radius_m=radius_m,
                      is_clockwise=is_clockwise),
        )  # fmt: skip
        self._fly(items, mode, s, t, speed_m_s=speed_m_s)

    def _depth(self, ref: mx.MissionReference) -> float:
        return self._logic.depth_target  # the mode's: the vertical stick moves it
