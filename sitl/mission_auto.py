"""AUTO mode in the SITL: the pure mission executor flown against the stored mission.

``AutoRunner.update(k)`` runs once per physics step, after the inputs and before the setpoint
is built. It owns the executor state (``autopilot.mission_executor``) and turns its references
into the vehicle's depth / heading / speed channels (``Vehicle.auto_reference``). Behaviour
(ArduSub conventions where they exist):

* AUTO is accepted when the stored mission has at least one navigation item (waypoint, loiter,
  NAV_LAND); otherwise "Mode AUTO refused: no mission loaded" (or "... has no navigation items").
* Entering AUTO starts the executor at the protocol's current item (1 after an upload, or the
  item a GCS set). Leaving AUTO stops it and keeps the current item; re-entering resumes there
  (a new leg from where the vehicle is; the mission speed is kept). A completed mission restarts
  from item 1 on the next entry, as ArduPilot's ``AP_Mission::resume`` does.
* The executor runs at 10 Hz (every 10th step, phase-locked to k = 0) and at once on entry, on
  a jump and on a new mission, so runs stay deterministic.
* Each reached item: MISSION_ITEM_REACHED (all links, in order) and STATUSTEXT "Reached command
  #N"; a waypoint passed outside its acceptance radius is "Missed waypoint #N by X m" (WARNING)
  instead. MISSION_CURRENT goes out at once whenever the current item changes.
* MISSION_SET_CURRENT / DO_SET_MISSION_CURRENT in AUTO jump there (a new leg from the vehicle).
  A mission uploaded during AUTO restarts at item 1; a cleared mission (or one without
  navigation items) ends AUTO in SURFACE.
* Mission end: after NAV_LAND (or the last item; an AUV's safe end is the surface) the vehicle
  surfaces, stops its propeller once within 0.5 m of the surface and stays in AUTO holding
  heading, MISSION_CURRENT state COMPLETE. ArduSub also stays in AUTO (it loiters) at the end.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

from autopilot import mission_executor as mx
from sitl.telemetry import AutoTarget, Home, lat_lon_e7
from sitl.vehicle import Mode

if TYPE_CHECKING:
    from sitl.sim import Sim

#: Physics steps per executor step (10 Hz at the 100 Hz physics).
EXECUTOR_DIVISOR = 10
SEV_WARNING, SEV_INFO = 4, 6


class AutoRunner:
    """The executor of one vehicle, driven by its mode and its mission protocol."""

    def __init__(self, sim: Sim) -> None:
        self._sim = sim
        self._proto = sim.missions
        self.state: mx.ExecutorState | None = None
        self.reference: mx.MissionReference | None = None
        self.is_active = False
        self._params = mx.ExecutorParams()
        self._pending_speed: float | None = None
        self._version = self._proto.version
        self._current_version = self._proto.current_version
        sim.vehicle.auto_check = self.refusal

    def refusal(self) -> str | None:
        """Why AUTO cannot start now, or None."""
        items = self._proto.items
        if len(items) <= 1:
            return "no mission loaded"
        if not any(isinstance(item, mx.NAV_ITEMS) for item in items[1:]):
            return "mission has no navigation items"
        return None

    def update(self, k: int) -> None:
        """Once per physics step ``k``: follow mode changes, run the executor when due."""
        if self._sim.vehicle.mode is not Mode.AUTO:
            if self.is_active:
                self._stop()
            return
        proto = self._proto
        due = k % EXECUTOR_DIVISOR == 0
        if not self.is_active or proto.version != self._version:
            if (why := self.refusal()) is not None:
                self._abort(why)
                return
            self._begin()
            due = True
        elif proto.current_version != self._current_version:
            self._jump()
            due = True
        if due:
            self._tick()

    def set_speed(self, speed_m_s: float) -> None:
        """DO_CHANGE_SPEED in AUTO: the mission speed from now on (m/s)."""
        if self.is_active and self.state is not None:
            self.state = replace(self.state, speed_m_s=speed_m_s)
            self._tick()
        else:  # AUTO was just entered: the executor starts at the next step boundary
            self._pending_speed = speed_m_s

    def target(self, origin: Home) -> AutoTarget | None:
        """What NAV_CONTROLLER_OUTPUT / POSITION_TARGET_GLOBAL_INT report (None outside AUTO)."""
        ref = self.reference
        if not self.is_active or ref is None:
            return None
        lat = lon = None
        if ref.target is not None:
            lat, lon = lat_lon_e7(origin, ref.target.north, ref.target.east)
        return AutoTarget(
            lat_e7=lat, lon_e7=lon, depth=ref.depth, nav_bearing=ref.heading,
            target_bearing=ref.target_bearing, wp_dist=ref.wp_dist, cross_track=ref.cross_track,
        )  # fmt: skip

    # ----------------------------------------------------------------- transitions
    def _begin(self) -> None:
        """Enter AUTO (or take a new mission): start or resume the executor."""
        sim, proto, old = self._sim, self._proto, self.state
        is_same = old is not None and proto.version == self._version
        speed = min(float(sim.params.get("WP_SPD")), sim.vehicle.limits.speed_max)
        self._params = mx.ExecutorParams(cruise_speed_m_s=speed)
        seq = proto.current_seq
        is_done = is_same and old is not None and old.is_complete
        if is_done and proto.current_version == self._current_version:
            seq = 1  # a finished mission starts again (AP_Mission::resume)
        state = mx.start(proto.items, nav=mx.nav_from_state(sim.s), params=self._params, seq=seq)
        if is_same and old is not None and not old.is_complete:
            state = replace(state, speed_m_s=old.speed_m_s)
        if self._pending_speed is not None:
            state, self._pending_speed = replace(state, speed_m_s=self._pending_speed), None
        self._version, self._current_version = proto.version, proto.current_version
        self.state, self.is_active = state, True
        proto.is_active, proto.is_complete = True, state.is_complete
        self._set_current(state.current)

    def _jump(self) -> None:
        """A GCS set the current item while AUTO runs."""
        proto, state = self._proto, self.state
        assert state is not None
        nav = mx.nav_from_state(self._sim.s)
        self.state = mx.set_current(state, proto.current_seq, items=proto.items, nav=nav)
        self._current_version = proto.current_version
        proto.is_complete = self.state.is_complete

    def _stop(self) -> None:
        self.is_active, self._pending_speed = False, None
        self.reference = None
        self._proto.is_active = False

    def _abort(self, why: str) -> None:
        sim = self._sim
        self._stop()
        self.state = None
        self._version = self._proto.version
        sim.vehicle.set_mode(Mode.SURFACE, sim.s)
        sim.statustext(f"AUTO ended: {why}; SURFACE", SEV_WARNING)

    # ----------------------------------------------------------------- the executor step
    def _tick(self) -> None:
        sim, proto, state = self._sim, self._proto, self.state
        assert state is not None
        out = mx.step(
            state, items=proto.items, nav=mx.nav_from_state(sim.s), t_s=sim.t, params=self._params
        )
        for r in out.reached:
            sim.links.broadcast(proto.item_reached_message(r.seq))
            if r.is_missed:
                sim.statustext(f"Missed waypoint #{r.seq} by {r.miss_m:.1f} m", SEV_WARNING)
            else:
                sim.statustext(f"Reached command #{r.seq}", SEV_INFO)
        self.state, self.reference = out.state, out.reference
        ref = out.reference
        sim.vehicle.auto_reference(heading=ref.heading, depth=ref.depth, speed=ref.speed)
        if out.state.is_complete and not proto.is_complete:
            proto.is_complete = True
            sim.statustext("Mission complete: holding at the surface", SEV_INFO)
            sim.links.broadcast(proto.mission_current_message())
        self._set_current(out.state.current)

    def _set_current(self, seq: int) -> None:
        proto = self._proto
        if seq != proto.current_seq and proto.set_current(seq):
            self._sim.links.broadcast(proto.mission_current_message())
