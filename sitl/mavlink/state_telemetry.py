"""The compiled framer of the default streams (``sitl.mavlink.state_frames``), for links.

``SLOT_IDS`` are the messages it frames (plan row i = ``mask`` bit i): the state-derived ones
(``sitl.mavlink.state_values``) and the status ones (``sitl.mavlink.status_values``); ``BITS``
maps their ids to bits; ``framed_bits`` says which of them a vehicle frames compiled (in an
ocean the depth sensor, the GPS receiver, the EKF report and the navigation's named values
are the ocean's, read in Python). ``PLAN`` is built once from pymavlink's message classes,
the one definition of the wire formats. ``StateFramer`` holds the buffers and turns steps'
inputs (``inputs``, with ``status_inputs`` where a status message is due), each with a link's
mask, and the link's sequence number and ids into each step's frames, one compiled call for a
block of steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import N_STATE
from sitl.mavlink import state_frames as sf
from sitl.mavlink import status_values as su
from sitl.mavlink.framing import NO_DEFAULT, constructor_defaults, message_class
from sitl.mavlink.nav_telemetry import dvl_present, estimated_current, unhealthy_sensors
from sitl.mavlink.pilot_telemetry import rc_padded
from sitl.mavlink.snapshot import Snapshot
from sitl.mavlink.state_values import servo_functions_of

#: The messages the compiled framer gives, in plan-row order (``state_frames.S_*``).
SLOT_IDS = (
    mavlink.MAVLINK_MSG_ID_ATTITUDE,
    mavlink.MAVLINK_MSG_ID_AHRS2,
    mavlink.MAVLINK_MSG_ID_VFR_HUD,
    mavlink.MAVLINK_MSG_ID_GLOBAL_POSITION_INT,
    mavlink.MAVLINK_MSG_ID_LOCAL_POSITION_NED,
    mavlink.MAVLINK_MSG_ID_SYSTEM_TIME,
    mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE,
    mavlink.MAVLINK_MSG_ID_RPM,
    mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2,
    mavlink.MAVLINK_MSG_ID_RAW_IMU,
    mavlink.MAVLINK_MSG_ID_SCALED_IMU2,
    mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW,
    mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
    mavlink.MAVLINK_MSG_ID_SIMSTATE,
    mavlink.MAVLINK_MSG_ID_HEARTBEAT,
    mavlink.MAVLINK_MSG_ID_SYS_STATUS,
    mavlink.MAVLINK_MSG_ID_MISSION_CURRENT,
    mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
    mavlink.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
    mavlink.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT,
    mavlink.MAVLINK_MSG_ID_ATTITUDE_TARGET,
    mavlink.MAVLINK_MSG_ID_RC_CHANNELS,
    mavlink.MAVLINK_MSG_ID_BATTERY_STATUS,
    mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT,
)
#: Message id -> its ``mask`` bit.
BITS = {m: 1 << i for i, m in enumerate(SLOT_IDS)}
#: The ``mask`` of every slot.
ALL = (1 << len(SLOT_IDS)) - 1
#: The ``mask`` of the status messages: a step framing any of them needs ``status_inputs``.
STATUS_MASK = ALL & ~((1 << sf.S_HEARTBEAT) - 1)
#: Messages whose values an ocean gives (its depth sensor, its GPS receiver, its navigation's
#: report and named values): framed in Python there (``sitl.mavlink.nav_telemetry``).
OCEAN_IDS = frozenset({mavlink.MAVLINK_MSG_ID_SCALED_PRESSURE2, mavlink.MAVLINK_MSG_ID_GPS_RAW_INT,
                       mavlink.MAVLINK_MSG_ID_EKF_STATUS_REPORT,
                       mavlink.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT})  # fmt: skip
#: The status vector of a step that frames no status message (never read).
NO_STATUS = np.zeros(su.N_STATUS)
NO_STATUS.flags.writeable = False
_TYPE_CODES = {
    "uint8_t": sf.T_U8, "int8_t": sf.T_I8, "uint16_t": sf.T_U16, "int16_t": sf.T_I16,
    "uint32_t": sf.T_U32, "int32_t": sf.T_I32, "uint64_t": sf.T_U64, "int64_t": sf.T_I64,
    "float": sf.T_F32, "double": sf.T_F64,
}  # fmt: skip


def plan_row(msgid: int) -> np.ndarray:
    """One message's plan row (``state_frames`` docstring) from its pymavlink class.

    Arrays are flattened, element by element, as pymavlink's ``pack`` flattens them; a
    ``char`` array is its bytes (``uint8_t``, zero-padded).

    Raises:
        ValueError: The message has more fields than a row holds (arrays flattened), or an
            extension field whose default is not 0 (the kernel leaves those at 0).
    """
    cls = message_class(msgid)
    names = list(cls.fieldnames)
    types = dict(zip(names, cls.fieldtypes, strict=True))
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
    start: dict[str, int] = {}  # a field's first index among the flattened values
    n = 0
    for f in names:
        start[f] = n
        n += max(lengths[f], 1)
    if n > sf.MAX_FIELDS:
        raise ValueError(f"{cls.msgname}: {n} fields flattened, a row holds {sf.MAX_FIELDS}")
    for d in constructor_defaults(cls):
        if d is not NO_DEFAULT and any(v != 0 for v in (d if isinstance(d, tuple | list)
                                                        else (d,))):  # fmt: skip
            raise ValueError(f"{cls.msgname}: an extension field's default is not 0")
    row = np.zeros(sf.PLAN_WIDTH, dtype=np.int64)
    row[sf.P_MSGID], row[sf.P_CRC_EXTRA], row[sf.P_N] = msgid, cls.crc_extra, n
    j = 0
    for f in cls.ordered_fieldnames:
        code = _TYPE_CODES["uint8_t" if types[f] == "char" else types[f]]
        for e in range(max(lengths[f], 1)):
            row[sf.P_TYPE + j], row[sf.P_INDEX + j] = code, start[f] + e
            j += 1
    return row


#: Every slot's plan row (read-only: the same array every call).
PLAN = np.stack([plan_row(m) for m in SLOT_IDS])
PLAN.flags.writeable = False


def framed_bits(sim: Any, bits: dict[int, int] | None = None) -> dict[int, int]:
    """The messages (id -> bit) a simulation's vehicle frames compiled.

    ``bits`` (default ``BITS``) without an ocean, less ``OCEAN_IDS`` in one.
    """
    bits = BITS if bits is None else bits
    return {m: b for m, b in bits.items() if sim.ocean_run is None or m not in OCEAN_IDS}


def servo_outputs(functions: Sequence[int]) -> np.ndarray:
    """SERVO1..8_FUNCTION as ``state_frames`` takes them: int64, 8 entries (padded with 0)."""
    return np.array(servo_functions_of(functions), dtype=np.int64)


def inputs(
    sim: Any, time_boot_ms: int, unix_usec: int, servo: np.ndarray,
    status: np.ndarray = NO_STATUS,
) -> tuple[Any, ...]:  # fmt: skip
    """One step's inputs for the compiled framer, now (``StateFramer`` packs them in rows).

    The state the vehicle knows and, in an ocean, the true state (copies: a block of steps
    may frame them later, ``MavlinkVehicle.step``); the clocks; the actuator command; home's
    altitude; the plant's figures; the GPS's surface depth; the NED origin; the estimated
    current (``nav_telemetry``); SERVO1..8_FUNCTION (``servo_outputs``, not copied: give a
    new array when they change); the plant's coefficients (the IMU); the status vector
    (``status_inputs``: needed where a status message is in the mask).
    """
    cur_n, cur_e = estimated_current(sim)
    o, p = sim.origin, sim.model.params
    x = sim.measurement.copy()
    s = x if sim.ocean_run is None else sim.s.copy()  # without an ocean x is the truth
    ds, dr, n = sim.command_values
    return (x, s, time_boot_ms, unix_usec, ds, dr, n, float(sim.home.alt_m), float(p.fin_max),
            float(p.max_rpm), p.rho * p.g, float(p.g), float(sim.settings.surface_depth_m),
            float(o.lat_deg), float(o.lon_deg), cur_n, cur_e, servo,
            sim.model.coeffs, status)  # fmt: skip


def _slots(*ids: int) -> int:
    mask = 0
    for m in ids:
        mask |= BITS[m]
    return mask


_ID = mavlink
#: The status messages that read each part of the status vector (``status_inputs``).
TARGET_SLOTS = _slots(_ID.MAVLINK_MSG_ID_NAV_CONTROLLER_OUTPUT,
                      _ID.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED,
                      _ID.MAVLINK_MSG_ID_POSITION_TARGET_GLOBAL_INT,
                      _ID.MAVLINK_MSG_ID_ATTITUDE_TARGET)  # fmt: skip
BATTERY_SLOTS = _slots(_ID.MAVLINK_MSG_ID_SYS_STATUS, _ID.MAVLINK_MSG_ID_BATTERY_STATUS)
SENSOR_SLOTS = _slots(_ID.MAVLINK_MSG_ID_SYS_STATUS)
MISSION_SLOTS = _slots(_ID.MAVLINK_MSG_ID_MISSION_CURRENT)
NAMED_SLOTS = _slots(_ID.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT)
RC_SLOTS = _slots(_ID.MAVLINK_MSG_ID_RC_CHANNELS)
#: The status vector before a snapshot fills it: nothing there (no AUTO target, no battery).
_EMPTY = [0.0] * su.N_STATUS
_EMPTY[su.U_AUTO_LAT] = _EMPTY[su.U_AUTO_LON] = _EMPTY[su.U_B_LEFT_S] = math.nan


def status_inputs(sn: Snapshot, mask: int = STATUS_MASK) -> np.ndarray:
    """The status vector (``status_values.U_*``) of a snapshot: what the status messages read.

    Only the parts the messages of ``mask`` read are filled (and read from the snapshot):
    the mode, arming and failsafe always; the rest 0 where no message of ``mask`` reads it.
    """
    nan, opt = math.nan, su.nan_if_none
    u = _EMPTY.copy()
    u[su.U_MODE : su.U_FAILSAFE + 1] = (sn.mode, sn.armed, sn.failsafe)
    if mask & TARGET_SLOTS:
        t, a = sn.targets, sn.auto
        u[su.U_T_DEPTH : su.U_T_RPM + 1] = (opt(t.depth), opt(t.pitch), opt(t.pitch_setpoint),
                                           opt(t.heading), opt(t.yaw_rate), opt(t.speed),
                                           t.rpm)  # fmt: skip
        if a is not None:
            lat: float = nan if a.lat_e7 is None or a.lon_e7 is None else a.lat_e7
            lon: float = nan if a.lat_e7 is None or a.lon_e7 is None else a.lon_e7
            u[su.U_AUTO : su.U_AUTO_XTRACK + 1] = (1.0, lat, lon, a.target_bearing, a.wp_dist,
                                                   a.cross_track)  # fmt: skip
    if mask & MISSION_SLOTS:
        m = sn.mission
        u[su.U_M_SEQ : su.U_M_COMPLETE + 1] = (m.seq, m.total, m.is_active, m.is_complete)
    if mask & BATTERY_SLOTS and (b := sn.battery) is not None:
        u[su.U_B : su.U_B_EMPTY + 1] = (1.0, b.voltage_v, b.current_a, b.used_mah, b.used_wh,
                                        b.remaining, opt(b.time_remaining_s), b.level,
                                        b.is_empty)  # fmt: skip
    if mask & SENSOR_SLOTS:
        f, nav = sn.fence, sn.nav
        if f is not None:
            u[su.U_F_ON : su.U_F_BREACHED + 1] = (f.on, f.breached)
        if nav is not None:
            u[su.U_NAV_DVL : su.U_NAV_BAD + 1] = (dvl_present(nav), unhealthy_sensors(nav))
    if mask & NAMED_SLOTS:
        p = sn.pilot
        if p is not None:
            u[su.U_P : su.U_P_ROLL_PITCH + 1] = (1.0, p.gain, p.input_hold, p.roll_pitch)
        u[su.U_RTF] = sn.rtf
    if mask & RC_SLOTS:
        u[su.U_RC_N : su.N_STATUS] = (len(sn.rc), *rc_padded(sn.rc))
    return np.array(u, dtype=np.float64)


#: Steps ``StateFramer.frames_of`` frames in one compiled call (more: several calls).
MAX_ROWS = 128


class StateFramer:
    """Frames the compiled messages of steps for each link (buffers reused, one call a batch)."""

    def __init__(self, rows: int = MAX_ROWS) -> None:
        self._rows = rows
        self._out = np.zeros(rows * sf.MAX_OUTPUT_BYTES, dtype=np.uint8)
        self._count = np.zeros(1, dtype=np.int64)
        self._masks = np.zeros(rows, dtype=np.int64)
        self._x = np.zeros((rows, N_STATE))
        self._s = np.zeros((rows, N_STATE))
        self._v = np.zeros((rows, sf.N_V))
        self._u = np.zeros((rows, su.N_STATUS))
        self._ends = np.zeros(rows, dtype=np.int64)
        self.count = 0

    def frames(self, mask: int, step_inputs: tuple[Any, ...], seq: int, sysid: int,
               compid: int) -> bytes:  # fmt: skip
        """The frames of ``mask``'s messages, joined, the first with sequence number seq.

        A message the vehicle cannot send now is left out (``state_frames``): ``count`` says
        how many frames, so how many sequence numbers, the call took.
        """
        return b"".join(self.frames_of([(mask, step_inputs)], seq, sysid, compid))

    def frames_of(self, steps: Sequence[tuple[int, tuple[Any, ...]]], seq: int, sysid: int,
                  compid: int) -> list[bytes]:  # fmt: skip
        """Each step's frames, in order: (mask, ``inputs``) each; ``count`` frames in all.

        One compiled call for up to ``MAX_ROWS`` steps of one SERVOn_FUNCTION array and one
        plant (a block of steps: ``MavlinkVehicle``'s telemetry). A step's frames stay one
        piece (``Link`` fills datagrams with whole pieces, ``framing.batches``).
        """
        out: list[bytes] = []
        total, start = 0, 0
        while start < len(steps):
            servo, coeffs = steps[start][1][17], steps[start][1][18]
            r = 0
            while r < self._rows and start + r < len(steps):
                mask, inp = steps[start + r]
                if inp[17] is not servo or inp[18] is not coeffs:
                    break  # a call frames one set of outputs and one plant
                self._masks[r] = mask
                self._x[r] = inp[0]
                self._s[r] = inp[1]
                self._v[r] = inp[2:17]
                if inp[19] is not NO_STATUS:
                    self._u[r] = inp[19]
                r += 1
            n = sf.state_frames(self._out, self._masks, r, self._x, self._s, self._v, self._u,
                                servo, coeffs, (seq + total) & 0xFF, sysid, compid, PLAN,
                                self._count, self._ends)  # fmt: skip
            data, a = self._out[:n].tobytes(), 0
            for b in self._ends[:r].tolist():
                out.append(data[a:b])
                a = b
            total += int(self._count[0])
            start += r
        self.count = total
        return out

    def kept(
        self, keep: Any, n: int, cohorts: tuple[np.ndarray, np.ndarray], v: np.ndarray,
        u: np.ndarray, *, live_pitch: bool, dt: float, unix0_us: float, servo: np.ndarray,
        coeffs: np.ndarray, seq: int, sysid: int, compid: int,
    ) -> list[bytes]:  # fmt: skip
        """The frames of the first n steps a block kept (``sitl.core.KeptSteps``), per step.

        ``cohorts``: a link's (intervals, slot masks) (``state_frames.kept_frames``, which
        says what ``v``, ``u`` and the rest are); a part per step that frames anything, in
        order, ``count`` frames in all.
        """
        if n > self._rows:
            raise ValueError(f"{n} kept steps, this framer frames {self._rows} at a time")
        end = sf.kept_frames(self._out, keep.data, n, keep.k0, cohorts[0], cohorts[1], v, u,
                             keep.q, keep.ticks, int(keep.armed), int(live_pitch), dt,
                             unix0_us, servo, coeffs, seq, sysid, compid, PLAN, self._count,
                             self._ends)  # fmt: skip
        data = self._out[:end].tobytes()
        parts: list[bytes] = []
        a = 0
        for b in self._ends[:n].tolist():
            if b > a:
                parts.append(data[a:b])
                a = b
        self.count = int(self._count[0])
        return parts
