"""MAVSDK (v4 Python binding) client for the interop tests: one JSON object per line on stdout.

Runs in its own process so that a crash inside the native libcmavsdk cannot take pytest
down. Every step is bounded; a failed step prints ``{"step": ..., "error": ...}`` and the
script carries on, so the test sees every result. Usage::

    python mavsdk_client.py --url udpin://127.0.0.1:PORT [--gain NDI_DEP_K1] [--mission FILE]
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mavsdk import ComponentType, Configuration, Mavsdk, __version__
from mavsdk.plugins.action import Action
from mavsdk.plugins.info import Info
from mavsdk.plugins.mavlink_direct import MavlinkDirect, MavlinkMessage
from mavsdk.plugins.mission_raw import MissionItem, MissionRaw
from mavsdk.plugins.offboard import Offboard, PositionNedYaw, VelocityNedYaw
from mavsdk.plugins.param import Param
from mavsdk.plugins.telemetry import Telemetry

# Wall-time bounds (MAVSDK's API waits in wall time), sized for a machine 5x slower.
CONNECT_TIMEOUT_S = 60.0
TELEMETRY_TIMEOUT_S = 20.0
POLL_S = 0.05
DIVE_TIMEOUT_S = 60.0
#: Offboard's velocity stream (wall s): 32 s of simulated time at the tests' speed-up of 4,
#: twice what the turn onto the course takes.
VELOCITY_STREAM_S = 8.0
#: Offboard's position NED: a point this far north of the vehicle (m).
POSITION_NORTH_M = 40.0
#: ArduSub mode numbers (DO_SET_MODE param2).
ALT_HOLD, GUIDED, STABILIZE, MANUAL = 2, 4, 0, 19


def emit(step: str, **values: Any) -> None:
    print(json.dumps({"step": step, **values}, default=str), flush=True)


def run_step(step: str, fn: Callable[[], dict[str, Any]]) -> None:
    t0 = time.monotonic()
    try:
        values = fn()
    except Exception as exc:  # report and carry on: the test asserts per step
        emit(
            step,
            error=f"{type(exc).__name__}: {exc}",
            trace=traceback.format_exc(limit=3),
            wall_s=round(time.monotonic() - t0, 3),
        )
        return
    emit(step, wall_s=round(time.monotonic() - t0, 3), **values)


def wait_for(get: Callable[[], Any], ok: Callable[[Any], bool], timeout_s: float) -> Any:
    """Poll ``get`` until ``ok`` holds or the time-out passes; returns the last value."""
    deadline = time.monotonic() + timeout_s
    value = get()
    while not ok(value) and time.monotonic() < deadline:
        time.sleep(POLL_S)
        value = get()
    return value


def read_waypoints(path: Path) -> list[MissionItem]:
    """QGC WPL 110 -> MissionRaw items (x/y in 1e-7 deg for global frames)."""
    lines = path.read_text().splitlines()
    if not lines or not lines[0].startswith("QGC WPL 110"):
        raise ValueError(f"{path}: not a QGC WPL 110 file")
    items = []
    for line in lines[1:]:
        if not line.strip():
            continue
        f = line.split("\t")
        seq, cur, frame, cmd = (int(v) for v in f[:4])
        p1, p2, p3, p4, lat, lon, alt = (float(v) for v in f[4:11])
        items.append(
            MissionItem(
                seq=seq,
                frame=frame,
                command=cmd,
                current=cur,
                autocontinue=int(f[11]),
                param1=p1,
                param2=p2,
                param3=p3,
                param4=p4,
                x=round(lat * 1e7),
                y=round(lon * 1e7),
                z=alt,
                mission_type=0,
            )
        )
    return items


class Client:
    def __init__(self, system: Any) -> None:
        self.system = system
        self.tel = Telemetry(system)
        self.action = Action(system)
        self.param = Param(system)
        self.info = Info(system)
        self.mission = MissionRaw(system)
        self.direct = MavlinkDirect(system)
        self.offboard = Offboard(system)
        self.modes: list[str] = []
        self.texts: list[str] = []
        self.tel.subscribe_flight_mode(lambda m, ud=None: self.modes.append(m.name))
        self.tel.subscribe_status_text(lambda s, ud=None: self.texts.append(s.text))

    def identity(self) -> dict[str, Any]:
        return {
            "vehicle_type": self.system.vehicle_type().name,
            "autopilot_type": self.system.autopilot_type().name,
            "system_id": self.system.get_system_id(),
            "connected": self.system.is_connected(),
        }

    def telemetry(self) -> dict[str, Any]:
        tel = self.tel
        pos = wait_for(
            tel.position, lambda p: math.isfinite(p.relative_altitude_m), TELEMETRY_TIMEOUT_S
        )
        att = wait_for(tel.attitude_euler, lambda a: math.isfinite(a.yaw_deg), TELEMETRY_TIMEOUT_S)
        hdg = wait_for(tel.heading, lambda h: math.isfinite(h.heading_deg), TELEMETRY_TIMEOUT_S)
        bat = wait_for(tel.battery, lambda b: math.isfinite(b.voltage_v), TELEMETRY_TIMEOUT_S)
        health = wait_for(tel.health, lambda h: h.is_armable, TELEMETRY_TIMEOUT_S)
        home = wait_for(tel.home, lambda h: math.isfinite(h.latitude_deg), TELEMETRY_TIMEOUT_S)
        return {
            "position": {
                "lat": pos.latitude_deg,
                "lon": pos.longitude_deg,
                "abs_alt_m": pos.absolute_altitude_m,
                "rel_alt_m": pos.relative_altitude_m,
            },
            "attitude": {
                "roll_deg": att.roll_deg,
                "pitch_deg": att.pitch_deg,
                "yaw_deg": att.yaw_deg,
            },
            "heading_deg": hdg.heading_deg,
            "battery": {"voltage_v": bat.voltage_v, "remaining_percent": bat.remaining_percent},
            "health": {
                k: getattr(health, k)
                for k in (
                    "is_global_position_ok",
                    "is_local_position_ok",
                    "is_home_position_ok",
                    "is_armable",
                )
            },
            "home": {"lat": home.latitude_deg, "lon": home.longitude_deg},
            "armed": tel.armed(),
            "flight_mode": tel.flight_mode().name,
        }

    def version(self) -> dict[str, Any]:
        v = self.info.get_version()
        return {
            "major": v.flight_sw_major,
            "minor": v.flight_sw_minor,
            "patch": v.flight_sw_patch,
            "git_hash": v.flight_sw_git_hash,
        }

    def param_rw(self, name: str) -> dict[str, Any]:
        before = self.param.get_param_float(name)
        wanted = round(before * 1.5 + 0.125, 3)
        self.param.set_param_float(name, wanted)
        after = self.param.get_param_float(name)
        self.param.set_param_float(name, before)
        return {
            "name": name,
            "before": before,
            "wanted": wanted,
            "after": after,
            "restored": self.param.get_param_float(name),
        }

    def mission_rw(self, path: Path) -> dict[str, Any]:
        items = read_waypoints(path)
        self.mission.upload_mission(items)
        down = self.mission.download_mission()
        key = lambda i: [i.seq, i.frame, i.command, i.x, i.y, round(i.z, 3)]  # noqa: E731
        return {"uploaded": [key(i) for i in items], "downloaded": [key(i) for i in down]}

    def arm(self, arm: bool) -> dict[str, Any]:
        (self.action.arm if arm else self.action.disarm)()
        armed = wait_for(self.tel.armed, lambda a: a == arm, TELEMETRY_TIMEOUT_S)
        return {"armed": armed}

    def command_long(self, command: int, *params: float) -> dict[str, Any]:
        """COMMAND_LONG through MavlinkDirect; returns the COMMAND_ACK's fields."""
        p = [*params, 0, 0, 0, 0, 0, 0, 0][:7]
        fields = {
            "target_system": self.system.get_system_id(),
            "target_component": 1,
            "command": command,
            "confirmation": 0,
            **{f"param{i + 1}": v for i, v in enumerate(p)},
        }
        msg = MavlinkMessage(
            message_name="COMMAND_LONG",
            target_system_id=self.system.get_system_id(),
            target_component_id=1,
            fields_json=json.dumps(fields),
        )
        return json.loads(self.direct.send_command(msg).fields_json or "{}")

    def dive(self, depth_m: float, speed_m_s: float) -> dict[str, Any]:
        """Way on (DO_CHANGE_SPEED) and a depth target (SET_POSITION_TARGET_GLOBAL_INT)."""
        speed_ack = self.command_long(178, 1, speed_m_s, -1)
        fields = {
            "time_boot_ms": 0,
            "target_system": self.system.get_system_id(),
            "target_component": 1,
            "coordinate_frame": 6,
            "type_mask": 0x0DFB,
            "lat_int": 0,
            "lon_int": 0,
            "alt": -depth_m,
            "vx": 0,
            "vy": 0,
            "vz": 0,
            "afx": 0,
            "afy": 0,
            "afz": 0,
            "yaw": 0,
            "yaw_rate": 0,
        }
        self.direct.send_message(
            MavlinkMessage(
                message_name="SET_POSITION_TARGET_GLOBAL_INT",
                target_system_id=self.system.get_system_id(),
                target_component_id=1,
                fields_json=json.dumps(fields),
            )
        )
        pos = wait_for(
            self.tel.position, lambda p: p.relative_altitude_m < -0.9 * depth_m, DIVE_TIMEOUT_S
        )
        ned = self.tel.position_velocity_ned().position
        return {
            "speed_ack": speed_ack,
            "depth_target_m": depth_m,
            "rel_alt_m": pos.relative_altitude_m,
            "abs_alt_m": pos.absolute_altitude_m,
            "ned_down_m": ned.down_m,
        }

    def velocity(self, east_m_s: float, stream_s: float) -> dict[str, Any]:
        """Offboard's velocity NED (due east, yaw east), sent every 0.25 s for ``stream_s``.

        In GUIDED, set through MavlinkDirect: MAVSDK's ``Offboard.start`` has no ArduPilot
        mode for a submarine, but ``set_velocity_ned`` sends its SET_POSITION_TARGET_LOCAL_NED.
        """
        n0 = len(self.texts)
        heading = []
        end = time.monotonic() + stream_s
        while time.monotonic() < end:
            self.offboard.set_velocity_ned(VelocityNedYaw(0.0, east_m_s, 0.0, 90.0))
            time.sleep(0.25)
            heading.append(self.tel.heading().heading_deg)
        vel = self.tel.velocity_ned()
        return {"heading_deg": heading[-1], "east_m_s": vel.east_m_s, "north_m_s": vel.north_m_s,
                "texts": self.texts[n0:]}  # fmt: skip

    def position(self, north_m: float, depth_m: float, stream_s: float) -> dict[str, Any]:
        """Offboard's position NED: ``north_m`` north of where the vehicle is, for ``stream_s``.

        The same point every 0.25 s (a client streaming it); the distance left at the start
        and the end, and the vehicle's texts.
        """
        n0 = len(self.texts)
        here = self.tel.position_velocity_ned().position
        goal_n, goal_e = here.north_m + north_m, here.east_m

        def left() -> float:
            p = self.tel.position_velocity_ned().position
            return math.hypot(p.north_m - goal_n, p.east_m - goal_e)

        start, end = left(), time.monotonic() + stream_s
        while time.monotonic() < end:
            self.offboard.set_position_ned(PositionNedYaw(goal_n, goal_e, depth_m, 0.0))
            time.sleep(0.25)
        return {"start_m": start, "end_m": left(), "texts": self.texts[n0:]}

    def set_mode(self, mode: int) -> dict[str, Any]:
        ack_fields = self.command_long(176, 1, mode)
        n0 = len(self.modes)
        wait_for(lambda: len(self.modes), lambda n: n > n0, TELEMETRY_TIMEOUT_S)
        time.sleep(1.2)  # one more heartbeat, so the mode is the settled one
        return {"mode": mode, "ack": ack_fields, "flight_mode": self.tel.flight_mode().name}


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--url", required=True)
    ap.add_argument("--gain", default="NDI_DEP_K1")
    ap.add_argument("--mission", type=Path)
    ap.add_argument("--depth", type=float, default=2.0)
    ap.add_argument("--speed", type=float, default=1.5)
    args = ap.parse_args()
    emit("start", mavsdk_version=__version__)
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    emit("connection", result=str(sdk.add_any_connection(args.url)))
    t0 = time.monotonic()
    system = sdk.first_autopilot(CONNECT_TIMEOUT_S)
    if system is None:
        emit("discover", error=f"no autopilot within {CONNECT_TIMEOUT_S} s")
        return 1
    emit("discover", wall_s=round(time.monotonic() - t0, 3))
    c = Client(system)
    run_step("identity", c.identity)
    run_step("telemetry", c.telemetry)
    run_step("version", c.version)
    run_step("param", lambda: c.param_rw(args.gain))
    if args.mission:
        run_step("mission", lambda: c.mission_rw(args.mission))
    run_step("arm", lambda: c.arm(True))
    for mode in (ALT_HOLD, GUIDED):
        run_step(f"mode_{mode}", lambda m=mode: c.set_mode(m))
    run_step("dive", lambda: c.dive(args.depth, args.speed))
    run_step("telemetry_submerged", c.telemetry)
    run_step("velocity", lambda: c.velocity(args.speed, VELOCITY_STREAM_S))
    run_step("position", lambda: c.position(POSITION_NORTH_M, args.depth, VELOCITY_STREAM_S))
    run_step(f"mode_{STABILIZE}", lambda: c.set_mode(STABILIZE))
    run_step("disarm", lambda: c.arm(False))
    run_step("mode_seen", lambda: {"modes": sorted(set(c.modes))})
    emit("done")
    sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
