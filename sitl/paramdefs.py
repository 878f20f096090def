"""The vehicle's parameter list: autopilot gains (``autopilot.gains.PARAMS``) and ArduSub names.

Gains travel in the wire units of ``autopilot.gains.PARAM_UNITS`` (angles in degrees); a set
builds new Gains with ``gains_from_params`` and the next physics step uses them.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import autopilot as ap
from sitl.parameters import INT8, INT16, INT32, REAL32, Param, ParamTable

if TYPE_CHECKING:
    from sitl.sim import Sim

#: FS_GCS_ENABLE actions (ArduSub numbering).
FS_GCS_ACTIONS = {0: "disabled", 1: "warn only", 2: "disarm", 3: "depth hold", 4: "surface"}


def build_params(sim: Sim) -> ParamTable:
    """Every parameter of one vehicle, with live hooks into ``sim``."""
    table_ref: list[ParamTable] = []

    def gain(name: str):  # type: ignore[no-untyped-def]
        def apply(value: float) -> str | None:
            try:
                sim.set_gains(ap.gains_from_params(sim.gains, {name: value}))
            except ValueError as exc:
                return str(exc)
            return None

        return apply

    def sysid(value: float) -> str | None:
        sim.sysid = int(value)
        sim.missions.sysid = int(value)
        sim.links.set_ids(int(value), sim.compid)
        return None

    def gcs_sysid(value: float) -> str | None:
        for alias in ("MAV_GCS_SYSID", "SYSID_MYGCS"):
            table_ref[0].set_quiet(alias, value)
        return None

    def speedup(value: float) -> str | None:
        sim.speedup = math.inf if value <= 0.0 else value
        return None

    def pause(value: float) -> str | None:
        sim.paused, sim.step_budget = value >= 0.5, 0
        return None

    def step(value: float) -> str | None:
        if not sim.paused:
            return "SIM_STEP needs SIM_PAUSE = 1 (lock-step)"
        sim.step_budget += int(value)  # adds: a client that asks again loses no steps
        return None

    def wp_speed(value_cm_s: float) -> str | None:
        table_ref[0].set_quiet("WP_SPD", value_cm_s / 100.0)
        return None

    def wp_spd(value_m_s: float) -> str | None:
        table_ref[0].set_quiet("WPNAV_SPEED", value_m_s * 100.0)
        return None

    p = sim.model.params
    wire = ap.gains_to_params(sim.gains)
    params = [
        Param(name=n, ptype=REAL32, default=wire[n], lo=-math.inf, hi=math.inf,
              unit=ap.PARAM_UNITS[n], doc=f"autopilot gain {ap.PARAMS[n]}", apply=gain(n))
        for n in ap.PARAMS
    ]  # fmt: skip
    params += [
        Param(name="SYSID_THISMAV", ptype=INT16, default=sim.sysid, lo=1, hi=255,
              doc="own MAVLink system id", apply=sysid),
        Param(name="MAV_GCS_SYSID", ptype=INT16, default=255, lo=1, hi=255,
              doc="ground station sysid (GCS failsafe, RC override)", apply=gcs_sysid),
        Param(name="SYSID_MYGCS", ptype=INT16, default=255, lo=1, hi=255,
              doc="older name of MAV_GCS_SYSID", apply=gcs_sysid),
        Param(name="FS_GCS_ENABLE", ptype=INT8, default=2, lo=0, hi=4,
              doc="GCS failsafe: " + ", ".join(f"{k} {v}" for k, v in FS_GCS_ACTIONS.items())),
        Param(name="FS_GCS_TIMEOUT", ptype=REAL32, default=5.0, lo=0.1, hi=120.0, unit="s",
              doc="GCS heartbeat timeout (wall time unless FS_GCS_SIMTIME=1)"),
        Param(name="FS_GCS_SIMTIME", ptype=INT8, default=0, lo=0, hi=1,
              doc="measure the GCS timeout in simulated time instead of wall time"),
        Param(name="ARMING_CHECK", ptype=INT32, default=1, lo=0, hi=0x7FFFFFFF,
              doc="pre-arm checks (all pass in simulation)"),
        Param(name="BARO2_GND_PRESS", ptype=REAL32, default=101325.0, lo=80000.0, hi=120000.0,
              unit="Pa", doc="depth-sensor pressure at the surface"),
        Param(name="BARO_SPEC_GRAV", ptype=REAL32, default=p.rho / 1000.0, lo=0.9, hi=1.1,
              doc="water specific gravity (from the vehicle file)", read_only=True),
        Param(name="RPM_MAX", ptype=REAL32, default=sim.vehicle.limits.rpm_max, lo=0.0,
              hi=math.inf, unit="rpm", doc="propeller limit = the scale of the throttle % "
              "route (min of the vehicle's max_rpm and NDI_RPM_MAX)",
              live=lambda: sim.vehicle.limits.rpm_max),
        Param(name="WPNAV_SPEED", ptype=REAL32, default=150.0, lo=10.0, hi=600.0,
              unit="cm/s", doc="mission horizontal speed", apply=wp_speed),
        Param(name="WP_SPD", ptype=REAL32, default=1.5, lo=0.1, hi=6.0, unit="m/s",
              doc="mission horizontal speed (newer name)", apply=wp_spd),
        Param(name="SIM_SPEEDUP", ptype=REAL32, default=_speedup_value(sim.speedup),
              lo=-1.0, hi=10000.0, doc="simulation speed-up; <= 0 as fast as possible",
              apply=speedup),
        Param(name="SIM_PAUSE", ptype=INT8, default=float(sim.paused), lo=0.0, hi=1.0,
              doc="1 = simulated time stopped (MAVLink still answered, HEARTBEAT at 1 Hz wall)",
              apply=pause),
        Param(name="SIM_STEP", ptype=INT32, default=0.0, lo=0.0, hi=0x7FFFFFFF,
              doc="while paused: run this many more physics steps, then stop again",
              apply=step),
        Param(name="STAT_BADPKT", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="rejected datagrams (garbage, bad CRC, truncated, unknown id) and messages "
              "(bad fields, refused commands)", live=lambda: sim.links.rejected),
        Param(name="STAT_BADSIG", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="frames refused for a missing or wrong MAVLink 2 signature",
              live=lambda: sim.links.badsig),
        Param(name="STAT_DROPPKT", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="datagrams dropped unparsed (a peer over its per-step budget: a flood)",
              live=lambda: sim.links.dropped),
        Param(name="STAT_FAULTS", ptype=INT32, default=0, lo=0, hi=0x7FFFFFFF,
              doc="plant faults caught (non-finite state, pitch near 90 deg): reset, disarmed",
              live=lambda: sim.faults),
    ]  # fmt: skip
    table = ParamTable(params)
    table_ref.append(table)
    return table


def _speedup_value(speedup: float) -> float:
    return 0.0 if math.isinf(speedup) else speedup
