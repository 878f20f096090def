"""A tiny ArduSub-like vehicle for ground tests (pymavlink, loopback, runs in a thread).

Sends HEARTBEAT (SUBMARINE, compid 1), SYSTEM_TIME with a simulated clock, ATTITUDE,
GLOBAL_POSITION_INT (relative_alt = -depth); answers COMMAND_LONG with COMMAND_ACK
(+ STATUSTEXT on refusals), MAV_CMD_REQUEST_MESSAGE and the mission protocol. Dynamics are
first-order lags so waits in simulated time have something to wait for. Not a model of
anything. Three flavours, as the client tells vehicles apart (``ground.identity``):

* ``remus``: like remus-sitl: AUTOPILOT_VERSION says ``remus010``, accepted setpoints are
  echoed (POSITION_TARGET_* / ATTITUDE_TARGET at 2 Hz and on request), ignored ones get a
  STATUSTEXT.
* ``ardusub``: like ArduSub (``ArduSub/GCS_MAVLink_Sub.cpp``): a git hash in AUTOPILOT_VERSION,
  no echoes ever (a request for one is ACCEPTED and nothing comes), ignored setpoints are
  silent; depth-only SET_POSITION_TARGET_GLOBAL_INT acts in ALT_HOLD only, a yaw-rate-only
  SET_POSITION_TARGET_LOCAL_NED never; NAV_CONTROLLER_OUTPUT at 2 Hz (nav_pitch = attitude
  target, alt_error = depth - depth target); DO_CHANGE_SPEED needs a speed > 0.
* ``generic``: autopilot GENERIC, no AUTOPILOT_VERSION; echoes streamed only if ``echo``.
"""

from __future__ import annotations

import math
import os
import threading
import time
from typing import Any

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

ML = mavutil.mavlink
MODES = {0: "STABILIZE", 2: "ALT_HOLD", 3: "AUTO", 4: "GUIDED", 9: "SURFACE", 19: "MANUAL"}
TAU_S = 1.0  # every state follows its target with this time constant (sim s)
STEP_WALL_S = 0.005
MAX_RPM = 6000.0


class FakeVehicle:
    """Fake vehicle sending to ``udpout:127.0.0.1:<port>``; ``sim_rate`` sim s per wall s."""

    def __init__(
        self, port: int, *, sim_rate: float = 20.0, flavour: str = "remus", echo: bool = True,
        rpm_max_param: float | None = MAX_RPM, echo_smoothed_pitch: bool = False,
    ) -> None:  # fmt: skip
        self.conn = mavutil.mavlink_connection(
            f"udpout:127.0.0.1:{port}", source_system=1, source_component=1, dialect="ardupilotmega"
        )
        assert flavour in ("remus", "ardusub", "generic"), flavour
        self.flavour, self.sim_rate = flavour, sim_rate
        self.echo = echo and flavour != "ardusub"
        self.rpm_max_param, self.echo_smoothed_pitch = rpm_max_param, echo_smoothed_pitch
        self.max_rpm = rpm_max_param or MAX_RPM
        self.t = 0.0
        self.armed, self.mode = False, 19
        self.depth = self.heading = self.pitch = self.yaw_rate = self.rpm = 0.0
        self.depth_ref = self.pitch_ref = self.yaw_rate_ref = self.rpm_ref = 0.0
        self.heading_ref: float | None = None
        self.disturbance: tuple[float, float, float] | None = None  # (from_s, to_s, depth_m)
        self.targets: dict[str, Any] = {}
        self.goto: Any = None  # the last DO_REPOSITION accepted
        #: The lists uploaded, by mission type (0 mission, 1 fence, 2 rally).
        self.lists: dict[int, list[Any]] = {0: [], 1: [], 2: []}
        self._upload_type = 0
        self.received: list[Any] = []
        self._upload: list[Any] | None = None
        #: Timed messages (SYSTEM_TIME, ATTITUDE, ...) held back until this wall time (monotonic
        #: s): a vehicle whose HEARTBEAT comes first.
        self.timed_after_wall = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def __enter__(self) -> FakeVehicle:
        self._thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.conn.close()

    # -- loop ------------------------------------------------------------------------------
    def _run(self) -> None:
        next_hb = next_fast = next_slow = 0.0
        wall_hb = 0.0
        while not self._stop.is_set():
            while (msg := self.conn.recv_msg()) is not None:
                if msg.get_type() != "BAD_DATA":
                    self.received.append(msg)
                    self._handle(msg)
            dt = STEP_WALL_S * self.sim_rate
            self.t += dt
            self._step(dt)
            if self.t >= next_hb or time.monotonic() - wall_hb > 1.0:
                next_hb, wall_hb = self.t + 1.0, time.monotonic()
                self._heartbeat()
            timed = time.monotonic() >= self.timed_after_wall
            if self.t >= next_fast and timed:
                next_fast = self.t + 0.1
                self._fast()
            if self.t >= next_slow and timed:
                next_slow = self.t + 0.5
                self._slow()
            time.sleep(STEP_WALL_S)

    def disturb(self, *, from_s: float, to_s: float, depth_m: float) -> None:
        """Push the depth towards ``depth_m`` between two simulated times (a disturbance)."""
        self.disturbance = (from_s, to_s, depth_m)

    def _step(self, dt: float) -> None:
        k = 1.0 - math.exp(-dt / TAU_S)
        ref = self.depth_ref
        if self.disturbance is not None and self.disturbance[0] <= self.t < self.disturbance[1]:
            ref = self.disturbance[2]
        self.depth += (ref - self.depth) * k
        self.pitch += (self.pitch_ref - self.pitch) * k
        self.rpm += (self.rpm_ref - self.rpm) * k
        if self.heading_ref is not None:
            err = (self.heading_ref - self.heading + 180.0) % 360.0 - 180.0
            self.yaw_rate = err / TAU_S
        else:
            self.yaw_rate += (self.yaw_rate_ref - self.yaw_rate) * k
        self.heading = (self.heading + self.yaw_rate * dt) % 360.0

    @property
    def ms(self) -> int:
        return int(self.t * 1000)

    def _heartbeat(self) -> None:
        self.conn.mav.send(self._heartbeat_msg())

    def _heartbeat_msg(self) -> Any:
        base = 1 | 16 | 64 | (8 if self.mode in (3, 4) else 0) | (128 if self.armed else 0)
        autopilot = ML.MAV_AUTOPILOT_GENERIC if self.flavour == "generic" else 3
        return ML.MAVLink_heartbeat_message(
            ML.MAV_TYPE_SUBMARINE, autopilot, base, self.mode,
            ML.MAV_STATE_ACTIVE if self.armed else ML.MAV_STATE_STANDBY, 3,
        )  # fmt: skip

    def _fast(self) -> None:
        for msg in self._fast_msgs():
            self.conn.mav.send(msg)

    def _fast_msgs(self) -> list[Any]:
        return [
            ML.MAVLink_system_time_message(0, self.ms),
            ML.MAVLink_attitude_message(
                self.ms, 0.0, math.radians(self.pitch), math.radians(self.heading),
                0.0, 0.0, math.radians(self.yaw_rate),
            ),
            ML.MAVLink_global_position_int_message(
                self.ms, int(33.81e7), int(-118.39e7), int(-self.depth * 1000),
                int(-self.depth * 1000), int(self.rpm / 10), 0, 0, int(self.heading * 100),
            ),
            ML.MAVLink_rpm_message(self.rpm, 0.0),
        ]  # fmt: skip

    def _slow(self) -> None:
        if self.flavour == "ardusub":
            self.conn.mav.send(self._nav_controller_output())
        if not self.echo:
            return
        for msgid in (87, 85, 83):
            if (msg := self._echo(msgid)) is not None:
                self.conn.mav.send(msg)

    def _nav_controller_output(self) -> Any:
        alt_error = self.depth - self.depth_ref if self.mode == 2 else 0.0
        return ML.MAVLink_nav_controller_output_message(
            0.0, self.pitch_ref, int(self.heading), int(self.heading), 0, alt_error, 0.0, 0.0
        )

    def _echo(self, msgid: int) -> Any | None:
        tg = self.targets
        if msgid == 87 and self.goto is not None:  # x/y valid: the goto's point
            g = self.goto
            return ML.MAVLink_position_target_global_int_message(
                self.ms, 6, 0x0DF8, g.x, g.y, g.z, 0, 0, 0, 0, 0, 0, 0, 0
            )
        if msgid == 87 and "depth" in tg:
            return ML.MAVLink_position_target_global_int_message(
                self.ms, 6, 0x0DFB, 0, 0, -tg["depth"], 0, 0, 0, 0, 0, 0, 0, 0
            )
        if msgid == 85 and "yaw_rate" in tg:
            return ML.MAVLink_position_target_local_ned_message(
                self.ms, 1, 0x05FF, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, tg["yaw_rate"]
            )
        if msgid == 83 and "q" in tg:
            q = tg["q"]
            if self.echo_smoothed_pitch:  # a vehicle echoing its reference, not the setpoint
                th = math.radians(self.pitch) / 2.0
                q = [math.cos(th), 0.0, math.sin(th), 0.0]
            return ML.MAVLink_attitude_target_message(self.ms, 0x07, q, 0, 0, 0, 0.5)
        return None

    def _requested(self, msgid: int) -> tuple[int, Any | None]:
        """(MAV_RESULT, message) for MAV_CMD_REQUEST_MESSAGE."""
        acc = ML.MAV_RESULT_ACCEPTED
        if self.flavour == "generic":
            return ML.MAV_RESULT_UNSUPPORTED, None
        if msgid == 148:
            custom = b"remus010" if self.flavour == "remus" else b"8f2bd6ae"
            return acc, ML.MAVLink_autopilot_version_message(
                0, 0x04050FFF, 0, 0, 0, list(custom), [0] * 8, [0] * 8, 0, 0, 0
            )
        if msgid == 0:
            return acc, self._heartbeat_msg()
        if msgid in (2, 30, 33):  # SYSTEM_TIME, ATTITUDE, GLOBAL_POSITION_INT
            return acc, self._fast_msgs()[(2, 30, 33).index(msgid)]
        if msgid == 62:
            return acc, self._nav_controller_output()
        if msgid in (83, 85, 87):
            if self.flavour == "ardusub":  # GCS_MAVLINK_Sub never sends these
                return acc, None
            msg = self._echo(msgid)
            return (acc, msg) if msg is not None else (ML.MAV_RESULT_UNSUPPORTED, None)
        return ML.MAV_RESULT_UNSUPPORTED, None

    # -- inputs ----------------------------------------------------------------------------
    def _ack(self, msg: Any, result: int, text: str = "") -> None:
        if text:
            self.conn.mav.statustext_send(ML.MAV_SEVERITY_WARNING, text.encode())
        self.conn.mav.command_ack_send(
            msg.command, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )

    def _handle(self, msg: Any) -> None:
        kind = msg.get_type()
        handler = getattr(self, "_on_" + kind, None)
        if handler is not None:
            handler(msg)

    def _on_COMMAND_LONG(self, m: Any) -> None:
        acc, denied = ML.MAV_RESULT_ACCEPTED, ML.MAV_RESULT_DENIED
        if m.command == ML.MAV_CMD_COMPONENT_ARM_DISARM:
            self.armed = m.param1 == 1.0
            self._ack(m, acc)
        elif m.command == ML.MAV_CMD_DO_SET_MODE:
            if not int(m.param1) & 1 or int(m.param2) not in MODES:
                self._ack(m, denied, f"Mode {int(m.param2)} not supported")
            else:
                self.mode = int(m.param2)
                self._ack(m, acc)
        elif m.command == ML.MAV_CMD_CONDITION_YAW:
            if not 0.0 <= m.param1 <= 360.0 or self.mode != 4:
                self._ack(m, denied, "Heading change refused")
            else:
                self.heading_ref = m.param1
                self._ack(m, acc)
        elif m.command == ML.MAV_CMD_REQUEST_MESSAGE:
            result, reply = self._requested(int(m.param1))
            self._ack(m, result)  # ACK first, then the message (the command protocol)
            if reply is not None:
                self.conn.mav.send(reply)
        elif (
            m.command == ML.MAV_CMD_DO_CHANGE_SPEED and m.param2 == -1.0
            and self.flavour != "ardusub"
        ):  # fmt: skip
            self.rpm_ref = m.param3 / 100.0 * self.max_rpm  # the REMUS SITL's direct-rpm route
            self._ack(m, acc)
        elif m.command == ML.MAV_CMD_DO_CHANGE_SPEED:
            why = "" if m.param2 > 0 or self.flavour == "ardusub" else "Bad speed"
            self._ack(m, acc if m.param2 > 0 else denied, why)
        elif m.command == ML.MAV_CMD_MISSION_START:
            ok = self.armed and bool(self.mission)
            if ok:
                self.mode = 3
            self._ack(m, acc if ok else ML.MAV_RESULT_FAILED, "" if ok else "Cannot start")
        else:
            self._ack(m, ML.MAV_RESULT_UNSUPPORTED, f"Command {m.command} unsupported")

    def _on_COMMAND_INT(self, m: Any) -> None:
        if m.command != ML.MAV_CMD_DO_REPOSITION:
            self._ack(m, ML.MAV_RESULT_UNSUPPORTED, f"Command {m.command} unsupported")
        elif self.mode != 4:  # ArduSub: DENIED outside GUIDED without CHANGE_MODE
            self._ack(m, ML.MAV_RESULT_DENIED, "DO_REPOSITION refused: GUIDED only")
        else:
            self.goto = m
            self._ack(m, ML.MAV_RESULT_ACCEPTED)

    def _guided_only(self, what: str, *, ardusub_mode: int = 4) -> bool:
        if self.flavour == "ardusub":
            return self.mode == ardusub_mode  # ArduSub ignores silently
        if self.mode != 4:
            self.conn.mav.statustext_send(
                ML.MAV_SEVERITY_WARNING, f"{what} ignored in {MODES[self.mode]}".encode()
            )
        return self.mode == 4

    def _on_SET_POSITION_TARGET_GLOBAL_INT(self, m: Any) -> None:
        # ArduSub: with x/y ignored only ALT_HOLD acts on the depth (GUIDED needs a position)
        if not m.type_mask & 4 and self._guided_only("Depth target", ardusub_mode=2):
            self.depth_ref = self.targets["depth"] = -m.alt

    def _on_SET_POSITION_TARGET_LOCAL_NED(self, m: Any) -> None:
        if self.flavour == "ardusub":
            return  # ArduSub: position and velocity both ignored selects no guided target
        if not m.type_mask & 0x800 and self._guided_only("Yaw rate target"):
            self.targets["yaw_rate"] = m.yaw_rate
            self.yaw_rate_ref, self.heading_ref = math.degrees(m.yaw_rate), None

    def _on_SET_ATTITUDE_TARGET(self, m: Any) -> None:
        if self._guided_only("Attitude target"):
            self.targets["q"] = list(m.q)
            w, x, y, z = m.q
            self.pitch_ref = math.degrees(math.asin(2.0 * (w * y - z * x)))

    def _on_PARAM_REQUEST_READ(self, m: Any) -> None:
        name = m.param_id.decode() if isinstance(m.param_id, bytes) else str(m.param_id)
        if name.rstrip("\x00") == "RPM_MAX" and self.rpm_max_param is not None:
            self.conn.mav.param_value_send(b"RPM_MAX", self.rpm_max_param, 9, 1, 0)

    def _on_MISSION_COUNT(self, m: Any) -> None:
        src, kind = (m.get_srcSystem(), m.get_srcComponent()), m.mission_type
        if m.count == 0:
            self.lists[kind] = []
            self.conn.mav.mission_ack_send(*src, ML.MAV_MISSION_ACCEPTED, kind)
            return
        self._upload, self._upload_type = [], kind
        self.conn.mav.mission_request_int_send(*src, 0, kind)

    def _on_MISSION_ITEM_INT(self, m: Any) -> None:
        if self._upload is None:
            return
        self._upload.append(m)
        count = next(x.count for x in reversed(self.received) if x.get_type() == "MISSION_COUNT")
        src = (m.get_srcSystem(), m.get_srcComponent())
        if len(self._upload) < count:
            self.conn.mav.mission_request_int_send(*src, len(self._upload), self._upload_type)
        else:
            self.lists[self._upload_type], self._upload = self._upload, None
            self.conn.mav.mission_ack_send(*src, ML.MAV_MISSION_ACCEPTED, self._upload_type)

    @property
    def mission(self) -> list[Any]:
        """The mission (type 0) uploaded last."""
        return self.lists[0]

    def _on_MISSION_REQUEST_LIST(self, m: Any) -> None:
        kind = m.mission_type
        self.conn.mav.mission_count_send(m.get_srcSystem(), m.get_srcComponent(),
                                         len(self.lists[kind]), kind)  # fmt: skip

    def _on_MISSION_REQUEST_INT(self, m: Any) -> None:
        item = self.lists[m.mission_type][m.seq]
        self.conn.mav.send(item)
