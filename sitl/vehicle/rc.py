"""RC channels as ArduSub reads them: overrides with a timeout, RCMAP, normalised pilot axes (pure).

A vehicle without an RC receiver (this one) reads each channel's override while it is fresh,
else the channel's trim, 1500 us. Overrides come from RC_CHANNELS_OVERRIDE (decoded at the
MAVLink boundary into per-channel values: None = leave the channel alone, 0 = release it,
else a PWM in us) and from MANUAL_CONTROL, which ArduSub turns into overrides of the six
joystick channels (``sitl.vehicle.joystick``). An override expires RC_OVERRIDE_TIME seconds
after it was set (simulated time, as ArduPilot's SITL; -1 never, 0 = overrides disabled).

The modes read six channels through RCMAP (ArduSub's defaults: pitch 1, roll 2, throttle 3,
yaw 4, forward 5, lateral 6), each normalised as ``(pwm - 1500) / 400`` within [-1, 1]: the
joystick's 1100..1900 us is the full range, + is up (throttle), right (yaw, lateral), forward
and nose up (pitch).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sitl.vehicle.inputs import PilotAxes
from sitl.vehicle.pwm import PWM_CENTRE, PWM_HALF_RANGE

N_CHANNELS = 18
PWM_TRIM = PWM_CENTRE  # every channel's trim: centred
#: Overrides outside this range are refused at the boundary (us).
PWM_VALID = (800, 2200)
#: ArduPilot's RC_OVERRIDE_TIME default (s).
DEFAULT_OVERRIDE_TIMEOUT_S = 3.0
#: Every channel at its trim: what a vehicle reads with no override (an AUV's usual case).
TRIMS = (PWM_TRIM,) * N_CHANNELS


@dataclass(frozen=True, slots=True, kw_only=True)
class RcMap:
    """RCMAP_*: the 1-based channel of each pilot axis (ArduSub's defaults)."""

    pitch: int = 1
    roll: int = 2
    throttle: int = 3
    yaw: int = 4
    forward: int = 5
    lateral: int = 6

    def channels(self) -> tuple[int, int, int, int, int, int]:
        """(pitch, roll, throttle, yaw, forward, lateral) channels, 1-based."""
        return (self.pitch, self.roll, self.throttle, self.yaw, self.forward, self.lateral)


def normalised(pwm: int) -> float:
    """A channel's PWM (us) as a pilot axis in [-1, 1]."""
    return max(-1.0, min(1.0, (pwm - PWM_TRIM) / PWM_HALF_RANGE))


class RcChannels:
    """The 18 channels' overrides and when each was set (simulated time, s)."""

    def __init__(self) -> None:
        self._value = [0] * N_CHANNELS  # 0 = no override
        self._since = [0.0] * N_CHANNELS

    def override(self, values: Sequence[int | None], t: float) -> None:
        """Set overrides: per channel (index 0 = channel 1) None leaves it, 0 releases it."""
        for i, v in enumerate(values[:N_CHANNELS]):
            if v is not None:
                self._value[i], self._since[i] = v, t

    def set(self, channel: int, pwm: int, t: float) -> None:
        """Override one channel (1-based) with a PWM (us)."""
        self._value[channel - 1], self._since[channel - 1] = pwm, t

    def clear(self) -> None:
        """Release every override (a reboot)."""
        self._value = [0] * N_CHANNELS

    def pwm(self, channel: int, t: float, timeout_s: float) -> int:
        """What channel (1-based) reads now: a fresh override, else its trim (us)."""
        i = channel - 1
        v = self._value[i]
        if v == 0 or timeout_s == 0.0:
            return PWM_TRIM
        if timeout_s > 0.0 and t - self._since[i] > timeout_s:
            self._value[i] = 0
            return PWM_TRIM
        return v

    def is_idle(self) -> bool:
        """Whether no channel has an override (the modes read every channel at its trim)."""
        return not any(self._value)

    def values(self, t: float, timeout_s: float) -> tuple[int, ...]:
        """Every channel's PWM now (us), channel 1 first."""
        if self.is_idle():
            return TRIMS  # nothing to read or expire (RC_CHANNELS at 2 Hz: 18 reads saved)
        return tuple(self.pwm(c, t, timeout_s) for c in range(1, N_CHANNELS + 1))


def axes(rc: RcChannels, rcmap: RcMap, *, t: float, timeout_s: float) -> PilotAxes:
    """The pilot axes the modes read, from the mapped channels."""
    pitch, roll, throttle, yaw, forward, lateral = (
        normalised(rc.pwm(ch, t, timeout_s)) for ch in rcmap.channels()
    )
    return PilotAxes(forward=forward, vertical=throttle, yaw=yaw, pitch=pitch, roll=roll,
                     lateral=lateral)  # fmt: skip
