"""sitl/vehicle/rc.py: overrides, their timeout, RCMAP and the normalised pilot axes."""

from __future__ import annotations

import pytest

from sitl.vehicle.rc import RcChannels, RcMap, axes, normalised

TIMEOUT_S = 3.0


def test_override_leave_release_and_timeout():
    rc = RcChannels()
    rc.override([1600, None, 1400], t=0.0)
    assert rc.pwm(1, 1.0, TIMEOUT_S) == 1600
    assert rc.pwm(2, 1.0, TIMEOUT_S) == 1500, "None leaves a channel at its trim"
    rc.override([None, None, 0], t=1.0)  # release channel 3, leave channel 1
    assert rc.pwm(3, 1.5, TIMEOUT_S) == 1500
    assert rc.pwm(1, 2.9, TIMEOUT_S) == 1600
    assert rc.pwm(1, 3.1, TIMEOUT_S) == 1500, "want the override gone after RC_OVERRIDE_TIME"


def test_never_times_out_with_minus_one_and_is_off_with_zero():
    rc = RcChannels()
    rc.set(5, 1900, 0.0)
    assert rc.pwm(5, 1e6, -1.0) == 1900
    assert rc.pwm(5, 0.0, 0.0) == 1500


def test_values_are_the_trims_when_idle_and_each_channel_as_it_reads_otherwise():
    rc = RcChannels()
    assert rc.values(0.0, TIMEOUT_S) == (1500,) * 18, "want every trim with no override"
    rc.set(7, 1700, 0.0)
    want = tuple(rc.pwm(c, 1.0, TIMEOUT_S) for c in range(1, 19))
    assert rc.values(1.0, TIMEOUT_S) == want, f"want {want}"
    assert rc.values(1.0, TIMEOUT_S)[6] == 1700, "want the override on channel 7"
    assert rc.values(3.5, TIMEOUT_S) == (1500,) * 18, "want it expired after RC_OVERRIDE_TIME"
    assert rc.is_idle(), "want the expired override released"


def test_axes_follow_rcmap_and_clip():
    rc = RcChannels()
    rc.override([1500, 1500, 1900, 1300, 2100, 1500, 1700], t=0.0)
    a = axes(rc, RcMap(), t=0.0, timeout_s=TIMEOUT_S)
    assert (a.vertical, a.yaw, a.forward) == (1.0, -0.5, 1.0)
    swapped = axes(rc, RcMap(forward=7, throttle=5), t=0.0, timeout_s=TIMEOUT_S)
    assert swapped.forward == pytest.approx(0.5)
    assert swapped.vertical == 1.0
    assert normalised(1100) == -1.0
