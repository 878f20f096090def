"""AUTO-mode mission executor: walks typed SI mission items and produces guidance references.

Pure code: ``step(state, *, items, nav, t_s, params)`` returns the next state, the references for
the depth/heading/speed loops and the items reached during the step. It never imports ``sitl``;
``sitl.mavlink.mission_items`` converts MAVLink items into the dataclasses of
``autopilot.mission_items`` (item 0 is always ``Home``).

The item types and their semantics (Waypoint, Loiter, ChangeSpeed, ChangeHeading, Surface,
ReturnHome, Delay, Condition, Jump, SetHome, GuidedEnable, GuidedLimits) are documented in
``autopilot.mission_items`` and re-exported here.

Waypoint legs are flown with integral LOS (``autopilot.guidance``), so a steady cross-current
is compensated by a crab angle instead of a standing cross-track error. The integral state
lives in ``ExecutorState``, is integrated with the time between executor steps (capped at
``MAX_ILOS_DT_S``, so a pause does not wind it up) and is carried to the next leg as the
current it stands for. ``ExecutorParams(ilos_kappa=0.0)`` gives plain LOS.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np
import numpy.typing as npt

from autopilot.angles import ssa
from autopilot.guidance import (
    Arrival,
    LosResult,
    Point,
    bearing,
    carry_integral,
    circle_heading,
    distance,
    ilos_integral,
    los_heading,
    waypoint_arrival,
)
from autopilot.mission_items import (
    NAV_ITEMS,
    ChangeHeading,
    ChangeSpeed,
    Condition,
    Delay,
    GuidedEnable,
    GuidedLimits,
    Home,
    Jump,
    Loiter,
    MissionItem,
    ReturnHome,
    SetHome,
    Surface,
    Waypoint,
)
from autopilot.state import I_PSI, I_X, I_Y, I_Z

__all__ = [
    "NAV_ITEMS",
    "ChangeHeading",
    "ChangeSpeed",
    "Condition",
    "Delay",
    "ExecutorParams",
    "ExecutorState",
    "ExecutorStep",
    "GuidedEnable",
    "GuidedLimits",
    "Home",
    "Jump",
    "Loiter",
    "MissionItem",
    "MissionReference",
    "NavInput",
    "Reached",
    "ReturnHome",
    "SetHome",
    "Surface",
    "Waypoint",
    "nav_from_state",
    "set_current",
    "start",
    "step",
]

#: Longest time step the integral-LOS state integrates over (s); the executor runs at 10 Hz.
MAX_ILOS_DT_S = 1.0


@dataclass(frozen=True, slots=True, kw_only=True)
class ExecutorParams:
    """Executor tunables (SI). Defaults suit the REMUS 100 at 1500 rpm.

    ``ilos_kappa`` is the integral-LOS gain (0: plain LOS). With Delta = 6 m at 1.5 m/s the
    kinematic cross-track dynamics are s^2 + (U / Delta) s + U kappa / Delta^2: 0.4 would be
    critically damped, but every turn transient then winds the integral up and still-water
    legs settle to 1 m only after 20 s; 0.25 (poles at 1/19 s and 1/5 s) keeps still water
    within 0.7 m 20 s after a turn and a 0.3 m/s cross-current within 0.2 m 30 s after one.
    ``ilos_max_crab_rad`` limits the crab angle the integral may command (anti-windup).
    """

    lookahead_m: float = 6.0
    ilos_kappa: float = 0.25
    ilos_max_crab_rad: float = math.radians(40.0)
    default_acceptance_m: float = 5.0
    default_loiter_radius_m: float = 15.0
    loiter_capture_m: float = 3.0
    cruise_speed_m_s: float = 1.5
    surface_depth_m: float = 0.5
    heading_tolerance_rad: float = math.radians(5.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class NavInput:
    """Vehicle navigation state: NED position (m), depth (m, down) and heading (rad)."""

    north: float
    east: float
    depth: float
    heading: float

    @property
    def position(self) -> Point:
        """Horizontal position (NED, m)."""
        return Point(north=self.north, east=self.east)


def nav_from_state(s: Sequence[float] | npt.NDArray[np.float64]) -> NavInput:
    """Take x, y, z, psi from the 15-entry plant state [u v w p q r x y z phi theta psi ...]."""
    return NavInput(
        north=float(s[I_X]), east=float(s[I_Y]), depth=float(s[I_Z]), heading=float(s[I_PSI])
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class ExecutorState:
    """Where the executor is. ``current`` is the mission seq being executed.

    ``y_int`` is the integral-LOS state (m) for a leg of path angle ``y_int_angle`` (rad, None
    before the first leg); ``t_prev_s`` the time of the previous executor step (s).
    ``jumps`` counts the jumps taken so far (DO_JUMP seq, times); ``gate`` is the condition
    whose items wait while navigation item ``gate_nav`` is flown, since ``gate_start_s``;
    ``delay_center`` the circle of a delay in progress (it began at ``loiter_start_s``);
    ``guided_start`` where a hand-over to an external controller began (at ``loiter_start_s``),
    ``guided_limits`` the limits of the last DO_GUIDED_LIMITS (None: none yet);
    ``announced`` the navigation item whose start was said ("Mission: 2 WP"; 0: none yet).
    """

    current: int
    leg_start: Point
    speed_m_s: float
    hold_depth: float
    hold_heading: float
    loiter_start_s: float | None = None
    loiter_angle: float = 0.0
    loiter_swept: float = 0.0
    heading_target: float | None = None
    is_complete: bool = False
    y_int: float = 0.0
    y_int_angle: float | None = None
    t_prev_s: float | None = None
    jumps: tuple[tuple[int, int], ...] = ()
    gate: int | None = None
    gate_nav: int = 0
    gate_start_s: float = 0.0
    delay_center: Point | None = None
    guided_start: Point | None = None
    guided_limits: GuidedLimits | None = None
    announced: int = 0


@dataclass(frozen=True, slots=True, kw_only=True)
class Reached:
    """An item reached (send MISSION_ITEM_REACHED ``seq``); ``miss_m`` > 0 for a pass-by."""

    seq: int
    miss_m: float = 0.0

    @property
    def is_missed(self) -> bool:
        """True when the waypoint was passed outside its acceptance radius."""
        return self.miss_m > 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionReference:
    """References for the loops plus what NAV_CONTROLLER_OUTPUT / POSITION_TARGET report.

    Attributes: heading (rad), depth (m), speed (m/s); target position (NED, m) or None and its
    depth; wp_dist (m) and target_bearing (rad) to it; cross_track (m, + starboard of the path);
    is_external: an external controller steers (NAV_GUIDED_ENABLE): the loops hold heading,
    depth and speed as given when the hand-over begins, then take its setpoints instead.
    """

    heading: float
    depth: float
    speed: float
    target: Point | None = None
    wp_dist: float = 0.0
    target_bearing: float = 0.0
    cross_track: float = 0.0
    is_external: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class ExecutorStep:
    """Result of ``step``: the next state, the references and what happened (in order).

    ``home``: where a DO_SET_HOME of this step puts home (NED, m), None without one; ``said``:
    the items reached and what the vehicle says of the items (each item begun, "Mission: 3
    WP", as ArduPilot's mission library says it, a delay's length...), in the order they
    happened (how a vehicle reports them); ``reached`` and ``notes`` are each kind alone.
    """

    state: ExecutorState
    reference: MissionReference
    said: tuple[Reached | str, ...] = ()
    home: Point | None = None

    @property
    def reached(self) -> tuple[Reached, ...]:
        """The items reached, in order."""
        return tuple(r for r in self.said if isinstance(r, Reached))

    @property
    def notes(self) -> tuple[str, ...]:
        """What the vehicle says, in order."""
        return tuple(r for r in self.said if isinstance(r, str))


def start(
    items: Sequence[MissionItem], *, nav: NavInput, params: ExecutorParams, seq: int = 1
) -> ExecutorState:
    """Enter AUTO: begin at ``seq`` (0 means 1, home is not flown) from the vehicle's position."""
    first = max(1, seq)
    return ExecutorState(
        current=first,
        leg_start=nav.position,
        speed_m_s=params.cruise_speed_m_s,
        hold_depth=nav.depth,
        hold_heading=nav.heading,
        is_complete=first >= len(items),
    )


def set_current(
    state: ExecutorState, seq: int, *, items: Sequence[MissionItem], nav: NavInput
) -> ExecutorState:
    """MISSION_SET_CURRENT: jump to ``seq`` (0 means 1); the new leg starts at the vehicle."""
    first = max(1, seq)
    return replace(
        state,
        current=first,
        leg_start=nav.position,
        loiter_start_s=None,
        heading_target=None,
        hold_depth=nav.depth,
        hold_heading=nav.heading,
        is_complete=first >= len(items),
        gate=None,
        delay_center=None,
        guided_start=None,
        announced=0,
    )


def step(
    state: ExecutorState,
    *,
    items: Sequence[MissionItem],
    nav: NavInput,
    t_s: float,
    params: ExecutorParams,
    kept: Mapping[int, MissionItem] | None = None,
) -> ExecutorStep:
    """Advance the mission by one control step.

    Args:
        state: Executor state from ``start`` or the previous step.
        items: The mission (item 0 = ``Home``), indexed by MAVLink seq.
        nav: Current navigation state.
        t_s: Simulation time (s).
        params: Executor tunables.
        kept: Items flown as they were loaded when the stored mission changed under them
            (seq -> item: the navigation item being flown, a condition it waits on), as
            ArduSub's mission library goes on with the commands it has loaded; a seq past
            ``items`` exists only while it is flown.

    Returns:
        The next state, the references and the items reached in this step (in order).
    """
    said: list[Reached | str] = []
    home: Point | None = None
    taken: set[int] = set()  # the jumps taken in this step
    kept = kept or {}

    def item_at(seq: int) -> MissionItem:
        return kept[seq] if seq in kept else items[seq]

    def result(state: ExecutorState, reference: MissionReference) -> ExecutorStep:
        return ExecutorStep(state=replace(state, t_prev_s=t_s), reference=reference,
                            said=tuple(said), home=home)  # fmt: skip

    # Each pass completes at most one item, takes a jump (each once a step) or opens a gate
    # (its items and navigation item then run again): bounded. A walk that has not settled
    # then (gates opening again behind jumps) holds and goes on at the next step.
    jumps = sum(isinstance(item, Jump) for item in items)
    conditions = sum(isinstance(item, Condition) for item in items)
    passes = (len(items) + len(kept) + 1) * (1 + jumps) * (1 + conditions + len(kept))
    for _ in range(passes):
        past = state.current >= len(items) and state.current not in kept
        later = [seq for seq in kept if seq > state.current]
        if past and later and not state.is_complete:  # a gate opened past the new mission's
            state = replace(state, current=min(later))  # end: on with the kept item
            continue
        if state.is_complete or past:
            state = replace(state, is_complete=True)
            return result(state, _finished(state, nav, params))
        item = item_at(state.current)
        if isinstance(item, Jump):
            if state.current in taken:  # round a loop with nothing flown: on at the next step
                return result(state, _holding(state))
            taken.add(state.current)
            seq, runs = state.current, dict(state.jumps).get(state.current, 0)
            state = _jump(state, item)
            runs_now = dict(state.jumps).get(seq, 0)
            if runs_now > runs and item.repeat >= 0:  # taken: ArduPilot counts it aloud
                said.append(f"Mission: {seq} Jump {runs_now}/{item.repeat}")
            continue
        if state.announced != state.current:  # the item begins: said once
            said.append(f"Mission: {state.current} {command_type(item)}")
            if isinstance(item, LASTING_ITEMS):  # the others are done at once
                state = replace(state, announced=state.current)
        out = _item_step(state, item, items=items, nav=nav, t_s=t_s, params=params)
        said.extend(out.said)
        home = out.home if out.home is not None else home
        nxt = out.state
        if nxt.gate is not None and nxt.current != nxt.gate_nav:  # its navigation item is over
            nxt = replace(nxt, gate=None)
        if nxt.current == state.current and not nxt.is_complete:
            if nxt.gate is not None and _gate_opens(nxt, item_at(nxt.gate), out.reference, t_s):
                said.append(Reached(seq=nxt.gate))  # the condition is met (verified)
                state = replace(nxt, current=nxt.gate + 1, gate=None)  # the waiting items now
                continue
            return result(nxt, out.reference)
        state = nxt
    return result(state, _holding(state))


def _item_step(
    state: ExecutorState, item: MissionItem, *, items: Sequence[MissionItem], nav: NavInput,
    t_s: float, params: ExecutorParams,
) -> ExecutorStep:  # fmt: skip
    if isinstance(item, Waypoint):
        return _waypoint(state, item, nav=nav, t_s=t_s, params=params)
    if isinstance(item, ReturnHome):
        home = items[0]
        at = home.position if isinstance(home, Home) else nav.position
        here = Waypoint(position=at, depth=state.hold_depth)
        return _waypoint(state, here, nav=nav, t_s=t_s, params=params)
    if isinstance(item, Loiter):
        return _loiter(state, item, nav=nav, t_s=t_s, params=params)
    if isinstance(item, Delay):
        return _delay(state, item, nav=nav, t_s=t_s, params=params)
    if isinstance(item, Condition):
        return _condition(state, items=items, nav=nav, t_s=t_s, params=params)
    if isinstance(item, GuidedEnable):
        return _guided(state, item, nav=nav, t_s=t_s)
    new_home = None
    if isinstance(item, ChangeSpeed):
        speed = state.speed_m_s if item.speed_m_s is None else item.speed_m_s
        speed = params.cruise_speed_m_s if item.is_reset else speed
        state = replace(state, speed_m_s=speed)
    elif isinstance(item, ChangeHeading):
        return _heading(state, item, nav=nav, params=params)
    elif isinstance(item, Surface):
        ref = MissionReference(heading=state.hold_heading, depth=0.0, speed=state.speed_m_s)
        if nav.depth <= params.surface_depth_m:
            done = replace(state, is_complete=True)
            return ExecutorStep(state=done, reference=ref, said=(Reached(seq=state.current),))
        return ExecutorStep(state=state, reference=ref)
    elif isinstance(item, SetHome):
        new_home = item.location if item.location is not None else nav.position
    elif isinstance(item, GuidedLimits):
        state = replace(state, guided_limits=item)
    # Home and immediate do-items complete at once (a do-item is reached, as ArduSub reports
    # every command its mission verifies); ``step`` then runs the next item.
    verified: tuple[Reached, ...] = () if isinstance(item, Home) else (Reached(seq=state.current),)
    nxt = replace(state, current=state.current + 1, hold_heading=nav.heading)
    return ExecutorStep(state=nxt, reference=_finished(nxt, nav, params), said=verified,
                        home=new_home)  # fmt: skip


#: The items that stay current over executor steps (said once when they begin; a do-item is
#: done in the step it begins, so one a gate releases is said then).
LASTING_ITEMS = (*NAV_ITEMS, ChangeHeading)


def command_type(item: MissionItem) -> str:
    """An item's name as ArduPilot's mission library says it (``Mission_Command::type``)."""
    if isinstance(item, Waypoint):
        return "SplineWP" if item.is_spline else "WP"
    if isinstance(item, Loiter):
        return ("LoitTurns" if item.turns is not None
                else "LoitTime" if item.duration_s is not None else "LoitUnlim")  # fmt: skip
    if isinstance(item, Condition):
        return "CondDelay" if item.seconds is not None else "CondDist"
    return _TYPE_NAMES[type(item)]


_TYPE_NAMES: dict[type, str] = {
    ReturnHome: "RTL", Surface: "Land", Delay: "Delay", GuidedEnable: "GuidedEnable",
    ChangeSpeed: "ChangeSpeed", SetHome: "SetHome", GuidedLimits: "GuidedLimits",
    ChangeHeading: "CondYaw", Jump: "Jump", Home: "WP",
}  # fmt: skip


def _holding(state: ExecutorState) -> MissionReference:
    """Hold the depth, heading and speed (nothing to fly in this step)."""
    return MissionReference(heading=state.hold_heading, depth=state.hold_depth,
                            speed=state.speed_m_s)  # fmt: skip


def _jump(state: ExecutorState, item: Jump) -> ExecutorState:
    """DO_JUMP at ``state.current``: to its target while it has repeats left, else past it."""
    seq = state.current
    counts = dict(state.jumps)
    done = counts.get(seq, 0)
    if 0 <= item.repeat <= done:
        return replace(state, current=seq + 1)
    counts[seq] = done + 1
    return replace(state, current=item.target, jumps=tuple(sorted(counts.items())),
                   gate=None, loiter_start_s=None, delay_center=None, guided_start=None,
                   heading_target=None, announced=0)  # fmt: skip


def _next_nav(items: Sequence[MissionItem], start: int) -> int:
    """The first navigation item from ``start`` (``len(items)``: none)."""
    return next((i for i in range(start, len(items)) if isinstance(items[i], NAV_ITEMS)),
                len(items))  # fmt: skip


def _condition(
    state: ExecutorState, *, items: Sequence[MissionItem], nav: NavInput, t_s: float,
    params: ExecutorParams,
) -> ExecutorStep:  # fmt: skip
    """A condition: on to the next navigation item, the items before it waiting for it."""
    seq = state.current
    at = _next_nav(items, seq + 1)
    if at == seq + 1:  # nothing waits for it
        nxt = replace(state, current=at)
    else:
        nxt = replace(state, current=at, gate=seq, gate_nav=at, gate_start_s=t_s)
    return ExecutorStep(state=nxt, reference=_finished(nxt, nav, params))


def _gate_opens(state: ExecutorState, cond: MissionItem, ref: MissionReference, t_s: float) -> bool:
    """Whether ``cond``, the condition of ``state.gate``, is met now (ArduSub's comparisons)."""
    if not isinstance(cond, Condition):
        return True
    if cond.seconds is not None:
        return t_s - state.gate_start_s > cond.seconds
    return cond.distance_m is not None and ref.wp_dist < cond.distance_m


def _delay(
    state: ExecutorState, item: Delay, *, nav: NavInput, t_s: float, params: ExecutorParams
) -> ExecutorStep:
    """NAV_DELAY: circle from where it began (centre to starboard) until the time is up."""
    radius = params.default_loiter_radius_m
    notes: tuple[str, ...] = ()
    center, begun = state.delay_center, state.loiter_start_s
    if center is None or begun is None:
        psi = nav.heading
        center = Point(north=nav.north - radius * math.sin(psi),
                       east=nav.east + radius * math.cos(psi))  # fmt: skip
        begun = t_s
        state = replace(state, delay_center=center, loiter_start_s=begun)
        notes = (f"Delaying {item.seconds:g} s",)
    circ = circle_heading(center, nav.position, radius_m=radius, clockwise=True,
                          lookahead_m=params.lookahead_m)  # fmt: skip
    ref = MissionReference(
        heading=circ.heading, depth=state.hold_depth, speed=state.speed_m_s, target=center,
        wp_dist=distance(nav.position, center), target_bearing=bearing(nav.position, center),
        cross_track=circ.radial_error,
    )  # fmt: skip
    if t_s - begun <= item.seconds:
        return ExecutorStep(state=state, reference=ref, said=notes)
    nxt = replace(state, current=state.current + 1, leg_start=nav.position, loiter_start_s=None,
                  delay_center=None, hold_heading=nav.heading)  # fmt: skip
    return ExecutorStep(state=nxt, reference=ref, said=(*notes, Reached(seq=state.current)))


def _guided(state: ExecutorState, item: GuidedEnable, *, nav: NavInput, t_s: float) -> ExecutorStep:
    """NAV_GUIDED_ENABLE: an external controller steers until a limit is reached.

    At the hand-over the loops hold the heading, depth and speed of that moment
    (``MissionReference.is_external``); the limits are the last DO_GUIDED_LIMITS' flown
    before it (one after it runs once it is done, as every do-item after a navigation item in
    ArduPilot's mission library). Reached at once without ``enable``.
    """
    seq = state.current
    notes: tuple[str, ...] = ()
    if not item.enable:
        nxt = replace(state, current=seq + 1, leg_start=nav.position, hold_heading=nav.heading)
        return ExecutorStep(state=nxt, reference=_holding(nxt), said=(Reached(seq=seq),))
    begun, start = state.loiter_start_s, state.guided_start
    if begun is None or start is None:
        begun, start = t_s, nav.position
        state = replace(state, loiter_start_s=begun, guided_start=start,
                        hold_heading=nav.heading, hold_depth=nav.depth)  # fmt: skip
        notes = (f"Guided enabled: {guided_limits_text(state.guided_limits)}",)
    ref = MissionReference(heading=state.hold_heading, depth=state.hold_depth,
                           speed=state.speed_m_s, is_external=True)  # fmt: skip
    why = guided_limit_reached(state.guided_limits, elapsed_s=t_s - begun, nav=nav, start=start)
    if why is None:
        return ExecutorStep(state=state, reference=ref, said=notes)
    nxt = replace(state, current=seq + 1, leg_start=nav.position, loiter_start_s=None,
                  guided_start=None, hold_heading=nav.heading, hold_depth=nav.depth)  # fmt: skip
    said: tuple[Reached | str, ...] = (*notes, f"Guided limit reached: {why}", Reached(seq=seq))
    return ExecutorStep(state=nxt, reference=_holding(nxt), said=said)


def guided_limit_reached(
    limits: GuidedLimits | None, *, elapsed_s: float, nav: NavInput, start: Point
) -> str | None:
    """Which limit of a hand-over is reached (ArduSub's ``guided_limit_check``), or None.

    In ArduSub's order: the time (``>=``), the depth beyond the deepest, above the
    shallowest, the horizontal distance from ``start`` (strictly beyond).
    """
    if limits is None:
        return None
    if limits.timeout_s is not None and elapsed_s >= limits.timeout_s:
        return f"{limits.timeout_s:g} s"
    if limits.max_depth_m is not None and nav.depth > limits.max_depth_m:
        return f"deeper than {limits.max_depth_m:g} m"
    if limits.min_depth_m is not None and nav.depth < limits.min_depth_m:
        return f"shallower than {limits.min_depth_m:g} m"
    if limits.horizontal_m is not None and distance(nav.position, start) > limits.horizontal_m:
        return f"{limits.horizontal_m:g} m from the start"
    return None


def guided_limits_text(limits: GuidedLimits | None) -> str:
    """The limits of a hand-over in a few words, short enough for one STATUSTEXT.

    "120 s, 2..30 m deep, 200 m"; "no limits" when there are none.
    """
    if limits is None:
        return "no limits"
    parts = []
    if limits.timeout_s is not None:
        parts.append(f"{limits.timeout_s:g} s")
    lo, hi = limits.min_depth_m, limits.max_depth_m
    if lo is not None and hi is not None:
        parts.append(f"{lo:g}..{hi:g} m deep")
    elif lo is not None or hi is not None:
        parts.append(f">= {lo:g} m deep" if lo is not None else f"<= {hi:g} m deep")
    if limits.horizontal_m is not None:
        parts.append(f"{limits.horizontal_m:g} m")
    return ", ".join(parts) or "no limits"


def _ilos(
    state: ExecutorState, item: Waypoint, *, nav: NavInput, t_s: float, params: ExecutorParams
) -> tuple[LosResult, ExecutorState]:
    """Integral LOS on the leg to ``item``: the heading and the state with the next integral."""
    delta, kappa = params.lookahead_m, params.ilos_kappa
    y_int = state.y_int
    alpha = bearing(state.leg_start, item.position)
    if state.y_int_angle is not None and alpha != state.y_int_angle:
        y_int = carry_integral(
            y_int, from_angle=state.y_int_angle, to_angle=alpha, lookahead_m=delta, kappa=kappa
        )
    los = los_heading(
        state.leg_start, item.position, nav.position, lookahead_m=delta, kappa=kappa, y_int=y_int
    )
    if los.leg_length == 0.0:  # degenerate leg: no path to integrate against
        return los, state
    prev = state.t_prev_s
    dt = 0.0 if prev is None else min(MAX_ILOS_DT_S, max(0.0, t_s - prev))
    y_next = ilos_integral(
        y_int, cross_track_m=los.cross_track, lookahead_m=delta, kappa=kappa, dt=dt,
        max_crab_rad=params.ilos_max_crab_rad,
    )  # fmt: skip
    return los, replace(state, y_int=y_next, y_int_angle=alpha, t_prev_s=t_s)


def _waypoint(
    state: ExecutorState, item: Waypoint, *, nav: NavInput, t_s: float, params: ExecutorParams
) -> ExecutorStep:
    pos = nav.position
    los, state = _ilos(state, item, nav=nav, t_s=t_s, params=params)
    dist = distance(pos, item.position)
    ref = MissionReference(
        heading=los.heading,
        depth=item.depth,
        speed=state.speed_m_s,
        target=item.position,
        wp_dist=dist,
        target_bearing=bearing(pos, item.position),
        cross_track=los.cross_track,
    )
    acceptance = item.acceptance_m or params.default_acceptance_m
    arrival = waypoint_arrival(los, distance_m=dist, acceptance_m=acceptance)
    if arrival is None:
        return ExecutorStep(state=replace(state, hold_depth=item.depth), reference=ref)
    miss = dist if arrival is Arrival.PASSED else 0.0
    nxt = replace(
        state,
        current=state.current + 1,
        leg_start=item.position,
        hold_depth=item.depth,
        hold_heading=nav.heading,
        loiter_start_s=None,
        heading_target=None,
    )
    return ExecutorStep(state=nxt, reference=ref, said=(Reached(seq=state.current, miss_m=miss),))


def _loiter(
    state: ExecutorState, item: Loiter, *, nav: NavInput, t_s: float, params: ExecutorParams
) -> ExecutorStep:
    radius = item.radius_m or params.default_loiter_radius_m
    circ = circle_heading(
        item.center,
        nav.position,
        radius_m=radius,
        clockwise=item.is_clockwise,
        lookahead_m=params.lookahead_m,
    )
    ref = MissionReference(
        heading=circ.heading,
        depth=item.depth,
        speed=state.speed_m_s,
        target=item.center,
        wp_dist=distance(nav.position, item.center),
        target_bearing=bearing(nav.position, item.center),
        cross_track=circ.radial_error,
    )
    reached: tuple[Reached, ...] = ()
    if state.loiter_start_s is None:
        if abs(circ.radial_error) > params.loiter_capture_m:
            return ExecutorStep(state=replace(state, hold_depth=item.depth), reference=ref)
        state = replace(
            state,
            loiter_start_s=t_s,
            loiter_angle=circ.angle,
            loiter_swept=0.0,
            hold_depth=item.depth,
        )
        reached = (Reached(seq=state.current),)
    state = _loiter_progress(state, item, nav=nav, t_s=t_s, angle=circ.angle)
    return ExecutorStep(state=state, reference=ref, said=reached)


def _loiter_progress(
    state: ExecutorState, item: Loiter, *, nav: NavInput, t_s: float, angle: float
) -> ExecutorState:
    """Add the angle swept on the circle; move on after ``turns`` turns or ``duration_s``."""
    sign = 1.0 if item.is_clockwise else -1.0
    swept = state.loiter_swept + sign * ssa(angle - state.loiter_angle)
    state = replace(state, loiter_angle=angle, loiter_swept=swept)
    start_s = state.loiter_start_s if state.loiter_start_s is not None else t_s
    if item.turns is not None:
        is_done = swept >= 2.0 * math.pi * item.turns
    elif item.duration_s is not None:
        is_done = t_s - start_s >= item.duration_s
    else:  # NAV_LOITER_UNLIM
        is_done = False
    if not is_done:
        return state
    return replace(
        state,
        current=state.current + 1,
        leg_start=nav.position,
        loiter_start_s=None,
        hold_heading=nav.heading,
    )


def _heading(
    state: ExecutorState, item: ChangeHeading, *, nav: NavInput, params: ExecutorParams
) -> ExecutorStep:
    target = state.heading_target
    if target is None:
        offset = item.heading * (-1.0 if item.direction < 0 else 1.0)
        target = ssa(nav.heading + offset) if item.is_relative else ssa(item.heading)
        state = replace(state, heading_target=target)
    ref = MissionReference(heading=target, depth=state.hold_depth, speed=state.speed_m_s)
    if abs(ssa(nav.heading - target)) > params.heading_tolerance_rad:
        return ExecutorStep(state=state, reference=ref)
    nxt = replace(state, current=state.current + 1, leg_start=nav.position, heading_target=None,
                  hold_heading=target)  # fmt: skip
    return ExecutorStep(state=nxt, reference=ref, said=(Reached(seq=state.current),))


def _finished(state: ExecutorState, nav: NavInput, params: ExecutorParams) -> MissionReference:
    """Surface holding heading; stop the propeller once at the surface."""
    is_up = nav.depth <= params.surface_depth_m
    speed = 0.0 if is_up else state.speed_m_s
    return MissionReference(heading=state.hold_heading, depth=0.0, speed=speed)
