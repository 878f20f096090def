"""sitl/mavlink/state_frames.py: compiled frames are the Python encoders' frames, byte for byte."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from fastcrc.crc16 import mcrf4xx
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from autopilot.state import I_DR, I_DS, I_N, I_PHI, I_PSI, I_THETA, I_X, I_Y, I_Z
from sitl.core import Targets
from sitl.core.imu import imu_sample, sensed_imu
from sitl.geo import Home, lat_lon_e7
from sitl.mavlink import state_frames as sf
from sitl.mavlink import state_values as sv
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.framing import frame
from sitl.mavlink.snapshot import (
    AutoTarget,
    BatteryView,
    FenceView,
    MissionStatus,
    PilotView,
    Snapshot,
)
from sitl.mavlink.state_telemetry import (
    BITS,
    NO_STATUS,
    PLAN,
    SLOT_IDS,
    STATUS_MASK,
    StateFramer,
    status_inputs,
)
from sitl.plant import load_vehicle

MODEL = load_vehicle()
#: The state-derived slots (the status ones need a status vector: below).
STATE_ALL = (1 << sf.S_HEARTBEAT) - 1
P = MODEL.params
#: SERVO1..8_FUNCTION drawn from what an output can carry.
FUNCTIONS = np.array([0, 19, 21, 33, 70])


def _python_values(slot: int, x: list[float], s: np.ndarray, args: tuple) -> tuple | None:
    """A message's values the way the Python encoders get them (lists, sitl.geo, no kernel)."""
    (tb, unix_usec, ds, dr, rpm_command, alt, fin_max, rpm_max, rho_g, _, surface, lat0, lon0,
     cn, ce, functions, _) = args  # fmt: skip
    vn, ve, vd = sv.with_current(sv.ned_velocity(x), cn, ce)
    lat, lon = lat_lon_e7(x[I_X], x[I_Y], origin=Home(lat_deg=lat0, lon_deg=lon0))
    ideal = imu_sample(MODEL, s)
    imu = None if ideal is None else sensed_imu(ideal, np.array(x))
    units = None if imu is None else sv.imu_units(imu.accel, imu.gyro, imu.mag)
    t_lat, t_lon = lat_lon_e7(s[I_X], s[I_Y], origin=Home(lat_deg=lat0, lon_deg=lon0))
    return (
        sv.attitude_values(tb, x),
        sv.ahrs2_values(x, alt, lat, lon),
        sv.vfr_hud_values(x, vn, ve, vd, alt, rpm_max),
        sv.global_position_int_values(tb, x, vn, ve, vd, alt, lat, lon),
        sv.local_position_ned_values(tb, x, vn, ve, vd),
        sv.system_time_values(unix_usec, tb),
        sv.scaled_pressure_values(tb),
        sv.rpm_values(x, rpm_command),
        sv.scaled_pressure2_values(tb, x[I_Z], rho_g),
        None if units is None else sv.raw_imu_values(tb, units),
        None if units is None else sv.scaled_imu2_values(tb, units),
        sv.servo_output_raw_values(
            tb, ds, dr, rpm_command, fin_max, rpm_max, tuple(int(f) for f in functions)
        ),
        sv.gps_raw_int_values(tb, x, vn, ve, alt, lat, lon, surface),
        None if ideal is None else sv.simstate_values(s.tolist(), ideal.accel, t_lat, t_lon),
    )[slot]


def _python_frames(mask: int, x: np.ndarray, s: np.ndarray, args: tuple, seq: int,
                   sysid: int, compid: int) -> bytes:  # fmt: skip
    """What the Python framer frames of the messages in ``mask`` (consecutive sequence numbers)."""
    out = b""
    for slot, msgid in enumerate(SLOT_IDS):
        if mask >> slot & 1:
            values = _python_values(slot, x.tolist(), s, args)
            if values is not None:
                out += frame(msgid, values, seq, sysid, compid)
                seq = (seq + 1) % 256
    return out


def _case(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, tuple]:
    """A random state the vehicle knows, the truth near it, and the framer's other inputs."""
    x = rng.normal(0.0, 1.0, 15)
    x[I_PHI : I_PSI + 1] = rng.uniform(-1.4, 1.4, 3)
    x[I_PSI] *= 5.0  # yaw well past +-pi
    x[I_X : I_Y + 1] = rng.uniform(-5000.0, 5000.0, 2)
    x[I_Z] = rng.uniform(-2.0, 100.0)  # depth, above the surface too
    x[I_DS : I_DR + 1] = rng.uniform(-0.6, 0.6, 2)  # fins, past their travel too
    x[I_N] = rng.uniform(-1600.0, 1600.0)  # propeller rpm, astern too
    s = x + rng.normal(0.0, 0.05, 15) if rng.random() < 0.5 else x  # an ocean's estimate or not
    cur = (float(c) for c in rng.normal(0.0, 0.5, 2))
    tb = int(rng.integers(0, 2**32))
    unix_usec = int(rng.integers(1_600_000_000, 2_000_000_000)) * 1_000_000 + tb * 1000
    args = (tb, unix_usec, *(float(v) for v in rng.uniform(-0.5, 0.5, 2)),
            float(rng.uniform(-1600.0, 1600.0)), float(rng.uniform(-10.0, 10.0)), P.fin_max,
            float(rng.uniform(500.0, 2000.0)), P.rho * P.g, P.g, float(rng.uniform(0.0, 2.0)),
            float(rng.uniform(-80.0, 80.0)), float(rng.uniform(-179.0, 179.0)), *cur,
            rng.choice(FUNCTIONS, 8), MODEL.coeffs)  # fmt: skip
    return x, s, args


def test_frames_equal_the_python_encoders_framed_on_random_states():
    rng = np.random.default_rng(np.random.SeedSequence(2026))
    framer = StateFramer()
    for case in range(400):
        x, s, args = _case(rng)
        mask = int(rng.integers(1, STATE_ALL + 1))
        seq, sysid, compid = int(rng.integers(0, 256)), int(rng.integers(1, 256)), 1
        got = framer.frames(mask, (x, s, *args, NO_STATUS), seq, sysid, compid)
        want = _python_frames(mask, x, s, args, seq, sysid, compid)
        assert got == want, f"want {want.hex()} got {got.hex()} at case {case} (mask {mask})"


def test_frames_parse_with_valid_crcs_in_order_with_consecutive_sequence_numbers():
    x, s, args = _case(np.random.default_rng(np.random.SeedSequence(7)))
    data = StateFramer().frames(STATE_ALL, (x, s, *args, NO_STATUS), 254, 3, 1)
    msgs = mavlink.MAVLink(None).parse_buffer(data) or []
    got = [(m.get_msgId(), m.get_seq(), m.get_srcSystem()) for m in msgs]
    want = [(m, (254 + i) % 256, 3) for i, m in enumerate(SLOT_IDS[: sf.S_HEARTBEAT])]
    assert got == want, f"want {want} got {got}"
    att = msgs[0]
    assert math.isclose(att.yaw, math.remainder(x[I_PSI], 2 * math.pi), abs_tol=1e-6), (
        f"want yaw wrapped to +-pi ({math.remainder(x[I_PSI], 2 * math.pi):.6f}) got {att.yaw:.6f}"
    )


def test_an_all_zero_payload_is_trimmed_to_one_byte_as_mavlink_2_does():
    x = np.zeros(15)
    _, _, args = _case(np.random.default_rng(np.random.SeedSequence(8)))
    args = (0, 0, *args[2:])
    got = StateFramer().frames(1 << sf.S_ATTITUDE, (x, x, *args, NO_STATUS), 0, 1, 1)
    want = frame(mavlink.MAVLINK_MSG_ID_ATTITUDE, (0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0), 0, 1, 1)
    assert got == want, f"want {want.hex()} got {got.hex()}"
    assert got[1] == 1, f"want a payload of 1 byte got {got[1]}"


def test_x25_crc_is_mavlinks_crc_with_the_extra_byte():
    rng = np.random.default_rng(np.random.SeedSequence(3))
    for n in (0, 1, 17, 255):
        buf = rng.integers(0, 256, n + 4).astype(np.uint8)
        extra = int(rng.integers(0, 256))
        want = mcrf4xx(bytes(buf[2 : 2 + n]) + bytes((extra,)))
        got = sf.x25_crc(buf, 2, 2 + n, extra)
        assert got == want, f"want crc {want:#06x} got {got:#06x} for {n} bytes"


def test_the_plan_has_a_row_per_slot_and_is_read_only():
    assert PLAN.shape == (sf.N_SLOTS, sf.PLAN_WIDTH), f"got {PLAN.shape}"
    assert list(PLAN[:, sf.P_MSGID]) == list(SLOT_IDS), f"got {PLAN[:, sf.P_MSGID]}"
    assert not PLAN.flags.writeable, "want the plan read-only (one array for every call)"


def test_values_outside_their_fields_are_sent_saturated_as_the_python_framer_sends_them():
    """Far outside anything physical (a plant blowing up): no wrap-around, the same bytes."""
    rng = np.random.default_rng(np.random.SeedSequence(31))
    framer = StateFramer()
    for case in range(60):
        x, _, args = _case(rng)
        x[I_X : I_Y + 1] = rng.choice([-1.0, 1.0], 2) * 10.0 ** rng.uniform(8, 13, 2)  # lat e7
        x[3:6] = rng.choice([-1.0, 1.0], 3) * 10.0 ** rng.uniform(2, 40, 3)  # cm/s, float32
        x[I_Z] = float(rng.choice([-1.0, 1.0])) * 10.0 ** rng.uniform(6, 9)  # mm in int32
        got = framer.frames(STATE_ALL, (x, x, *args, NO_STATUS), 0, 1, 1)
        want = _python_frames(STATE_ALL, x, x, args, 0, 1, 1)
        assert got == want, f"want {want.hex()} got {got.hex()} at case {case}"
    msg = mavlink.MAVLink(None, srcSystem=1, srcComponent=1).parse_buffer(got)[3]
    assert msg.get_type() == "GLOBAL_POSITION_INT"
    assert {abs(msg.lat), abs(msg.lon)} <= {2**31 - 1, 2**31}, f"want saturated got {msg}"


def test_the_imu_is_left_out_at_the_pitch_guard_and_the_next_frame_takes_its_number():
    """``imu_sample`` gives None there: the Python encoders send no RAW_IMU, SCALED_IMU2."""
    x, _, args = _case(np.random.default_rng(np.random.SeedSequence(11)))
    x[I_THETA] = math.radians(85.0)
    imu = (1 << sf.S_RAW_IMU) | (1 << sf.S_SCALED_IMU2)
    mask = imu | (1 << sf.S_SERVO_OUTPUT_RAW)
    framer = StateFramer()
    got = framer.frames(mask, (x, x, *args, NO_STATUS), 40, 1, 1)
    assert framer.count == 1, f"want 1 frame counted (1 sequence number) got {framer.count}"
    msgs = mavlink.MAVLink(None).parse_buffer(got) or []
    ids = [(m.get_msgId(), m.get_seq()) for m in msgs]
    want = [(mavlink.MAVLINK_MSG_ID_SERVO_OUTPUT_RAW, 40)]
    assert ids == want, f"want only SERVO_OUTPUT_RAW, numbered 40, got {ids}"
    assert got == _python_frames(mask, x, x, args, 40, 1, 1), "want what Python frames"
    sim = 1 << sf.S_SIMSTATE  # the truth's accelerometer too: left out there
    assert framer.frames(sim, (x, x, *args, NO_STATUS), 0, 1, 1) == b"", (
        "want no SIMSTATE at the guard"
    )
    assert framer.count == 0, f"want no frame counted got {framer.count}"
    x[I_THETA] = math.radians(79.0)  # inside the guard: both IMUs again
    n = len(
        mavlink.MAVLink(None).parse_buffer(
            StateFramer().frames(imu, (x, x, *args, NO_STATUS), 0, 1, 1)
        )
    )
    assert n == 2, f"want RAW_IMU and SCALED_IMU2 inside the guard got {n} frames"


def test_servo_outputs_carry_what_their_functions_name():
    x, _, args = _case(np.random.default_rng(np.random.SeedSequence(12)))
    args = list(args)
    args[2:5] = [P.fin_max, -P.fin_max / 2, 0.0]  # stern plane full dive, rudder half, stopped
    args[15] = np.array([19, 21, 33, 0, 70, 19, 0, 0])
    got = StateFramer().frames(1 << sf.S_SERVO_OUTPUT_RAW, (x, x, *args, NO_STATUS), 0, 1, 1)
    msg = mavlink.MAVLink(None).parse_buffer(got)[0]
    pwm = [getattr(msg, f"servo{i}_raw") for i in range(1, 9)]
    assert pwm == [1900, 1300, 1500, 0, 1500, 1900, 0, 0], f"got {pwm}"


def _opt(rng: np.random.Generator, value: float) -> float | None:
    return None if rng.random() < 0.3 else value


def _status_snapshot(rng: np.random.Generator, x: np.ndarray, args: tuple) -> Snapshot:
    """A random snapshot of the status messages' fields, consistent with the framer's args."""
    tb, lat0, lon0, rpm_max = args[0], args[11], args[12], args[7]
    lat, lon = lat_lon_e7(x[I_X], x[I_Y], origin=Home(lat_deg=lat0, lon_deg=lon0))
    ang = lambda: float(rng.uniform(-7.0, 7.0))  # noqa: E731
    targets = Targets(depth=_opt(rng, float(rng.uniform(-1.0, 90.0))), pitch=_opt(rng, ang()),
                      pitch_setpoint=_opt(rng, ang()), heading=_opt(rng, ang()),
                      yaw_rate=_opt(rng, float(rng.normal(0.0, 0.3))),
                      speed=_opt(rng, float(rng.uniform(0.0, 2.5))),
                      rpm=float(rng.uniform(-1600.0, 1600.0)))  # fmt: skip
    if rng.random() < 0.1:  # -0.0 and 0.0 targets: ``or 0.0`` makes both +0.0
        targets = replace(targets, heading=-0.0, yaw_rate=0.0, pitch=-0.0)
    auto = None
    if rng.random() < 0.6:
        has = rng.random() < 0.7
        auto = AutoTarget(lat_e7=int(rng.integers(-9e8, 9e8)) if has else None,
                          lon_e7=int(rng.integers(-18e8, 18e8)) if has else None,
                          depth=2.0, nav_bearing=ang(), target_bearing=ang(),
                          wp_dist=float(rng.uniform(0.0, 1e5)),
                          cross_track=float(rng.normal(0.0, 20.0)))  # fmt: skip
    battery = None
    if rng.random() < 0.8:
        battery = BatteryView(voltage_v=float(rng.uniform(0.0, 80.0)),
                              current_a=float(rng.uniform(-5.0, 40.0)),
                              used_mah=float(rng.uniform(0.0, 4e4)),
                              used_wh=float(rng.uniform(0.0, 2e3)),
                              remaining=float(rng.uniform(-0.1, 1.1)),
                              time_remaining_s=_opt(rng, float(rng.uniform(0.0, 1e5))),
                              level=int(rng.integers(0, 3)),
                              is_empty=bool(rng.random() < 0.2))  # fmt: skip
    fence = None
    if rng.random() < 0.5:
        fence = FenceView(on=int(rng.integers(0, 8)), breached=int(rng.integers(0, 8)),
                          count=int(rng.integers(0, 9)),
                          breach_ms=int(rng.integers(0, 1e6)))  # fmt: skip
    pilot = None if rng.random() < 0.3 else PilotView(
        gain=float(rng.uniform(0.1, 1.0)), input_hold=bool(rng.random() < 0.5),
        roll_pitch=bool(rng.random() < 0.5))  # fmt: skip
    rc = tuple(int(c) for c in rng.integers(800, 2200, int(rng.integers(0, 19))))
    mode = int(rng.choice([0, 2, 3, 4, 7, 9, 16, 19, 21]))
    total = int(rng.integers(0, 5))
    mission = MissionStatus(seq=int(rng.integers(0, total + 2)), total=total,
                            is_active=bool(rng.random() < 0.5),
                            is_complete=bool(rng.random() < 0.3))  # fmt: skip
    return Snapshot(time_boot_ms=tb, unix_usec=args[1], state=x.tolist(), v_ned=(0.0, 0.0, 0.0),
                    lat_e7=lat, lon_e7=lon, home=Home(lat_deg=lat0, lon_deg=lon0),
                    cmd=(0.0, 0.0, 0.0), fin_max=P.fin_max, rpm_max=rpm_max, rho_g=P.rho * P.g,
                    mode=mode, armed=bool(rng.random() < 0.5),
                    failsafe=bool(rng.random() < 0.3), targets=targets,
                    rtf=float(rng.uniform(0.0, 3000.0)), mission=mission, auto=auto,
                    battery=battery, rc=rc, pilot=pilot, fence=fence)  # fmt: skip


def test_status_frames_equal_the_python_encoders_on_random_snapshots():
    """Status vector (``status_inputs``) + kernel = the encoders of the snapshot, byte for byte."""
    rng = np.random.default_rng(np.random.SeedSequence(2027))
    framer = StateFramer()
    status_ids = [m for m in SLOT_IDS if BITS[m] & STATUS_MASK]
    assert len(status_ids) == 11, f"want the eleven status messages got {status_ids}"
    sent = dict.fromkeys(status_ids, 0)
    for case in range(300):
        x, s, args = _case(rng)
        sn = _status_snapshot(rng, x, args)
        full = status_inputs(sn)
        for msgid in status_ids:  # the whole vector, and the part the message reads
            got = framer.frames(BITS[msgid], (x, s, *args, full), 7, 2, 1)
            part = framer.frames(BITS[msgid], (x, s, *args, status_inputs(sn, BITS[msgid])), 7,
                                 2, 1)  # fmt: skip
            assert part == got, f"want {got.hex()} got {part.hex()} from the part {msgid} reads"
            values = ENCODERS[msgid](sn)
            items = [] if values is None else values if isinstance(values, list) else [values]
            want = b"".join(frame(msgid, v, (7 + i) % 256, 2, 1) for i, v in enumerate(items))
            assert got == want, (f"want {want.hex()} got {got.hex()} for {msgid} at case "
                                 f"{case}: {sn}")  # fmt: skip
            assert framer.count == len(items), f"want {len(items)} frames got {framer.count}"
            sent[msgid] += len(items)
    unsent = [m for m, n in sent.items() if n < 50]
    assert not unsent, f"want every status message framed often got {sent}"
