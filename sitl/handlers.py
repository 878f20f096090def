"""Inbound message dispatch: every received message lands here at a step boundary.

Replies go to the link (peer) the request came from, addressed to the sender's ids; state
changes that every client should see (PARAM_VALUE after a set, STATUSTEXT) go to all links.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl import decode
from sitl.commands import Args, handle_command, set_home
from sitl.link import Link
from sitl.parameters import REAL32
from sitl.telemetry_targets import attitude_target

if TYPE_CHECKING:
    from sitl.sim import Sim

log = logging.getLogger(__name__)

MAV_TYPE_GCS = 6
_BROADCAST_MISSION = ("MISSION_CURRENT", "MISSION_ITEM_REACHED", "STATUSTEXT")
FTP_ACK, FTP_NAK = 128, 129
FTP_ERR_UNKNOWN_COMMAND, FTP_ERR_FILE_NOT_FOUND = 7, 10


class Handlers:
    """Message-type -> handler table for one Sim."""

    def __init__(self, sim: Sim) -> None:
        self.sim = sim
        self.failsafe_active = False
        self._clients: dict[tuple[int, int], Link] = {}
        self._table: dict[str, Callable[[Link, Any], None]] = {
            "HEARTBEAT": self._heartbeat,
            "COMMAND_LONG": self._command,
            "COMMAND_INT": self._command,
            "SET_MODE": self._set_mode,
            "SET_POSITION_TARGET_GLOBAL_INT": self._setpoint,
            "SET_POSITION_TARGET_LOCAL_NED": self._setpoint,
            "SET_ATTITUDE_TARGET": self._setpoint,
            "MANUAL_CONTROL": self._manual,
            "PARAM_REQUEST_LIST": self._param_list,
            "PARAM_REQUEST_READ": self._param_read,
            "PARAM_SET": self._param_set,
            "REQUEST_DATA_STREAM": self._data_stream,
            "FILE_TRANSFER_PROTOCOL": self._ftp,
            "TIMESYNC": self._timesync,
            "SET_HOME_POSITION": self._set_home_position,
        }
        for name in ("MISSION_COUNT", "MISSION_ITEM", "MISSION_ITEM_INT", "MISSION_REQUEST",
                     "MISSION_REQUEST_INT", "MISSION_REQUEST_LIST", "MISSION_ACK",
                     "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT"):  # fmt: skip
            self._table[name] = self._mission
        # ATTITUDE_TARGET echoes the accepted pitch setpoint, which only the mode logic holds
        # (the snapshot's pitch is the smoothed reference, for NAV_CONTROLLER_OUTPUT.nav_pitch).
        sim._encoders[83] = lambda sn: attitude_target(
            sn, pitch_setpoint=sim.vehicle.pitch_setpoint
        )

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
            self.sim.statustext(f"{msg.get_type()} rejected: malformed", 4, key=msg.get_type())

    def for_us(self, msg: Any, *, component: bool = True) -> bool:
        """Addressed to this vehicle (or broadcast; component 0 counts as all)."""
        if msg.target_system not in (0, self.sim.sysid):
            return False
        return not component or msg.target_component in (0, self.sim.compid)

    def reject(self, link: Link) -> None:
        """Count a message rejected for its content (bad fields)."""
        link.rejected += 1

    # ----------------------------------------------------------------- handlers
    def _heartbeat(self, link: Link, msg: Any) -> None:
        if msg.type == MAV_TYPE_GCS and msg.get_srcSystem() == int(
            self.sim.params.get("MAV_GCS_SYSID")
        ):
            self.sim.last_gcs_heartbeat_wall = self.sim.wall_now
            self.sim.last_gcs_heartbeat_t = self.sim.t

    def _command(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            handle_command(self.sim, link, msg)

    def _set_mode(self, link: Link, msg: Any) -> None:
        if msg.target_system != self.sim.sysid:
            return
        sim = self.sim
        if not msg.base_mode & 1:
            out_ok, text = False, "SET_MODE: base_mode must have CUSTOM_MODE_ENABLED (1)"
        else:
            out = sim.vehicle.set_mode(msg.custom_mode, sim.s)
            out_ok, text = out.ok, out.text
        result = mavlink.MAV_RESULT_ACCEPTED if out_ok else mavlink.MAV_RESULT_DENIED
        link.send(mavlink.MAVLink_command_ack_message(
            11, result, 0, 0, msg.get_srcSystem(), msg.get_srcComponent()))  # fmt: skip
        sim.recorder.event(sim.t, f"SET_MODE {msg.custom_mode}: {text}")
        if not out_ok:
            sim.statustext(text, 4)

    def _setpoint(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        sim = self.sim
        kind = msg.get_type()
        if kind == "SET_POSITION_TARGET_GLOBAL_INT":
            sp = decode.global_int_setpoint(msg, sim.home.alt_m)
        elif kind == "SET_POSITION_TARGET_LOCAL_NED":
            sp = decode.local_ned_setpoint(msg)
        else:
            sp = decode.attitude_setpoint(msg)
        for note in sim.vehicle.apply_setpoint(sp, sim.s):
            sim.statustext(note, 4, key=note)

    def _manual(self, link: Link, msg: Any) -> None:
        if msg.target != self.sim.sysid:
            return
        inp = decode.manual_control(msg)
        if inp is None:
            self.reject(link)
            self.sim.statustext("MANUAL_CONTROL axis out of range", 4, key="manual-range")
            return
        for note in self.sim.vehicle.manual(inp, self.sim.s):
            self.sim.statustext(note, 4, key=note)

    def _param_value(self, index: int) -> Any:
        p, value = self.sim.params.entry(index)
        return mavlink.MAVLink_param_value_message(
            p.name.encode(), value, p.ptype, len(self.sim.params), index)  # fmt: skip

    def _param_list(self, link: Link, msg: Any) -> None:
        if self.for_us(msg):
            self.sim.params.set_quiet("STAT_BADPKT", self.sim.links.rejected)
            for i in range(len(self.sim.params)):
                link.send(self._param_value(i))

    def _param_read(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        self.sim.params.set_quiet("STAT_BADPKT", self.sim.links.rejected)
        name = _param_name(msg.param_id)
        index = msg.param_index if msg.param_index >= 0 else self.sim.params.index(name)
        if index is None or not 0 <= index < len(self.sim.params):
            self.sim.statustext(f"Unknown parameter {name or msg.param_index}", 4, key=name)
            return
        link.send(self._param_value(index))

    def _param_set(self, link: Link, msg: Any) -> None:
        if not self.for_us(msg):
            return
        sim, name = self.sim, _param_name(msg.param_id)
        index = sim.params.index(name)
        if index is None:
            self.reject(link)
            sim.statustext(f"Unknown parameter {name}", 4, key=name)
            return
        result = sim.params.set(name, float(msg.param_value))
        if result.error is not None:
            self.reject(link)
            sim.statustext(f"Param set refused: {result.error}", 4)
            link.send(self._param_value(index))  # the old value, so the client sees it
            return
        sim.recorder.event(sim.t, f"param {name} = {result.value:g}")
        sim.links.broadcast(self._param_value(index))
        if sim.params.entry(index)[0].ptype != REAL32:
            log.info("param %s = %d", name, int(result.value))

    def _data_stream(self, link: Link, msg: Any) -> None:
        if self.for_us(msg, component=False):
            link.streams.request_data_stream(
                msg.req_stream_id, float(msg.req_message_rate), start=msg.start_stop == 1
            )

    def _mission(self, link: Link, msg: Any) -> None:
        for reply in self.sim.missions.handle(msg, self.sim.wall_now):
            if reply.get_type() in _BROADCAST_MISSION:
                self.sim.links.broadcast(reply)
            else:
                link.send(reply)

    def send_mission(self, reply: Any) -> None:
        """Send a mission-protocol message produced by a timer (to its target's link)."""
        target = (getattr(reply, "target_system", 0), getattr(reply, "target_component", 0))
        link = self._clients.get(target)
        if link is None or reply.get_type() in _BROADCAST_MISSION:
            self.sim.links.broadcast(reply)
        else:
            link.send(reply)

    def _ftp(self, link: Link, msg: Any) -> None:
        """MAVFTP: NAK everything but session resets, so clients fall back at once."""
        if msg.target_system not in (0, self.sim.sysid):
            return
        req = bytes(msg.payload)
        seq, session, opcode = int.from_bytes(req[0:2], "little"), req[2], req[3]
        if opcode == 0:
            return
        reply = bytearray(251)
        reply[0:2] = ((seq + 1) % 65536).to_bytes(2, "little")
        reply[2], reply[5] = session, opcode
        if opcode in (1, 2):  # TerminateSession, ResetSessions
            reply[3] = FTP_ACK
        else:
            reply[3], reply[4] = FTP_NAK, 1
            reply[12] = FTP_ERR_FILE_NOT_FOUND if opcode in (3, 4, 11) else FTP_ERR_UNKNOWN_COMMAND
        link.send(mavlink.MAVLink_file_transfer_protocol_message(
            0, msg.get_srcSystem(), msg.get_srcComponent(), list(reply)))  # fmt: skip

    def _set_home_position(self, link: Link, msg: Any) -> None:
        """SET_HOME_POSITION (deprecated message): as DO_SET_HOME at lat/lon; no ACK."""
        if msg.target_system not in (0, self.sim.sysid):
            return
        p = (0.0, 0.0, 0.0, 0.0, float(msg.latitude), float(msg.longitude), 0.0)
        ack = set_home(self.sim, link, Args(179, p, True))
        if ack.text:
            self.sim.statustext(ack.text, 4)

    def _timesync(self, link: Link, msg: Any) -> None:
        """TIMESYNC request (tc1 = 0): answer with the simulated clock (ns)."""
        if msg.tc1 == 0:
            link.send(mavlink.MAVLink_timesync_message(round(self.sim.t * 1e9), msg.ts1))


def _param_name(raw: Any) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", "replace")
    return str(raw).split("\x00", 1)[0]
