"""ArduSub's joystick: MANUAL_CONTROL -> RC channel overrides, the pilot gain, buttons (pure).

``Joystick.transform`` is ArduSub's ``transform_manual_control_to_rc_override``
(ArduSub/joystick.cpp): with the pilot gain g (JS_GAIN_*) and JS_THR_GAIN k,

    pitch    = 1500 + 1000 s + pitch trim          (s: the pitch extension axis)
    roll     = 1500 + 1000 t + roll trim
    throttle = 1500 + 400 g k (vertical + z hold)
    yaw      = 1500 + 400 g yaw
    forward  = 1500 + 400 g (forward + x hold),    lateral likewise
    each clipped to 1100..1900 us.

Buttons act on the press (not while held, where ArduSub says so), each through its
``BTNn_FUNCTION`` or, while a shift button is held, its ``BTNn_SFUNCTION`` (ArduSub's
numbers, ``ButtonFunction``). Arming and mode changes are returned as requests for the
vehicle to carry out; gain, trims, input hold and the roll/pitch toggle live here. Functions
for hardware this AUV does not carry (camera mount, lights, relays, servos, scripts) say so.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass

from sitl.vehicle.inputs import ManualInput
from sitl.vehicle.pwm import PWM_CENTRE, PWM_MAX, PWM_MIN

PWM_TRIM = PWM_CENTRE
N_BUTTONS = 32
#: ArduSub's input-hold deadband, 50 of the raw axis: 0.05 of x/y (+-1000), 0.1 of z (+-500).
HOLD_DEADBAND_XY, HOLD_DEADBAND_Z = 0.05, 0.1


class ButtonFunction(enum.IntEnum):
    """ArduSub's button functions (libraries/AP_JSButton/AP_JSButton.h) that act here."""

    NONE = 0
    SHIFT = 1
    ARM_TOGGLE = 2
    ARM = 3
    DISARM = 4
    MODE_MANUAL = 5
    MODE_STABILIZE = 6
    MODE_DEPTH_HOLD = 7
    MODE_POSHOLD = 8
    MODE_AUTO = 9
    MODE_CIRCLE = 10
    MODE_GUIDED = 11
    MODE_ACRO = 12
    MODE_SURFTRAK = 13
    GAIN_TOGGLE = 41
    GAIN_INC = 42
    GAIN_DEC = 43
    TRIM_ROLL_INC = 44
    TRIM_ROLL_DEC = 45
    TRIM_PITCH_INC = 46
    TRIM_PITCH_DEC = 47
    INPUT_HOLD_SET = 48
    ROLL_PITCH_TOGGLE = 49


#: Mode buttons -> ArduSub mode numbers.
MODE_BUTTONS = {
    ButtonFunction.MODE_MANUAL: 19, ButtonFunction.MODE_STABILIZE: 0,
    ButtonFunction.MODE_DEPTH_HOLD: 2, ButtonFunction.MODE_POSHOLD: 16,
    ButtonFunction.MODE_AUTO: 3, ButtonFunction.MODE_CIRCLE: 7, ButtonFunction.MODE_GUIDED: 4,
    ButtonFunction.MODE_ACRO: 1, ButtonFunction.MODE_SURFTRAK: 21,
}  # fmt: skip
#: ArduSub's default_js_buttons(): (function, shift function) of buttons 0..15 (16..31: none).
_F = ButtonFunction
DEFAULT_BUTTONS: tuple[tuple[int, int], ...] = (
    (_F.NONE, _F.NONE), (_F.MODE_MANUAL, _F.NONE), (_F.MODE_DEPTH_HOLD, _F.NONE),
    (_F.MODE_STABILIZE, _F.NONE), (_F.DISARM, _F.NONE), (_F.SHIFT, _F.NONE), (_F.ARM, _F.NONE),
    (21, _F.NONE), (_F.INPUT_HOLD_SET, _F.NONE), (23, 27), (22, 26),
    (_F.GAIN_INC, _F.TRIM_PITCH_DEC), (_F.GAIN_DEC, _F.TRIM_PITCH_INC),
    (33, _F.TRIM_ROLL_DEC), (32, _F.TRIM_ROLL_INC), (_F.NONE, _F.NONE),
) + ((_F.NONE, _F.NONE),) * 16  # fmt: skip
#: ArduSub's names of the hardware functions this AUV lacks (for the notice), by range.
_ABSENT = ((21, 30, "camera mount"), (31, 40, "lights"), (51, 60, "relay"), (61, 90, "servo"),
           (91, 100, "custom"), (101, 107, "relay"), (108, 111, "script"))  # fmt: skip


@dataclass(frozen=True, slots=True, kw_only=True)
class GainSettings:
    """JS_GAIN_DEFAULT, JS_GAIN_MIN, JS_GAIN_MAX, JS_GAIN_STEPS, JS_THR_GAIN (ArduSub's)."""

    default: float = 0.5
    minimum: float = 0.25
    maximum: float = 1.0
    steps: int = 4
    throttle: float = 1.0


def boot_gain(g: GainSettings) -> float:
    """The gain at boot (ArduSub's init_joystick)."""
    if g.steps <= 1 or g.minimum - 0.01 < g.default < g.maximum + 0.01:
        gain = min(max(g.default, g.minimum), g.maximum)
    else:  # the setting nearest the middle of the steps (C integer division)
        gain = g.minimum + (g.steps // 2 - 1) * (g.maximum - g.minimum) / (g.steps - 1)
    return min(max(gain, 0.1), 1.0)


def stepped_gain(gain: float, g: GainSettings, direction: int) -> float:
    """GAIN_INC (+1) / GAIN_DEC (-1) from ``gain``, ranges sanitised as ArduSub does."""
    lo = min(max(g.minimum, 0.1), 0.8)
    hi = min(max(g.maximum, lo), 1.0)
    steps = min(max(g.steps, 1), 10)
    if steps == 1:
        return min(max(g.default, lo), hi)
    return min(max(gain + direction * (hi - lo) / (steps - 1), lo), hi)


class Request(enum.Enum):
    """What a button asks of the vehicle."""

    ARM = "arm"
    DISARM = "disarm"
    ARM_TOGGLE = "arm toggle"
    MODE = "mode"


@dataclass(frozen=True, slots=True)
class ButtonRequest:
    """A button's request: arm, disarm, toggle, or a mode (ArduSub number)."""

    request: Request
    mode: int = 0


def _clip(pwm: float) -> int:
    return int(min(max(round(pwm), PWM_MIN), PWM_MAX))


class Joystick:
    """The joystick state of one vehicle: gain, trims, input hold, buttons held."""

    def __init__(self, gains: GainSettings, *, say: Callable[[str], None]) -> None:
        self.gain = boot_gain(gains)
        self._say = say
        self.pitch_trim = self.roll_trim = 0.0  # us
        self.hold = (0.0, 0.0, 0.0)  # x, y, z of the input hold (normalised)
        self.input_hold = False
        self.roll_pitch = False
        self._low_gain = False  # GAIN_TOGGLE's state
        self._released_since_hold = True
        self._last = ManualInput(forward=0.0, vertical=0.0, yaw=0.0)
        self._buttons = 0

    def transform(self, inp: ManualInput, *, gains: GainSettings,
                  buttons: tuple[tuple[int, int], ...], armed: bool) -> tuple[
                      dict[str, int], list[ButtonRequest]]:  # fmt: skip
        """One MANUAL_CONTROL: the overrides of the six pilot channels and the button requests.

        Returns:
            PWM (us) by axis name (pitch, roll, throttle, yaw, forward, lateral) and what the
            buttons pressed now ask of the vehicle.
        """
        requests = self._buttons_changed(inp.buttons, buttons, armed=armed, gains=gains)
        rpy, thr = 400.0 * self.gain, 400.0 * self.gain * gains.throttle
        if self.roll_pitch:  # the stick trims pitch and roll instead of moving the vehicle
            self.pitch_trim, self.roll_trim = -inp.forward * rpy, inp.lateral * rpy
        x, y, z = self._held(inp)
        if self.roll_pitch:
            x, y = self.hold[0], self.hold[1]
        out = {
            "pitch": _clip(PWM_TRIM + 1000.0 * inp.pitch + self.pitch_trim),
            "roll": _clip(PWM_TRIM + 1000.0 * inp.roll + self.roll_trim),
            "throttle": _clip(PWM_TRIM + thr * z), "yaw": _clip(PWM_TRIM + rpy * inp.yaw),
            "forward": _clip(PWM_TRIM + rpy * x), "lateral": _clip(PWM_TRIM + rpy * y),
        }  # fmt: skip
        self._last = inp
        return out, requests

    def _held(self, inp: ManualInput) -> tuple[float, float, float]:
        """x, y, z with the input hold: frozen until all three sticks come back to neutral."""
        hx, hy, hz = self.hold
        if not self._released_since_hold:
            self._released_since_hold = (abs(inp.forward) < HOLD_DEADBAND_XY
                                         and abs(inp.lateral) < HOLD_DEADBAND_XY
                                         and abs(inp.vertical) < HOLD_DEADBAND_Z)  # fmt: skip
            return hx, hy, hz
        return inp.forward + hx, inp.lateral + hy, inp.vertical + hz

    def _buttons_changed(
        self, pressed: int, buttons: tuple[tuple[int, int], ...], *, armed: bool,
        gains: GainSettings,
    ) -> list[ButtonRequest]:  # fmt: skip
        shift = any(pressed >> i & 1 and buttons[i][0] == ButtonFunction.SHIFT
                    for i in range(min(N_BUTTONS, len(buttons))))  # fmt: skip
        out: list[ButtonRequest] = []
        for i in range(min(N_BUTTONS, len(buttons))):
            if pressed >> i & 1:
                held = bool(self._buttons >> i & 1)
                req = self._press(i, buttons[i][1 if shift else 0], held=held, armed=armed,
                                  gains=gains)  # fmt: skip
                if req is not None:
                    out.append(req)
        self._buttons = pressed
        return out

    def _press(self, i: int, function: int, *, held: bool, armed: bool,
               gains: GainSettings) -> ButtonRequest | None:  # fmt: skip
        f = function
        if f in MODE_BUTTONS:
            return ButtonRequest(Request.MODE, MODE_BUTTONS[ButtonFunction(f)])
        simple = {ButtonFunction.ARM: Request.ARM, ButtonFunction.DISARM: Request.DISARM,
                  ButtonFunction.ARM_TOGGLE: Request.ARM_TOGGLE}  # fmt: skip
        if f in simple:
            return ButtonRequest(simple[ButtonFunction(f)])
        if f in (ButtonFunction.TRIM_PITCH_INC, ButtonFunction.TRIM_PITCH_DEC):
            step = 10.0 if f == ButtonFunction.TRIM_PITCH_INC else -10.0
            self.pitch_trim = min(max(self.pitch_trim + step, -200.0), 200.0)
        elif f in (ButtonFunction.TRIM_ROLL_INC, ButtonFunction.TRIM_ROLL_DEC):
            step = 10.0 if f == ButtonFunction.TRIM_ROLL_INC else -10.0
            self.roll_trim = min(max(self.roll_trim + step, -200.0), 200.0)
        elif not held:
            self._toggle(i, f, armed=armed, gains=gains)
        return None

    def _toggle(self, i: int, f: int, *, armed: bool, gains: GainSettings) -> None:
        """The press-once functions (ignored while the button is held)."""
        if f == ButtonFunction.GAIN_TOGGLE:
            self._low_gain = not self._low_gain
            self.gain = 0.5 if self._low_gain else 1.0
            self._say(f"#Gain: {self.gain * 100:2.0f}%")
        elif f in (ButtonFunction.GAIN_INC, ButtonFunction.GAIN_DEC):
            direction = 1 if f == ButtonFunction.GAIN_INC else -1
            self.gain = stepped_gain(self.gain, gains, direction)
            self._say(f"#Gain is {self.gain * 100:2.0f}%")
        elif f == ButtonFunction.INPUT_HOLD_SET and armed:
            self._set_hold()
        elif f == ButtonFunction.ROLL_PITCH_TOGGLE:
            self.roll_pitch = not self.roll_pitch
        elif f not in (ButtonFunction.NONE, ButtonFunction.SHIFT):
            what = next((name for lo, hi, name in _ABSENT if lo <= f <= hi), "function")
            self._say(f"Button {i}: no {what} on this vehicle (function {f})")

    def _set_hold(self) -> None:
        last = self._last
        x = last.forward if abs(last.forward) > HOLD_DEADBAND_XY else 0.0
        y = last.lateral if abs(last.lateral) > HOLD_DEADBAND_XY else 0.0
        z = last.vertical if abs(last.vertical) > HOLD_DEADBAND_Z else 0.0
        was = self.input_hold
        self.hold, self.input_hold = (x, y, z), bool(x or y or z)
        if self.input_hold:
            self._say("#Input Hold Set")
        elif was:
            self._say("#Input Hold Disabled")
        self._released_since_hold = not self.input_hold

    def neutral(self) -> None:
        """ArduSub's set_neutral_controls: trims cleared (the caller centres the channels)."""
        self.pitch_trim = self.roll_trim = 0.0

    def clear_hold(self) -> None:
        """ArduSub's clear_input_hold."""
        self.hold, self.input_hold, self._released_since_hold = (0.0, 0.0, 0.0), False, True
