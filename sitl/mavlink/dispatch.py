"""Inbound message dispatch: every received message lands here at a step boundary.

Replies go to the link (peer) the request came from, addressed to the sender's ids; state
changes that every client should see (PARAM_VALUE after a set, STATUSTEXT) go to all links.
The dispatcher holds what it needs and nothing more: the simulation core, the ids, the links,
the parameter table, the mission protocol and the encoders (through ``message_now``).
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.core import Simulation
from sitl.mavlink import decode, ftp, maintenance
from sitl.mavlink.addressing import Ids, is_for_us
from sitl.mavlink.command_types import Args
from sitl.mavlink.commands import handle_command, set_home
from sitl.mavlink.goto import DEPTH_CHANGE_REQUEST, GUIDED_REQUEST, guided_request
from sitl.mavlink.link import Link, LinkSet
from sitl.mavlink.mission_protocol import MISSION_MESSAGES, MissionProtocol
from sitl.mavlink.parameters import REAL32, ParamTable
from sitl.vehicle import Severity

log = logging.getLogger(__name__)
#: Parameters whose sets are not recorded as events: SIM_STEP is the lock-step clock, one set
#: per chunk of simulated time (150 in a paper run), which would bury the events a reader of
#: the recording looks for (the recording's timeline shows where time went).
UNRECORDED_PARAMS = frozenset({"SIM_STEP"})
#: ArduSub's water-sensor bit of SYS_STATUS's sensor sets (its own name, ``MAV_SENSOR_WATER``;
#: MAVLink's common set has no such bit).
SENSOR_WATER = 0x20000000


class Dispatcher:
    """Message-type -> handler table for one vehicle."""

    def __init__(
        self, sim: Simulation, *, ids: Ids, links: LinkSet, params: ParamTable,
        missions: MissionProtocol, message_now: Callable[[int], Any],
        on_gcs_heartbeat: Callable[[], None], flush: Callable[[], None],
        save_params: Callable[[], None] = lambda: None, reboot: Callable[[], None] = lambda: None,
    ) -> None:  # fmt: skip
        self.sim, self.ids, self.links, self.params = sim, ids, links, params
        self.missions, self.message_now = missions, message_now
        self._on_gcs_heartbeat = on_gcs_heartbeat
        #: Keep the parameter file current; restart the vehicle in place (command 246).
        self.save_params, self.reboot = save_params, reboot
        #: Sends the core's pending events now (a refusal's reason before the echo).
        self._flush = flush
        self._mission_version = missions.version
        self._fence_version = missions.fence_version
        #: Wall time of the message being handled (the mission protocol's retry timers).
        self.wall_now = 0.0
        self._clients: dict[tuple[int, int], Link] = {}
        self._table: dict[str, Callable[[Link, Any], None]] = {
            "HEARTBEAT": self._heartbeat,
            "SYS_STATUS": self._sys_status,
            "COMMAND_LONG": self._command,
            "COMMAND_INT": self._command,
            "SET_MODE": self._set_mode,
            "SET_POSITION_TARGET_GLOBAL_INT": self._setpoint,
            "SET_POSITION_TARGET_LOCAL_NED": self._setpoint,
            "SET_ATTITUDE_TARGET": self._setpoint,
            "MANUAL_CONTROL": self._manual,
            "RC_CHANNELS_OVERRIDE": self._rc_override,
            "PARAM_REQUEST_LIST": self._param_list,
            "PARAM_REQUEST_READ": self._param_read,
            "PARAM_SET": self._param_set,
            "REQUEST_DATA_STREAM": self._data_stream,
            "FILE_TRANSFER_PROTOCOL": self._ftp,
            "TIMESYNC": self._timesync,
            "SET_HOME_POSITION": self._set_home_position,
            "SET_GPS_GLOBAL_ORIGIN": self._set_origin,
            "MISSION_SET_CURRENT": self._mission_set_current,
            "LOG_REQUEST_LIST": self._log_list,
            "LOG_REQUEST_DATA": self._log_data,
        }
        for name in MISSION_MESSAGES:
            self._table[name] = self._mission

    def handle(self, link: Link, msg: Any) -> None:
        """Dispatch one message (unknown types are ignored, as ArduPilot does)."""
        self._clients[(msg.get_srcSystem(), msg.get_srcComponent())] = link
        handler = self._table.get(msg.get_type())
        if handler is None:
            return
        try:
            handler(link, msg)
        except Exception:  # a bad packet must never stop the vehicle
            log.exception("handling %s from %s failed", msg.get_type(), link.name)
            self.reject(link)
            self.sim.notify(f"{msg.get_type()} rejected: malformed", Severity.WARNING,
                            key=msg.get_type())  # fmt: skip

    def for_us(self, msg: Any, *, component: bool = True) -> bool:
        """Addressed to this vehicle (or broadcast; component 0 counts as all)."""
        return is_for_us(msg, self.ids, component=component)

    def reject(self, link: Link) -> None:
        """Count a message rejected for its content (bad fields)."""
        link.rejected += 1

    # ----------------------------------------------------------------- handlers
    def _heartbeat(self, link: Link, msg: Any) -> None:
        is_gcs = msg.type == mavlink.MAV_TYPE_GCS
        if is_gcs and msg.get_srcSystem() == int(self.params.get("MAV_GCS_SYSID")):
            self._on_gcs_heartbeat()

    def _command(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            handle_command(self, link, msg)

    def _set_mode(self, link: Link, msg: Any) -> None:
        if msg.target_system != self.ids.sysid:
            return
        sim = self.sim
        if not msg.base_mode & mavlink.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            out_ok, text = False, "SET_MODE: base_mode must have CUSTOM_MODE_ENABLED (1)"
        else:
            out = sim.set_mode(msg.custom_mode)
            out_ok, text = out.ok, out.text
        result = mavlink.MAV_RESULT_ACCEPTED if out_ok else mavlink.MAV_RESULT_DENIED
        link.send(mavlink.MAVLink_command_ack_message(
            11, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))  # fmt: skip
        sim.recorder.event(sim.t, f"SET_MODE {msg.custom_mode}: {text}")
        if not out_ok:
            sim.notify(text, Severity.WARNING)

    def _sys_status(self, link: Link, msg: Any) -> None:
        """Another system's SYS_STATUS: a leak detector in its own enclosure, as ArduSub takes it.

        Its water sensor (``SENSOR_WATER``) enabled and unhealthy is a leak report, from
        whoever sends it (ArduSub checks no sysid).
        """
        water = SENSOR_WATER
        if msg.onboard_control_sensors_enabled & water and not (
            msg.onboard_control_sensors_health & water
        ):  # fmt: skip
            self.sim.report_leak()

    def _setpoint(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        sim = self.sim
        kind = msg.get_type()
        if kind == "SET_POSITION_TARGET_GLOBAL_INT":
            sp = decode.global_int_setpoint(msg, sim.home.alt_m, origin=sim.origin)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            sp = decode.local_ned_setpoint(msg)
        else:
            sp = decode.attitude_setpoint(msg)
        sim.apply_setpoint(sp)

    def _from_pilot(self, msg: Any) -> bool:
        """Whether pilot input comes from the ground station (MAV_GCS_SYSID), as ArduSub needs.

        It then counts as that station's heartbeat for the GCS failsafe.
        """
        gcs, sender = int(self.params.get("MAV_GCS_SYSID")), msg.get_srcSystem()
        if sender != gcs:
            self.sim.notify(f"{msg.get_type()} from sysid {sender} ignored: MAV_GCS_SYSID is "
                            f"{gcs}", Severity.WARNING, key=f"pilot-{sender}")  # fmt: skip
            return False
        self._on_gcs_heartbeat()
        return True

    def _manual(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg) or not self._from_pilot(msg):
            return
        inp = decode.manual_control(msg)
        if inp is None:
            self.reject(link)
            self.sim.notify("MANUAL_CONTROL axis out of range", Severity.WARNING,
                            key="manual-range")  # fmt: skip
            return
        self.sim.manual(inp)

    def _rc_override(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg) or not self._from_pilot(msg):
            return
        channels, notes = decode.rc_channels_override(msg)
        if notes:
            self.reject(link)
            text = "RC_CHANNELS_OVERRIDE: " + "; ".join(notes)
            self.sim.notify(text, Severity.WARNING, key="rc-range")
        self.sim.rc_override(channels)

    def _param_value(self, index: int) -> Any:
        p, value = self.params.entry(index)
        return mavlink.MAVLink_param_value_message(
            p.name.encode(), value, p.ptype, len(self.params), index)  # fmt: skip

    def _param_list(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            for i in range(len(self.params)):
                link.send(self._param_value(i))

    def _param_read(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        name = _param_name(msg.param_id)
        index = msg.param_index if msg.param_index >= 0 else self.params.index(name)
        if index is None or not 0 <= index < len(self.params):
            self.sim.notify(f"Unknown parameter {name or msg.param_index}", Severity.WARNING,
                            key=name)  # fmt: skip
            return
        link.send(self._param_value(index))

    def _param_set(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        sim, params, name = self.sim, self.params, _param_name(msg.param_id)
        index = params.index(name)
        if index is None:
            self.reject(link)
            sim.notify(f"Unknown parameter {name}", Severity.WARNING, key=name)
            return
        result = params.set(name, float(msg.param_value))
        if result.error is not None:
            self.reject(link)
            sim.notify(f"Param set refused: {result.error}", Severity.WARNING)
            self._flush()  # the reason first: a client waiting for the echo then has it
            link.send(self._param_value(index))  # the old value, so the client sees it
            return
        if name not in UNRECORDED_PARAMS:
            sim.recorder.event(sim.t, f"param {name} = {result.value:g}")
        self.links.broadcast(self._param_value(index))
        if params.entry(index)[0].persist:
            self.save_params()
        if params.entry(index)[0].ptype != REAL32:
            log.info("param %s = %d", name, int(result.value))

    def _data_stream(self, link: Link, msg: Any) -> None:
        if self.for_us(msg, component=False):
            link.streams.request_data_stream(
                msg.req_stream_id, float(msg.req_message_rate), start=msg.start_stop == 1
            )

    def _mission(self, link: Link, msg: Any) -> None:
        kind = msg.get_type()
        if kind in ("MISSION_ITEM", "MISSION_ITEM_INT") and msg.current in (
            GUIDED_REQUEST, DEPTH_CHANGE_REQUEST
        ):  # fmt: skip
            self._guided(link, msg)
            return
        for reply in self.missions.handle(msg, self.wall_now):
            link.send(reply)
        self._mission_changed()

    def _guided(self, link: Link, msg: Any) -> None:
        """MAVProxy's ``guided``: a goto (current 2) or a depth change (3); one MISSION_ACK."""
        if not self.for_us(msg):
            return
        if getattr(msg, "mission_type", 0) != 0:
            result, why = mavlink.MAV_MISSION_UNSUPPORTED, "Guided request: mission type 0 only"
        else:
            result, why = guided_request(self, msg)
        if why:
            self.reject(link)
            self.sim.notify(why, Severity.WARNING)
            self._flush()
        link.send(mavlink.MAVLink_mission_ack_message(
            msg.get_srcSystem(), msg.get_srcComponent(), result, 0))  # fmt: skip

    def _log_list(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            link.send(maintenance.log_entry_none())

    def _log_data(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            link.send(maintenance.log_data_end(msg.id, msg.ofs))

    def _mission_set_current(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            out = self.sim.set_mission_current(msg.seq)
            if not out.ok:
                self.sim.notify(out.text, Severity.WARNING)

    def poll_missions(self, wall_now: float) -> None:
        """Run the mission protocol's timers (retries, timeouts; wall time: a remote peer)."""
        for reply in self.missions.poll(wall_now):
            target = (getattr(reply, "target_system", 0), getattr(reply, "target_component", 0))
            link = self._clients.get(target)
            if link is None:
                self.links.broadcast(reply)
            else:
                link.send(reply)
        self._mission_changed()

    def _mission_changed(self) -> None:
        """Texts for the operator, and a completed upload handed to the simulation."""
        for severity, text in self.missions.take_texts():
            self.sim.notify(text, severity)
        if self.missions.version != self._mission_version:  # an upload or a partial write
            self._mission_version = self.missions.version
            self.sim.set_mission(self.missions.items)
        if self.missions.fence_version != self._fence_version:
            self._fence_version = self.missions.fence_version
            self.sim.set_fence(self.missions.fence)

    def _ftp(self, link: Link, msg: Any) -> None:
        """MAVFTP: NAK everything but session resets, so clients fall back at once."""
        if self.for_us(msg, component=False):
            reply = ftp.nak(msg)
            if reply is not None:
                link.send(reply)

    def _set_home_position(self, link: Link, msg: Any) -> None:
        """SET_HOME_POSITION (deprecated message): as DO_SET_HOME at lat/lon; no ACK."""
        if not self.for_us(msg, component=False):
            return
        p = (0.0, 0.0, 0.0, 0.0, float(msg.latitude), float(msg.longitude), 0.0)
        ack = set_home(self, link, Args(mavlink.MAV_CMD_DO_SET_HOME, p, True))
        if ack.result != mavlink.MAV_RESULT_ACCEPTED:
            self.sim.notify(ack.text, Severity.WARNING)

    def _set_origin(self, link: Link, msg: Any) -> None:
        """SET_GPS_GLOBAL_ORIGIN: answered with GPS_GLOBAL_ORIGIN, the origin in force.

        The NED origin is fixed at start (``--home``): the plant's state, the mission, the
        seafloor and the navigation are all measured from it. The same origin is accepted;
        another is refused with a STATUSTEXT. Either way the answer tells the client the one
        its local frame is in (ArduPilot sends GPS_GLOBAL_ORIGIN when its origin is set).
        """
        if not self.for_us(msg, component=False):
            return
        origin = self.message_now(mavlink.MAVLINK_MSG_ID_GPS_GLOBAL_ORIGIN)
        if (msg.latitude, msg.longitude) != (origin.latitude, origin.longitude):
            o = self.sim.origin
            self.sim.notify(f"SET_GPS_GLOBAL_ORIGIN refused: the origin is fixed at start "
                            f"({o.lat_deg:.7f}, {o.lon_deg:.7f}; --home)", Severity.WARNING,
                            key="set-origin")  # fmt: skip
            self._flush()
        self.links.broadcast(origin)

    def _timesync(self, link: Link, msg: Any) -> None:
        """TIMESYNC request (tc1 = 0): answer with the simulated clock (ns)."""
        if msg.tc1 == 0:
            link.send(mavlink.MAVLink_timesync_message(round(self.sim.t * 1e9), msg.ts1))


def _param_name(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0]
