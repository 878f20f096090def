"""sitl/vehicle/joystick.py: ArduSub's MANUAL_CONTROL -> RC transform, gain and buttons."""

from __future__ import annotations

import pytest

from sitl.vehicle.inputs import ManualInput
from sitl.vehicle.joystick import (
    DEFAULT_BUTTONS,
    ButtonFunction,
    GainSettings,
    Joystick,
    Request,
    boot_gain,
    stepped_gain,
)

GAINS = GainSettings()


def _stick(**kw):
    return ManualInput(forward=kw.pop("forward", 0.0), vertical=kw.pop("vertical", 0.0),
                       yaw=kw.pop("yaw", 0.0), **kw)  # fmt: skip


def _joy():
    said: list[str] = []
    return Joystick(GAINS, say=said.append), said


def _press(j, buttons, armed=False):
    return j.transform(_stick(buttons=buttons), gains=GAINS, buttons=DEFAULT_BUTTONS, armed=armed)


def test_transform_scales_by_the_gain_as_ardusub():
    j, _ = _joy()
    assert j.gain == 0.5  # JS_GAIN_DEFAULT
    pwm, _ = j.transform(_stick(forward=1.0, vertical=-1.0, yaw=0.5, lateral=-1.0, pitch=0.1),
                         gains=GAINS, buttons=DEFAULT_BUTTONS, armed=True)  # fmt: skip
    assert pwm == {"pitch": 1600, "roll": 1500, "throttle": 1300, "yaw": 1600,
                   "forward": 1700, "lateral": 1300}  # fmt: skip
    j.gain = 1.0
    pwm, _ = j.transform(_stick(forward=1.0, vertical=1.0), gains=GainSettings(throttle=2.0),
                         buttons=DEFAULT_BUTTONS, armed=True)  # fmt: skip
    assert (pwm["forward"], pwm["throttle"]) == (1900, 1900), "clipped to 1100..1900"


def test_default_map_arm_disarm_and_modes():
    j, _ = _joy()
    got = []
    for button in (6, 4, 1, 2, 3):  # arm, disarm, manual, depth hold, stabilize
        _, reqs = _press(j, 1 << button)
        _press(j, 0)
        got.append(reqs)
    assert got[0][0].request is Request.ARM
    assert got[1][0].request is Request.DISARM
    assert [r[0].mode for r in got[2:]] == [19, 2, 0]


def test_a_held_button_acts_once_and_shift_selects_the_second_function():
    j, said = _joy()
    _press(j, 1 << 11)  # gain up: 0.5 -> 0.75
    _press(j, 1 << 11)  # held: nothing
    assert j.gain == pytest.approx(0.75)
    assert said == ["#Gain is 75%"]
    _press(j, 0)
    _press(j, (1 << 5) | (1 << 11))  # shift + button 11: pitch trim down
    assert j.gain == pytest.approx(0.75)
    assert j.pitch_trim == -10.0


def test_gain_steps_between_min_and_max():
    g = GainSettings(default=0.5, minimum=0.25, maximum=1.0, steps=4)
    assert boot_gain(g) == 0.5
    assert stepped_gain(0.5, g, +1) == pytest.approx(0.75)
    assert stepped_gain(1.0, g, +1) == 1.0
    assert stepped_gain(0.25, g, -1) == 0.25
    assert stepped_gain(0.7, GainSettings(steps=1, default=0.6), +1) == 0.6
    odd = GainSettings(default=0.05, minimum=0.25, maximum=1.0, steps=4)
    assert boot_gain(odd) == pytest.approx(0.5), "a default out of range: the middle setting"


def test_input_hold_keeps_the_stick_until_it_comes_back():
    j, said = _joy()
    j.transform(_stick(forward=0.6), gains=GAINS, buttons=DEFAULT_BUTTONS, armed=True)
    _, _ = j.transform(_stick(forward=0.6, buttons=1 << 8), gains=GAINS, buttons=DEFAULT_BUTTONS,
                       armed=True)  # fmt: skip
    assert said[-1] == "#Input Hold Set"
    pwm, _ = j.transform(_stick(forward=1.0), gains=GAINS, buttons=DEFAULT_BUTTONS, armed=True)
    assert pwm["forward"] == 1500 + round(400 * 0.5 * 0.6), "held value until released"
    j.transform(_stick(), gains=GAINS, buttons=DEFAULT_BUTTONS, armed=True)
    pwm, _ = j.transform(_stick(forward=0.2), gains=GAINS, buttons=DEFAULT_BUTTONS, armed=True)
    assert pwm["forward"] == 1500 + round(400 * 0.5 * (0.2 + 0.6)), "then stick + hold"


def test_functions_for_absent_hardware_say_so():
    j, said = _joy()
    _press(j, 1 << 13)  # lights1 dimmer
    assert said == ["Button 13: no lights on this vehicle (function 33)"]
    assert ButtonFunction(48) is ButtonFunction.INPUT_HOLD_SET
