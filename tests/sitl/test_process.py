"""The real process over loopback UDP with a pymavlink client; waits in simulated time."""

from __future__ import annotations

import json
import math
import signal
import socket
import statistics
import subprocess
import sys
import time

import pytest

from tests.sitl.reliability import set_param
from tests.sitl.sitl_client import REPO, ang_err_deg, vehicle

pytestmark = pytest.mark.integration

DEPTH_TOL_M = 0.3
HEADING_TOL_DEG = 2.0
RATE_TOL_DEG_S = 0.5
PITCH_TOL_DEG = 1.0
SPEED_TOL_M_S = 0.1
STREAM_TOL_HZ = 0.6
EXIT_WALL_S = 2.0


def test_identity_and_boot_state():
    with vehicle() as v:
        hb = v.heartbeat()
        assert (hb.type, hb.autopilot, hb.base_mode, hb.custom_mode) == (12, 3, 81, 19)
        assert (hb.get_srcSystem(), hb.get_srcComponent()) == (1, 1)
        gpi = v.wait("GLOBAL_POSITION_INT")
        assert abs(gpi.relative_alt) < 200, (
            f"want floating at the surface got {gpi.relative_alt} mm"
        )
        ss = v.wait("SYS_STATUS")
        for bit in (32, 0x100000, 0x10000000):  # GPS, GEOFENCE, PREARM_CHECK
            assert ss.onboard_control_sensors_health & bit, f"health bit {bit:#x} missing"
        st = v.wait("SYSTEM_TIME")
        assert st.time_boot_ms > 0
        assert abs(st.time_boot_ms / 1000.0 - v.t) < 1.0


def _mean(samples, field):
    return statistics.fmean(getattr(m, field) for m in samples)


def test_guided_depth_heading_yaw_rate_pitch_speed():
    with vehicle() as v:
        v.heartbeat()
        assert v.arm() == 0
        assert v.set_mode(4) == 0
        hb = v.wait("HEARTBEAT", lambda m: m.custom_mode == 4 and m.base_mode == 217)
        assert hb is not None, "want base_mode 217 armed GUIDED"
        assert v.command(178, 1, 1.5, -1) == 0
        v.depth(10.0)
        tgt = v.wait("POSITION_TARGET_GLOBAL_INT", lambda m: abs(m.alt + 10.0) < 1e-3, sim_s=3)
        assert tgt is not None, "want the accepted depth echoed in POSITION_TARGET_GLOBAL_INT"
        got = v.wait("GLOBAL_POSITION_INT", lambda m: m.relative_alt < -9700, sim_s=80)
        assert got is not None, f"want depth 10 m reached by t={v.t:.1f}"
        v.sample("ATTITUDE", 15.0)  # settle
        held = v.sample("GLOBAL_POSITION_INT", 10.0)
        worst = max(abs(-m.relative_alt / 1000.0 - 10.0) for m in held)
        assert worst < DEPTH_TOL_M, (
            f"want 10 m (+-{DEPTH_TOL_M}) got worst error {worst:.2f} at t={v.t:.1f}"
        )

        # heading 185 -> 150 deg: the short way is counter-clockwise
        assert v.command(115, 150, 0, 0, 0) == 0
        turning = v.sample("ATTITUDE", 4.0)
        assert _mean(turning, "yawspeed") < 0, "want a counter-clockwise (short way) turn"
        att = v.wait(
            "ATTITUDE",
            lambda m: abs(ang_err_deg(math.degrees(m.yaw), 150)) < HEADING_TOL_DEG,
            sim_s=40,
        )
        assert att is not None, f"want heading 150 deg by t={v.t:.1f}"
        assert all(ang_err_deg(math.degrees(m.yaw), 150) < 40 for m in turning)

        # yaw rate 5 deg/s (YAW_IGNORE set, yaw_rate used), depth keeps holding
        v.mav.set_position_target_local_ned_send(
            0, 1, 1, 1, 0x05FF, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, math.radians(5.0)
        )
        v.sample("ATTITUDE", 8.0)
        rate = math.degrees(_mean(v.sample("ATTITUDE", 5.0), "yawspeed"))
        assert abs(rate - 5.0) < RATE_TOL_DEG_S, (
            f"want 5 deg/s (+-{RATE_TOL_DEG_S}) got {rate:.2f} at t={v.t:.1f}"
        )
        depth = -v.wait("GLOBAL_POSITION_INT").relative_alt / 1000.0
        assert abs(depth - 10.0) < 2 * DEPTH_TOL_M, (
            f"want depth held at 10 m during the turn got {depth:.2f}"
        )

        # pitch 5 deg nose up by SET_ATTITUDE_TARGET (heading from the quaternion: 90 deg)
        th, ps = math.radians(5.0) / 2, math.radians(90.0) / 2
        q = [
            math.cos(th) * math.cos(ps),
            -math.sin(th) * math.sin(ps),
            math.sin(th) * math.cos(ps),
            math.cos(th) * math.sin(ps),
        ]
        v.mav.set_attitude_target_send(0, 1, 1, 0x07, q, 0, 0, 0, 0.5)
        v.sample("ATTITUDE", 10.0)
        pitch = math.degrees(_mean(v.sample("ATTITUDE", 3.0), "pitch"))
        assert abs(pitch - 5.0) < PITCH_TOL_DEG, f"want pitch 5 deg got {pitch:.2f} at t={v.t:.1f}"

        # speed change 1.5 -> 1.0 m/s
        v.depth(8.0)
        assert v.command(178, 1, 1.0, -1) == 0
        v.sample("VFR_HUD", 25.0)
        speed = _mean(v.sample("VFR_HUD", 3.0), "airspeed")
        assert abs(speed - 1.0) < SPEED_TOL_M_S, f"want 1.0 m/s got {speed:.2f} at t={v.t:.1f}"


def test_mode_changes_and_ignored_setpoints_are_explained():
    with vehicle() as v:
        v.heartbeat()
        v.depth(5.0)  # MANUAL: ignored, with a reason
        assert v.statustext_containing("ignored in MANUAL") is not None
        assert v.set_mode(2) == 0
        v.depth(5.0, mask=0x0DFE)  # the ArduSub docs' example mask sets Z_IGNORE
        assert v.statustext_containing("Z_IGNORE") is not None
        v.depth(-3.0)  # above the surface
        assert v.statustext_containing("outside") is not None
        assert v.set_mode(1) == 2
        assert v.statustext_containing("ACRO") is not None
        for mode in (0, 9, 19, 4):
            assert v.set_mode(mode) == 0
            assert v.wait("HEARTBEAT", lambda m, mode=mode: m.custom_mode == mode, sim_s=3)


def test_param_set_changes_gain_live_and_bad_set_echoes_old_value():
    with vehicle() as v:
        v.heartbeat()
        v.mav.param_request_read_send(1, 1, b"NDI_DEP_K1", -1)
        old = v.wait("PARAM_VALUE", lambda m: m.param_id == "NDI_DEP_K1", sim_s=5)
        assert old is not None
        assert old.param_type == 9
        v.mav.param_set_send(1, 1, b"NDI_DEP_K1", old.param_value * 0.5, 9)
        new = v.wait("PARAM_VALUE", lambda m: m.param_id == "NDI_DEP_K1", sim_s=5)
        assert new.param_value == pytest.approx(old.param_value * 0.5, rel=1e-6)
        v.mav.param_set_send(1, 1, b"NDI_DEP_K1", 1e9, 9)
        echo = v.wait("PARAM_VALUE", lambda m: m.param_id == "NDI_DEP_K1", sim_s=5)
        assert echo.param_value == pytest.approx(new.param_value, rel=1e-6)
        assert v.statustext_containing("refused") is not None
        v.mav.param_request_list_send(1, 1)
        first = v.wait("PARAM_VALUE", sim_s=5)
        names = {first.param_id}
        while len(names) < first.param_count:
            m = v.wait("PARAM_VALUE", sim_s=5)
            assert m is not None, f"want {first.param_count} params got {len(names)}"
            names.add(m.param_id)
        assert {"ARMING_CHECK", "FS_GCS_ENABLE", "SYSID_THISMAV", "BARO2_GND_PRESS"} <= names


def _rate_hz(samples):
    times = sorted({m.time_boot_ms for m in samples})
    return (len(times) - 1) / ((times[-1] - times[0]) / 1000.0)


def test_stream_rates_default_and_requested_in_sim_time():
    with vehicle() as v:
        v.heartbeat()
        v.sample("ATTITUDE", 1.0)
        att = _rate_hz(v.sample("ATTITUDE", 5.0))
        assert abs(att - 10.0) < STREAM_TOL_HZ, (
            f"want ATTITUDE 10 Hz (ArduSub EXTRA1) got {att:.2f}"
        )
        assert v.command(511, 30, 20000) == 0  # ATTITUDE 50 Hz, sticky
        v.mav.request_data_stream_send(1, 1, 0, 4, 1)  # MAVProxy's ALL @ 4 Hz
        v.sample("ATTITUDE", 1.0)
        both = v.sample("ATTITUDE", 4.0)
        assert abs(_rate_hz(both) - 50.0) < 2.0, f"want 50 Hz got {_rate_hz(both):.2f}"
        t0 = v.t
        n = len(v.sample("VFR_HUD", 4.0))
        hud = n / (v.t - t0)
        assert abs(hud - 4.0) < STREAM_TOL_HZ, f"want VFR_HUD 4 Hz got {hud:.2f}"


SCRIPT = [
    {"t": 0.5, "type": "COMMAND_LONG", "command": 400, "param1": 1},
    {"t": 0.5, "type": "COMMAND_LONG", "command": 176, "param1": 1, "param2": 4},
    {"t": 0.6, "type": "COMMAND_LONG", "command": 178, "param1": 1, "param2": -1, "param3": 60},
    {
        "t": 0.7,
        "type": "SET_POSITION_TARGET_GLOBAL_INT",
        "coordinate_frame": 6,
        "type_mask": 3579,
        "alt": -3.0,
    },
    {"t": 1.5, "type": "COMMAND_LONG", "command": 115, "param1": 220},
]


def _trajectory(script_path, speedup, duration):
    # Paused until the stream rate is set: otherwise where the 20 Hz LOCAL_POSITION_NED
    # starts (and so which samples exist) depends on when the request lands, a clock race.
    with vehicle("--script", str(script_path), "--duration", str(duration), "--paused",
                 speedup=speedup) as v:  # fmt: skip
        v.heartbeat()
        assert v.command(511, 32, 50000) == 0, "want LOCAL_POSITION_NED at 20 Hz accepted"
        assert set_param(v, "SIM_PAUSE", 0) == 0.0, "want the vehicle running free"
        out = {}
        wall_end = time.monotonic() + 30
        while time.monotonic() < wall_end:  # until the run is over and its datagrams are read
            m = v.recv(0.2)
            if m is None and v.proc.poll() is not None:
                break
            if m is not None and m.get_type() in ("ATTITUDE", "LOCAL_POSITION_NED"):
                key = (m.get_type(), m.time_boot_ms)
                out[key] = tuple(round(x, 7) for x in m.to_dict().values() if isinstance(x, float))
        assert v.proc.wait(5) == 0
        return out


def test_same_script_same_trajectory_at_speedup_1_10_max(tmp_path):
    path = tmp_path / "script.json"
    path.write_text(json.dumps(SCRIPT))
    runs = {s: _trajectory(path, s, 4.0) for s in ("1", "10", "max")}
    ref = runs["1"]
    assert len(ref) > 60
    for speed, traj in runs.items():
        common = set(ref) & set(traj)
        assert len(common) >= 0.7 * len(ref), f"speedup {speed}: only {len(common)} common samples"
        moved = [k for k in common if ref[k] != traj[k]]
        assert not moved, f"speedup {speed}: differs at {sorted(moved)[:3]}"
    last_pos = max(k for k in ref if k[0] == "LOCAL_POSITION_NED")
    x, y = ref[last_pos][0], ref[last_pos][1]
    assert math.hypot(x, y) > 1.0, (
        f"want the scripted run to move (> 1 m) got {math.hypot(x, y):.2f}"
    )


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_signal_exits_cleanly_within_2s(sig):
    with vehicle() as v:
        v.heartbeat()
        t0 = time.monotonic()
        v.proc.send_signal(sig)
        rc = v.proc.wait(timeout=10)
        took = time.monotonic() - t0
        assert rc == 0, f"want exit code 0 got {rc}"
        assert took < EXIT_WALL_S, f"want exit within {EXIT_WALL_S} s got {took:.2f} s"


def test_port_in_use_is_one_line_and_nonzero():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        p = subprocess.run(
            [
                sys.executable,
                "-m",
                "sitl",
                "--no-record",
                "--no-params",
                "--out",
                f"udpin:127.0.0.1:{port}",
            ],
            cwd=REPO,
            capture_output=True,
            text=True,
            timeout=30,
            env={"PYTHONPATH": str(REPO)},
        )
    assert p.returncode == 1
    lines = [ln for ln in p.stderr.splitlines() if "error" in ln]
    assert len(lines) == 1, p.stderr
    assert "already in use" in lines[0], p.stderr
    assert "Traceback" not in p.stderr


def test_heartbeat_wall_floor_when_sim_is_slow():
    with vehicle(speedup="0.02") as v:
        v.heartbeat()
        t0, n = time.monotonic(), 0
        while time.monotonic() - t0 < 3.2:
            m = v.conn.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            n += m is not None
        assert n >= 3, f"want >= 1 Hz wall-clock heartbeats got {n} in 3.2 s"


#: Message each request asks for: (command, param1, answer type).
_REQUESTS = (
    (512, 148, "AUTOPILOT_VERSION"),  # MAV_CMD_REQUEST_MESSAGE
    (512, 242, "HOME_POSITION"),
    (512, 2, "SYSTEM_TIME"),
    (512, 30, "ATTITUDE"),
    (520, 1, "AUTOPILOT_VERSION"),  # MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES
    (510, 30, "MESSAGE_INTERVAL"),  # MAV_CMD_GET_MESSAGE_INTERVAL
    (410, 0, "HOME_POSITION"),  # MAV_CMD_GET_HOME_POSITION
)


def test_command_ack_comes_before_the_requested_message():
    """The command protocol: ACK the request, then emit the message (as ArduPilot does).

    A pymavlink script that waits for the ACK and then for the message must see both, so on
    the wire the COMMAND_ACK precedes the answer. Paused, so no stream sends the same type.
    """
    with vehicle("--paused") as v:
        v.heartbeat()
        for command, param1, answer in _REQUESTS:
            v.mav.command_long_send(v.conn.target_system, 0, command, 0, param1, 0, 0, 0, 0, 0, 0)
            order: list[str] = []
            wall_end = time.monotonic() + 10.0
            while len(order) < 2 and time.monotonic() < wall_end:
                msg = v.recv()
                if msg is None:
                    continue
                is_ack = msg.get_type() == "COMMAND_ACK" and msg.command == command
                if is_ack or msg.get_type() == answer:
                    order.append(msg.get_type())
            assert order == ["COMMAND_ACK", answer], (
                f"command {command} ({param1}): want COMMAND_ACK then {answer} got {order}"
            )
