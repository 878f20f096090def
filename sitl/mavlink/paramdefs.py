"""The vehicle's parameter list: autopilot gains (``autopilot.gains.PARAMS``) and ArduSub names.

Gains travel in the wire units of ``autopilot.gains.PARAM_UNITS`` (angles in degrees); a set
builds new Gains with ``gains_from_params`` and the next physics step uses them. The
battery's (``params_battery``), the pilot's (``params_pilot``), the streams' and outputs'
(``params_links``) are defined beside what they set.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import autopilot as ap
from sitl.core import Simulation
from sitl.mavlink.addressing import Ids
from sitl.mavlink.link import LinkSet
from sitl.mavlink.mission_items import MIN_LOITER_RADIUS_M
from sitl.mavlink.param_hooks import setting
from sitl.mavlink.parameters import INT8, INT16, INT32, REAL32, Param, ParamTable
from sitl.mavlink.params_battery import battery_params
from sitl.mavlink.params_fence import fence_params
from sitl.mavlink.params_links import servo_params, stream_params
from sitl.mavlink.params_pilot import pilot_params
from sitl.mavlink.pilot_telemetry import DEFAULT_SERVO_FUNCTIONS
from sitl.ocean import ContactAction
from sitl.pacing import Pacing
from sitl.vehicle.failsafe import ACTION_TEXT, GcsAction, LeakAction

#: FS_BOTTOM_ENABLE values, numbered as ArduSub's FS_GCS_ENABLE (0 disabled, 1 warn only,
#: 4 enter surface mode); 2 (disarm) and 3 (depth hold) make no sense on the seabed.
CONTACT_TEXT = {ContactAction.DISABLED: "event only", ContactAction.WARN: "warn only",
                ContactAction.SURFACE: "abort: propeller off, SURFACE"}  # fmt: skip


def _contact_action(value: float) -> ContactAction:
    try:
        return ContactAction(int(value))
    except ValueError:
        raise ValueError(f"FS_BOTTOM_ENABLE {value:g}: want 0, 1 or 4 "
                         f"({', '.join(f'{int(k)} {v}' for k, v in CONTACT_TEXT.items())})"
                         ) from None  # fmt: skip


#: FRAME_CONFIG: ArduSub's 7 = Custom (none of its thruster frames fits a torpedo).
FRAME_CUSTOM = 7


def build_params(
    *, sim: Simulation, ids: Ids, links: LinkSet, pacing: Pacing,
    servo_functions: list[int] | None = None, endpoints: int | None = None,
) -> ParamTable:  # fmt: skip
    """Every parameter of one vehicle, with live hooks into what each one sets.

    Args:
        sim: The simulation the parameters set.
        ids: The vehicle's ids (SYSID_THISMAV).
        links: Its links (SRn_*, counters).
        pacing: Speed-up and lock-step (SIM_*).
        servo_functions: SERVO1..8_FUNCTION, shared with the telemetry (None: defaults).
        endpoints: How many SRn_ sets (None: one per endpoint of ``links``).
    """
    table_ref: list[ParamTable] = []

    def gain(name: str) -> Callable[[float], str | None]:
        def apply(value: float) -> str | None:
            try:
                sim.set_gains(ap.gains_from_params(sim.gains, {name: value}))
            except ValueError as exc:
                return str(exc)
            return None

        return apply

    def sysid(value: float) -> str | None:
        ids.sysid = int(value)
        return None

    def gcs_sysid(value: float) -> str | None:
        for alias in ("MAV_GCS_SYSID", "SYSID_MYGCS"):
            table_ref[0].set_quiet(alias, value)
        return None

    def gcs_failsafe(
        field: str, convert: Callable[[float], object]
    ) -> Callable[[float], str | None]:
        return setting(sim, ("gcs_failsafe", field), convert)

    def speedup(value: float) -> str | None:
        pacing.set_speedup(value)
        return None

    def pause(value: float) -> str | None:
        pacing.set_paused(value >= 0.5)
        return None

    def step(value: float) -> str | None:
        return pacing.add_steps(int(value))

    def leak(value: float) -> None:
        sim.set_hull_leak(value >= 0.5)

    def cruise(value_m_s: float) -> None:
        sim.set_settings(replace(sim.settings, cruise_speed_m_s=value_m_s))

    def wp_speed(value_cm_s: float) -> str | None:
        table_ref[0].set_quiet("WP_SPD", value_cm_s / 100.0)
        cruise(value_cm_s / 100.0)
        return None

    def wp_spd(value_m_s: float) -> str | None:
        table_ref[0].set_quiet("WPNAV_SPEED", value_m_s * 100.0)
        cruise(value_m_s)
        return None

    p, fs = sim.model.params, sim.settings.gcs_failsafe
    wire = ap.gains_to_params(sim.gains)
    params = [
        Param(name=n, ptype=REAL32, default=wire[n], lo=ap.PARAM_RANGES[n][0],
              hi=ap.PARAM_RANGES[n][1], unit=ap.PARAM_UNITS[n],
              doc=f"autopilot gain `{ap.PARAMS[n]}` (gains file)", apply=gain(n))
        for n in ap.PARAMS
    ]  # fmt: skip
    params += [
        Param(name="SYSID_THISMAV", ptype=INT16, default=ids.sysid, lo=1, hi=255,
              doc="own MAVLink system id", apply=sysid),
        Param(name="MAV_GCS_SYSID", ptype=INT16, default=255, lo=1, hi=255,
              doc="ground station sysid (GCS failsafe, RC override)", apply=gcs_sysid),
        Param(name="SYSID_MYGCS", ptype=INT16, default=255, lo=1, hi=255,
              doc="older name of MAV_GCS_SYSID", apply=gcs_sysid),
        Param(name="FS_GCS_ENABLE", ptype=INT8, default=int(fs.action), lo=0, hi=4,
              doc="GCS failsafe: " + ", ".join(f"{int(k)} {v}" for k, v in ACTION_TEXT.items()),
              apply=gcs_failsafe("action", lambda v: GcsAction(int(v)))),
        Param(name="FS_GCS_TIMEOUT", ptype=REAL32, default=fs.timeout_s, lo=0.1, hi=120.0,
              unit="s", doc="GCS heartbeat timeout (wall time unless FS_GCS_SIMTIME=1)",
              apply=gcs_failsafe("timeout_s", float)),
        Param(name="FS_GCS_SIMTIME", ptype=INT8, default=int(fs.sim_clock), lo=0, hi=1,
              doc="measure the GCS timeout in simulated time instead of wall time",
              apply=gcs_failsafe("sim_clock", lambda v: v >= 0.5)),
        Param(name="FS_LEAK_ENABLE", ptype=INT8, default=int(sim.settings.leak_action), lo=0,
              hi=2, doc="a leak a detector reports (a SYS_STATUS with its water sensor, "
              "0x20000000, unhealthy): 0 ignored, 1 warn (\"Leak Detected\", CRITICAL while "
              "armed), 2 and SURFACE",
              apply=setting(sim, ("leak_action",), lambda v: LeakAction(int(v)))),
        Param(name="FS_BOTTOM_ENABLE", ptype=INT8, default=int(sim.settings.on_bottom_contact),
              lo=0, hi=4, doc="hull touches the seafloor: " + ", ".join(
                  f"{int(k)} {v}" for k, v in CONTACT_TEXT.items()) + " (FS_GCS_ENABLE's "
              "numbers)", apply=setting(sim, ("on_bottom_contact",), _contact_action)),
        Param(name="ARMING_CHECK", ptype=INT32, default=1, lo=0, hi=0x7FFFFFFF,
              doc="pre-arm checks (all pass in simulation)"),
        Param(name="BARO2_GND_PRESS", ptype=REAL32, default=101325.0, lo=80000.0, hi=1.2e6,
              unit="Pa", doc="depth-sensor pressure at the surface"),
        Param(name="BARO_SPEC_GRAV", ptype=REAL32, default=p.rho / 1000.0, lo=0.9, hi=1.1,
              doc="water specific gravity (from the vehicle file)", read_only=True),
        Param(name="RPM_MAX", ptype=REAL32, default=sim.logic.limits.rpm_max, lo=0.0,
              hi=math.inf, unit="rpm", doc="propeller limit = the scale of the throttle % "
              "route (min of the vehicle's max_rpm and NDI_RPM_MAX)",
              live=lambda: sim.logic.limits.rpm_max),
        Param(name="WPNAV_SPEED", ptype=REAL32, default=sim.settings.cruise_speed_m_s * 100.0,
              lo=10.0, hi=600.0, unit="cm/s", doc="mission horizontal speed", apply=wp_speed),
        Param(name="WP_SPD", ptype=REAL32, default=sim.settings.cruise_speed_m_s, lo=0.1,
              hi=6.0, unit="m/s", doc="mission horizontal speed (newer name)", apply=wp_spd),
        Param(name="MIS_RESTART", ptype=INT8, default=int(sim.settings.mission_restart), lo=0,
              hi=1, doc="entering AUTO: 0 resume the mission at its current item (a new "
              "mission keeps it where it is still in it), 1 restart from item 1",
              apply=setting(sim, ("mission_restart",), lambda v: v >= 0.5)),
        Param(name="CIRCLE_RADIUS", ptype=REAL32, default=sim.settings.circle_radius_m * 100.0,
              lo=MIN_LOITER_RADIUS_M * 100.0, hi=200000.0, unit="cm",
              doc="the circle CIRCLE and POSHOLD fly (no tighter than the turning circle); "
              "taken when the mode is entered",
              apply=setting(sim, ("circle_radius_m",), lambda v: v / 100.0)),
        Param(name="CIRCLE_RATE", ptype=REAL32, default=20.0 if sim.settings.circle_clockwise
              else -20.0, lo=-90.0, hi=90.0, unit="deg/s", doc="its sign: + clockwise, - "
              "counter-clockwise (a torpedo turns at its speed over the radius)",
              apply=setting(sim, ("circle_clockwise",), lambda v: v >= 0.0)),
        Param(name="FRAME_CONFIG", ptype=INT8, default=FRAME_CUSTOM, lo=0, hi=7, read_only=True,
              doc="7 Custom: a torpedo (one propeller, stern planes, rudders), none of "
              "ArduSub's thruster frames"),
        *battery_params(sim),
        *fence_params(sim),
        *pilot_params(sim),
        *stream_params(links, endpoints=len(links.endpoints) if endpoints is None else endpoints),
        *servo_params(servo_functions if servo_functions is not None
                      else list(DEFAULT_SERVO_FUNCTIONS)),
        Param(name="SIM_SPEEDUP", ptype=REAL32, default=_speedup_value(pacing.speedup),
              lo=-1.0, hi=10000.0, doc="simulation speed-up; <= 0 as fast as possible "
              "(the command line's, not kept)", apply=speedup, persist=False),
        Param(name="SIM_PAUSE", ptype=INT8, default=float(pacing.paused), lo=0.0, hi=1.0,
              doc="1 = simulated time stopped (MAVLink still answered, HEARTBEAT at 1 Hz wall)",
              apply=pause, persist=False),
        Param(name="SIM_STEP", ptype=INT32, default=0.0, lo=0.0, hi=0x7FFFFFFF,
              doc="while paused: run this many more physics steps, then stop again",
              apply=step, persist=False),
        Param(name="SIM_LEAK", ptype=INT8, default=0.0, lo=0.0, hi=1.0,
              doc="fault injection: 1 = the vehicle's own leak detector wet (FS_LEAK_ENABLE "
              "acts) until 0", apply=leak, persist=False),
        Param(name="STAT_BOOTCNT", ptype=INT16, default=1, lo=0, hi=65535,
              doc="boots (starts and reboots) of this instance, kept in the parameter file"),
        Param(name="STAT_BADPKT", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="rejected datagrams (garbage, bad CRC, truncated, unknown id) and messages "
              "(bad fields, refused commands)", live=lambda: links.rejected),
        Param(name="STAT_BADSIG", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="frames refused for a missing or wrong MAVLink 2 signature",
              live=lambda: links.badsig),
        Param(name="STAT_DROPPKT", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="datagrams dropped unparsed (a peer over its per-step budget: a flood)",
              live=lambda: links.dropped),
        Param(name="STAT_FAULTS", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="plant faults caught (non-finite state, pitch near 90 deg): reset, disarmed",
              live=lambda: sim.faults),
    ]  # fmt: skip
    table = ParamTable(params)
    table_ref.append(table)
    return table


def _speedup_value(speedup: float) -> float:
    return 0.0 if math.isinf(speedup) else speedup


_TYPE_NAMES = {REAL32: "REAL32", INT8: "INT8", INT16: "INT16", INT32: "INT32"}
#: The documented table shows the SRn_ sets of the default two endpoints.
DEFAULT_ENDPOINTS = 2
#: Markers around the generated parameter table in docs/mavlink.md.
DOC_BEGIN, DOC_END = "<!-- parameter table: begin -->", "<!-- parameter table: end -->"


def markdown_table(table: ParamTable) -> str:
    """The parameter table of docs/mavlink.md, generated from the definitions.

    A numbered family (BTN0..31_FUNCTION) is one row: its name pattern, and as default the
    members that differ from the family's commonest value.
    """
    rows = ["| name | type | default | range | unit | meaning |", "|---|---|---|---|---|---|"]
    entries = [table.entry(i) for i in range(len(table))]
    families: dict[str, list[tuple[Param, float]]] = {}
    for p, value in entries:
        if p.family:
            families.setdefault(p.family, []).append((p, value))
    for p, value in entries:
        members = families.pop(p.family, []) if p.family else [(p, value)]
        if not members:
            continue  # a later member of a family already shown
        kind = _TYPE_NAMES[p.ptype]
        access = " (read-only)" if p.read_only or p.live is not None else ""
        span = "" if access else f"{p.lo:g} .. {p.hi:g}"
        name = f"`{p.family}` ({len(members)})" if p.family else f"`{p.name}`"
        default = _family_default(members) if p.family else _value_text(p, value)
        rows.append(f"| {name} | {kind} | {default}{access} | {span} | {p.unit} | {p.doc} |")
    return "\n".join(rows)


def _value_text(p: Param, value: float) -> str:
    return f"{value:g}" if p.ptype == REAL32 else f"{int(value)}"


def _family_default(members: list[tuple[Param, float]]) -> str:
    texts = [_value_text(p, v) for p, v in members]
    common = max(set(texts), key=texts.count)
    odd = [f"{p.name}={t}" for (p, _), t in zip(members, texts, strict=True) if t != common]
    return f"{common}" + (f"; {', '.join(odd)}" if odd else "")


def default_table() -> ParamTable:
    """The parameters of a default vehicle (the shipped REMUS 100 and gains, sysid 1)."""
    from sitl.core import simulation

    ids = Ids(1, 1)
    links = LinkSet([], ids=ids, dt=0.01, available=())
    return build_params(sim=simulation(), ids=ids, links=links, pacing=Pacing(),
                        endpoints=DEFAULT_ENDPOINTS)  # fmt: skip


def main() -> int:
    """Print the generated table (``python -m sitl.mavlink.paramdefs``)."""
    print(markdown_table(default_table()))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
