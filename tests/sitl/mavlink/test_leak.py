"""A leak detector's SYS_STATUS (ArduSub's path for one in another enclosure): FS_LEAK_ENABLE."""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sitl.mavlink.dispatch import SENSOR_WATER
from tests.sitl.sim_harness import flying

SURFACE, GUIDED = 9, 4
MAV_STATE_CRITICAL, MAV_STATE_ACTIVE = 5, 4


def _detector(wet: bool) -> object:
    """A companion's SYS_STATUS: its water sensor present and enabled, healthy when dry."""
    return mavlink.MAVLink_sys_status_message(
        SENSOR_WATER, SENSOR_WATER, 0 if wet else SENSOR_WATER, 0, 0, 0, -1, 0, 0, 0, 0, 0, 0
    )


def _texts(msgs: list) -> list[str]:
    return [m.text for m in msgs if m.get_type() == "STATUSTEXT"]


def test_a_wet_detector_warns_the_vehicle_critical_until_it_is_dry_again():
    h = flying(2.0)
    h.feed(_detector(wet=False))
    h.run(0.5)
    assert "Leak Detected" not in _texts(h.take()), "want a dry detector ignored"
    h.feed(_detector(wet=True))
    h.run(0.5)
    msgs = h.take()
    assert "Leak Detected" in _texts(msgs), f"want the warning got {_texts(msgs)}"
    (hb,) = [h.sim.message_now(0)]
    assert hb.system_status == MAV_STATE_CRITICAL, f"want CRITICAL got {hb.system_status}"
    assert h.core.mode.value == GUIDED, "want FS_LEAK_ENABLE 1 (the default) to warn only"
    h.run(3.5)  # no report for 3 s: dry again
    hb = h.sim.message_now(0)
    assert hb.system_status == MAV_STATE_ACTIVE, f"want ACTIVE again got {hb.system_status}"


def test_fs_leak_enable_2_surfaces_and_0_ignores_it():
    h = flying(2.0)
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"FS_LEAK_ENABLE", 2.0, 2))
    h.feed(_detector(wet=True))
    h.run(0.5)
    assert h.core.mode.value == SURFACE, f"want SURFACE got {h.core.mode}"
    assert "Leak failsafe: SURFACE" in _texts(h.take())
    off = flying(2.0)
    off.feed(mavlink.MAVLink_param_set_message(1, 1, b"FS_LEAK_ENABLE", 0.0, 2))
    off.feed(_detector(wet=True))
    off.run(0.5)
    assert "Leak Detected" not in _texts(off.take()), "want a disabled failsafe silent"
    assert off.sim.message_now(0).system_status == MAV_STATE_ACTIVE


def test_sim_leak_wets_the_own_detector_until_dry_through_a_reboot():
    from tests.sitl.sim_harness import Harness

    h = Harness()
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"SIM_LEAK", 1.0, 2))
    h.run(0.5)
    assert "Leak Detected" in _texts(h.take()), "want the injected leak reported"
    assert h.command(246, 1).result == 0, "want the reboot accepted (disarmed)"
    h.run(0.5)
    assert "Leak Detected" in _texts(h.take()), "want the water still in after the reboot"
    h.feed(mavlink.MAVLink_param_set_message(1, 1, b"SIM_LEAK", 0.0, 2))
    h.run(3.5)
    h.take()
    h.core.arm()
    h.run(0.5)
    assert "Leak Detected" not in _texts(h.take()), "want it dry 3 s after SIM_LEAK 0"
    assert h.sim.message_now(0).system_status == MAV_STATE_ACTIVE
