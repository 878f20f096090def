"""Numerical faults over UDP: the vehicle is made safe and the process keeps answering.

Honest trigger: the REMUS is open-loop unstable in pitch; in MANUAL, full stern plane (stick
down, +13.6 deg, dive) at 5000 rpm pitches it nose down past 80 deg within a few simulated
seconds, which the plant reports as an AttitudeSingularityError. A vehicle file with an absurd
(positive, i.e. anti-damping) yaw drag coefficient N_rr = 1e300, turned with full rudder,
makes the state overflow to inf/NaN within one step: NonFiniteStateError.
"""

from __future__ import annotations

import re
import time

import pytest

from tests.sitl.reliability import param, set_param, wait_wall
from tests.sitl.sitl_client import REPO, vehicle

pytestmark = [pytest.mark.integration, pytest.mark.timeout(60)]

MODE_SURFACE = 9
FAULT_WALL_S = 20.0
RPM_5000_X = 833  # MANUAL_CONTROL x: 5000 / 6000 rpm at pilot gain 1 (JS_GAIN_DEFAULT)


def _fly_into_fault(v, *, z: int = 0, r: int = 0) -> str:
    v.heartbeat()
    assert set_param(v, "JS_GAIN_DEFAULT", 1.0) == 1.0  # ArduSub boots at gain 0.5
    assert v.arm() == 0
    # z = 0: stick down, full dive; r = 1000: full right rudder. A joystick keeps sending:
    # the overrides it makes expire after RC_OVERRIDE_TIME (3 s of simulated time).
    end = time.monotonic() + FAULT_WALL_S
    while time.monotonic() < end:
        v.mav.manual_control_send(1, RPM_5000_X, 0, z, r, 0)
        msg = wait_wall(v, "STATUSTEXT", lambda m: "Plant fault" in m.text, wall_s=0.05)
        if msg is not None:
            return msg.text
    raise AssertionError(f"want a 'Plant fault' STATUSTEXT by t={v.t:.1f}")


def _assert_safe_and_answering(v) -> None:
    hb = wait_wall(v, "HEARTBEAT", lambda m: not m.base_mode & 128, wall_s=5.0)
    assert hb is not None, "want disarmed after the fault"
    assert hb.custom_mode == MODE_SURFACE, f"want SURFACE (9) got {hb.custom_mode}"
    assert v.statustext_containing("Disarmed, reset floating at the surface") is not None
    gpi = wait_wall(v, "GLOBAL_POSITION_INT", wall_s=2.0)
    assert abs(gpi.relative_alt) < 500, f"want at the surface got {gpi.relative_alt} mm"
    assert v.command(512, 148) == 0, "want REQUEST_MESSAGE answered after the fault"
    assert param(v, "STAT_FAULTS") >= 1
    assert v.proc.poll() is None
    assert v.arm() == 0, "want the vehicle usable again (re-arm)"


def test_pitch_past_80_deg_is_caught_disarmed_surfaced_and_answering():
    with vehicle(speedup="20") as v:
        text = _fly_into_fault(v)
        print(f"\nfault: {text}")
        assert "pitch" in text.lower() or "attitude" in text.lower(), text
        _assert_safe_and_answering(v)


def test_non_finite_state_from_an_absurd_vehicle_file(tmp_path):
    src = (REPO / "sitl" / "plant" / "data" / "remus100.toml").read_text()
    bad, n = re.subn(r"^N_rr = \{ value = [-0-9.e]+", "N_rr = { value = 1e300", src, flags=re.M)
    assert n == 1, "want N_rr in the vehicle file"
    path = tmp_path / "absurd.toml"
    path.write_text(bad)
    with vehicle("--vehicle", str(path), speedup="20") as v:
        text = _fly_into_fault(v, z=500, r=1000)
        print(f"\nfault: {text}")
        assert "state entries" in text, text  # NonFiniteStateError (first 50-byte chunk)
        _assert_safe_and_answering(v)
