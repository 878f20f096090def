"""AUTO mode: the pure mission executor flown against the stored mission.

``AutoRunner.update(k, s, t)`` runs once per physics step, after the inputs and before the
setpoint is built. It owns the executor state (``autopilot.mission_executor``) and turns its
references into the mode logic's depth / heading / speed channels
(``ModeLogic.auto_reference``). ``MissionState`` is the mission as the vehicle flies it: typed
SI items (item 0 = home), the current item and whether the mission runs or is complete.
Behaviour (ArduSub conventions where they exist):

* AUTO is accepted when the stored mission has at least one navigation item (waypoint, loiter,
  NAV_LAND); otherwise "Mode AUTO refused: no mission loaded" (or "... has no navigation items").
* Entering AUTO starts the executor at the current item (1 after an upload, or the item a GCS
  set). Leaving AUTO stops it and keeps the current item; re-entering resumes there (a new leg
  from where the vehicle is; the mission speed is kept). A completed mission restarts from
  item 1 on the next entry, as ArduPilot's ``AP_Mission::resume`` does.
* The executor runs at 10 Hz (every ``EXECUTOR_PERIOD_S`` of simulated time, phase-locked to
  k = 0) and at once on entry and on a jump, so runs stay deterministic.
* Each reached item: an ``ItemReached`` event (MISSION_ITEM_REACHED: do-items and conditions
  too, as ArduSub reports every command its mission verifies) and, for a waypoint, the
  notice "Reached command #N" (ArduSub says it for waypoints only); a waypoint passed outside
  its acceptance radius is "Missed waypoint #N by X m" (WARNING) instead. Each item begun is
  said as ArduPilot's mission library says it ("Mission: 2 WP"). A
  ``MissionCurrent`` event whenever the current item or the mission's state changes. What the
  executor says of an item begun ("Delaying 30 s") is a notice too; a DO_SET_HOME moves home
  through ``set_home`` (the core's, which says so).
* Setting the current item in AUTO jumps there (a new leg from the vehicle).
* A mission changed under a running AUTO (an upload, a partial write) goes on as ArduSub's
  mission library goes on: the item being flown, and a condition it waits on, as they were
  loaded; then the new mission from the next item (finished if there is none). A finished
  mission stays finished until MISSION_START or a new current item. A mission emptied
  (MISSION_COUNT 0) ends AUTO in SURFACE; entering AUTO without a mission (or one without
  navigation items) is refused.
* Entering AUTO resumes the mission at its current item (a new mission keeps the current
  item where it is still in it), or restarts it from item 1 with MIS_RESTART = 1
  (``Settings.mission_restart``, ArduSub's ``AP_Mission::start_or_resume``).
* NAV_GUIDED_ENABLE hands the vehicle to an external controller (``ModeLogic.nav_guided``):
  the mode stays AUTO, the mode logic holds the heading, depth and speed of the hand-over
  and takes GUIDED's setpoints (a companion computer's) until a limit of DO_GUIDED_LIMITS is
  reached, then the mission goes on from where the vehicle is.
* Mission end: after NAV_LAND (or the last item; an AUV's safe end is the surface) the vehicle
  surfaces, stops its propeller once within 0.5 m of the surface and stays in AUTO holding
  heading, the mission COMPLETE. ArduSub also stays in AUTO (it loiters) at the end.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace

import numpy as np

from autopilot import mission_executor as mx
from autopilot.guidance import Point
from sitl.vehicle.channels import ModeLogic
from sitl.vehicle.events import Event, ItemReached, MissionCurrent, Notice, Severity
from sitl.vehicle.inputs import Outcome
from sitl.vehicle.modes import Mode
from sitl.vehicle.settings import Settings
from sitl.vehicle.ticks import next_tick

#: The executor's period (s): 10 Hz, whatever the physics step.
EXECUTOR_PERIOD_S = 0.1
#: ``quiet_until``'s step that never comes: nothing to do until a command or a mode change.
QUIET = 1 << 62


class MissionState:
    """The stored mission as the vehicle flies it (typed SI items; item 0 is home).

    Attributes:
        items: The mission, index = MAVLink seq.
        version: +1 each time the mission is replaced, edited or cleared.
        current_seq: The current item.
        current_version: +1 each time a GCS sets the current item.
        is_active: The vehicle runs the mission (AUTO).
        is_complete: The mission ran to its end.
    """

    def __init__(self, home: mx.Home) -> None:
        self.items: tuple[mx.MissionItem, ...] = (home,)
        self.version = 0
        self.current_seq = 0
        self.current_version = 0
        self.is_active = False
        self.is_complete = False

    def replace_items(self, items: Sequence[mx.MissionItem]) -> None:
        """The stored mission changed (an upload, a partial write): seq 1..n; empty clears it.

        Home stays item 0. The current item stays where it is, as ArduSub's does (a running
        AUTO flies it on, ``AutoRunner``); stopped, it becomes 1 if it is not in the new
        mission (0 when it is empty).
        """
        self.items = (self.items[0], *items)
        self.version += 1
        if not items:
            self.current_seq = 0
        elif not self.is_active and not 1 <= self.current_seq < len(self.items):
            self.current_seq = 1

    def set_home(self, home: mx.Home) -> None:
        """Home moved: item 0 follows (the mission itself is unchanged)."""
        self.items = (home, *self.items[1:])

    def request_current(self, seq: int) -> Outcome:
        """A GCS sets the current item (0 means 1: home is not flown)."""
        count = len(self.items)
        if count <= 1 or not 0 <= seq < count:
            return Outcome(False, f"Mission seq {seq} out of range (count {count})")
        self.current_seq = max(1, seq)
        self.current_version += 1
        return Outcome(True, f"Mission current item {self.current_seq}")


class AutoRunner:
    """The executor of one vehicle, driven by its mode and its mission."""

    def __init__(
        self, mission: MissionState, logic: ModeLogic, *, dt: float, emit: Callable[[Event], None],
        set_home: Callable[[Point], None] | None = None,
    ) -> None:  # fmt: skip
        self._mission, self._logic, self._emit = mission, logic, emit
        self._set_home = set_home
        self._divisor = max(1, round(EXECUTOR_PERIOD_S / dt))
        self.state: mx.ExecutorState | None = None
        self.reference: mx.MissionReference | None = None
        self.is_active = False
        #: Mission cruise speed through the water (m/s) from the settings (WP_SPD).
        self.cruise_speed_m_s = mx.ExecutorParams().cruise_speed_m_s
        #: MIS_RESTART: entering AUTO restarts the mission from item 1 (else it resumes).
        self.restart_on_entry = False
        #: The stored mission as the executor last saw it, and the items it flies as they
        #: were loaded after the mission changed under it (seq -> item; ``_replanned``).
        self._stored = mission.items
        self._kept: dict[int, mx.MissionItem] = {}
        self._mode_changes = logic.changes  # the mode changes seen (``ModeLogic.changes``)
        self._params = mx.ExecutorParams()
        self._pending_speed: float | None = None
        self._version = mission.version
        self._current_version = mission.current_version

    def configure(self, settings: Settings) -> None:
        """Take the settings AUTO reads (WP_SPD, MIS_RESTART) from the next entry on."""
        self.cruise_speed_m_s = settings.cruise_speed_m_s
        self.restart_on_entry = settings.mission_restart

    def refusal(self) -> str | None:
        """Why AUTO cannot start now, or None."""
        items = self._mission.items
        if len(items) <= 1:
            return "no mission loaded"
        if not any(isinstance(item, mx.NAV_ITEMS) for item in items[1:]):
            return "mission has no navigation items"
        return None

    def quiet_until(self, k: int) -> int:
        """The first step from ``k`` at which ``update`` may do something (``k``: now)."""
        mission = self._mission
        if self._logic.mode is not Mode.AUTO:
            return k if self.is_active else QUIET
        if (not self.is_active or mission.version != self._version
                or mission.current_version != self._current_version
                or self._logic.changes != self._mode_changes):  # fmt: skip
            return k
        return next_tick(k, self._divisor)

    def update(self, k: int, s: np.ndarray, t: float) -> None:
        """Once per physics step ``k`` (state ``s``, time ``t`` s): follow the mode, run if due."""
        if self._logic.mode is not Mode.AUTO:
            if self.is_active:
                self._stop()
            return
        mission = self._mission
        due = k % self._divisor == 0
        if self.is_active and self._logic.changes != self._mode_changes:
            self._stop()  # AUTO left and entered again since the last step
        if not self.is_active:
            if (why := self.refusal()) is not None:
                self._abort(why, s, t)
                return
            self._begin(s, t)
            due = True
        elif mission.version != self._version:
            if len(mission.items) <= 1:  # emptied (MISSION_COUNT 0): nothing to fly on to
                self._abort("no mission loaded", s, t)
                return
            self._replanned()
        elif mission.current_version != self._current_version:
            self._jump(s)
            due = True
        if due:
            self._tick(s, t)

    def set_speed(self, speed_m_s: float, s: np.ndarray, t: float) -> None:
        """DO_CHANGE_SPEED in AUTO: the mission speed from now on (m/s)."""
        if self.is_active and self.state is not None:
            self.state = replace(self.state, speed_m_s=speed_m_s)
            self._tick(s, t)
        else:  # AUTO was just entered: the executor starts at the next step boundary
            self._pending_speed = speed_m_s

    # ----------------------------------------------------------------- transitions
    def _begin(self, s: np.ndarray, t: float) -> None:
        """Enter AUTO: start or resume the executor."""
        mission, old = self._mission, self.state
        is_same = old is not None and mission.version == self._version
        speed = min(self.cruise_speed_m_s, self._logic.limits.speed_max)
        self._params = mx.ExecutorParams(cruise_speed_m_s=speed)
        seq = mission.current_seq
        is_done = old is not None and old.is_complete
        if (
            self.restart_on_entry
            or seq >= len(mission.items)
            or (is_done and mission.current_version == self._current_version)
        ):
            seq = 1  # MIS_RESTART, an item no longer there, or a finished mission starts
            # again (AP_Mission::start_or_resume, resume)
        nav = mx.nav_from_state(s)
        state = mx.start(mission.items, nav=nav, params=self._params, seq=seq)
        if is_same and old is not None and not old.is_complete:
            state = replace(state, speed_m_s=old.speed_m_s, guided_limits=old.guided_limits)
        if self._pending_speed is not None:
            state, self._pending_speed = replace(state, speed_m_s=self._pending_speed), None
        self._version, self._current_version = mission.version, mission.current_version
        self._stored, self._kept = mission.items, {}  # resumed from the stored mission
        self._mode_changes = self._logic.changes
        self.state, self.is_active = state, True
        mission.is_active, mission.is_complete = True, state.is_complete
        self._set_current(state.current, t)

    def _jump(self, s: np.ndarray) -> None:
        """A GCS set the current item while AUTO runs."""
        mission, state = self._mission, self.state
        assert state is not None
        nav = mx.nav_from_state(s)
        self.state = mx.set_current(state, mission.current_seq, items=mission.items, nav=nav)
        self._current_version = mission.current_version
        self._stored, self._kept = mission.items, {}  # the item set is loaded afresh
        mission.is_complete = self.state.is_complete

    def _replanned(self) -> None:
        """The stored mission changed under the running executor (an upload, a partial write).

        As ArduSub's ``AP_Mission`` (``replace_cmd``: "replacing the current active command
        will have no effect until the command is restarted"): the navigation item being
        flown and a condition it waits on go on as they were loaded (``_kept``), the items
        after them are the new mission's. A finished mission stays finished.
        """
        mission, state, old = self._mission, self.state, self._stored
        self._version, self._stored = mission.version, mission.items
        if state is None or state.is_complete:
            self._kept = {}
            return
        self._kept = {seq: self._kept.get(seq) or old[seq]
                      for seq in (state.current, state.gate)
                      if seq is not None and (seq in self._kept or seq < len(old))}  # fmt: skip

    def _item(self, seq: int) -> mx.MissionItem:
        """Item ``seq`` as the executor flies it (``_kept``, else the stored mission's)."""
        return self._kept[seq] if seq in self._kept else self._mission.items[seq]

    def _stop(self) -> None:
        self.is_active, self._pending_speed = False, None
        self.reference = None
        self._mission.is_active = False
        self._logic.nav_guided = False

    def _abort(self, why: str, s: np.ndarray, t: float) -> None:
        self._stop()
        self.state = None
        self._version = self._mission.version
        self._logic.set_mode(Mode.SURFACE, s)
        self._emit(Notice(t=t, text=f"AUTO ended: {why}; SURFACE", severity=Severity.WARNING))

    # ----------------------------------------------------------------- the executor step
    def _tick(self, s: np.ndarray, t: float) -> None:
        mission, state = self._mission, self.state
        assert state is not None
        out = mx.step(state, items=mission.items, nav=mx.nav_from_state(s), t_s=t,
                      params=self._params, kept=self._kept)  # fmt: skip
        home = out.home  # moved when its DO_SET_HOME is done, in the order of the step
        for r in out.said:  # in the order they happened
            if isinstance(r, str):
                self._emit(Notice(t=t, text=r))
                continue
            self._emit(ItemReached(t=t, seq=r.seq, miss_m=r.miss_m))
            item = self._item(r.seq)
            if isinstance(item, mx.SetHome) and home is not None:
                self._move_home(home)
                home = None
            if not isinstance(item, mx.Waypoint):
                continue  # no text: ArduSub's verify_nav_wp / verify_spline_wp alone say one
            if r.is_missed:
                text, sev = f"Missed waypoint #{r.seq} by {r.miss_m:.1f} m", Severity.WARNING
            else:
                text, sev = f"Reached command #{r.seq}", Severity.INFO
            self._emit(Notice(t=t, text=text, severity=sev))
        if home is not None:
            self._move_home(home)
        self.state, self.reference = out.state, out.reference
        if self._kept:  # a kept item is flown until the executor leaves it
            on = (out.state.current, out.state.gate)
            self._kept = {seq: item for seq, item in self._kept.items() if seq in on}
        ref, logic = out.reference, self._logic
        if not (ref.is_external and logic.nav_guided):  # an external controller steers
            logic.auto_reference(heading=ref.heading, depth=ref.depth, speed=ref.speed)
        logic.nav_guided = ref.is_external
        if out.state.is_complete and not mission.is_complete:
            mission.is_complete = True
            self._emit(Notice(t=t, text="Mission complete: holding at the surface"))
            self._emit(MissionCurrent(t=t, seq=mission.current_seq))
        self._set_current(out.state.current, t)

    def _move_home(self, where: Point) -> None:
        if self._set_home is not None:
            self._set_home(where)

    def _set_current(self, seq: int, t: float) -> None:
        mission = self._mission
        if seq != mission.current_seq and 0 <= seq < len(mission.items):
            mission.current_seq = seq
            self._emit(MissionCurrent(t=t, seq=seq))
