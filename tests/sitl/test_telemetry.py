"""ArduSub's telemetry added for issue 18, over UDP, at ArduSub's rates (simulated time).

AHRS2 in EXTRA1 (10 Hz); RAW_IMU and SCALED_IMU2 in RAW_SENS (2 Hz); RC_CHANNELS and
SERVO_OUTPUT_RAW in RC_CHAN (2 Hz); the NAMED_VALUE_FLOATs of ArduSub's ``send_info`` that
exist here (PilotGain, InputHold, RollPitch) in EXT_STAT (2 Hz); BATTERY_STATUS in EXTRA3 (3 Hz).
"""

from __future__ import annotations

import pytest

from tests.sitl.sitl_client import vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

WINDOW_S = 20.0  # simulated
RATE_TOL = 0.3  # fraction
RATES_HZ = {"AHRS2": 10.0, "RAW_IMU": 2.0, "SCALED_IMU2": 2.0, "RC_CHANNELS": 2.0,
            "SERVO_OUTPUT_RAW": 2.0, "BATTERY_STATUS": 3.0}  # fmt: skip
NAMED = ("PilotGain", "InputHold", "RollPitch", "RTF")
ONE_G_MG = 1000
MG_TOL = 15  # mG: the floating vehicle bobs a little


def test_the_added_messages_arrive_at_ardusub_rates_with_plausible_values():
    with vehicle(speedup="20") as v:
        v.heartbeat()
        v.drain()
        got: dict[str, list] = {}
        t_end = v.t + WINDOW_S
        while v.t < t_end:
            msg = v.recv()
            if msg is not None:
                got.setdefault(msg.get_type(), []).append(msg)
        for kind, hz in RATES_HZ.items():
            rate = len(got.get(kind, [])) / WINDOW_S
            assert rate == pytest.approx(hz, rel=RATE_TOL), f"{kind}: want {hz} Hz got {rate}"
        named = [m for m in got["NAMED_VALUE_FLOAT"] if m.name in NAMED]
        for name in NAMED:
            n = sum(m.name == name for m in named)
            assert n / WINDOW_S == pytest.approx(2.0, rel=RATE_TOL), f"{name}: {n} in {WINDOW_S} s"
        imu = got["RAW_IMU"][-1]
        assert imu.zacc == pytest.approx(-ONE_G_MG, abs=MG_TOL), "floating at rest: -1 g down"
        assert abs(imu.xacc) < MG_TOL
        assert (imu.xgyro, imu.ygyro, imu.zgyro) == (0, 0, 0)
        assert got["SCALED_IMU2"][-1].zacc == imu.zacc
        ahrs = got["AHRS2"][-1]
        att = got["ATTITUDE"][-1]
        assert ahrs.yaw == pytest.approx(att.yaw, abs=1e-3)
        gain = next(m.value for m in reversed(named) if m.name == "PilotGain")
        assert gain == 0.5, "JS_GAIN_DEFAULT"
