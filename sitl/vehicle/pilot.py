"""The pilot's input as ArduSub takes it: RC overrides, the joystick, the pilot failsafe (pure).

``Pilot`` holds the RC channels (``sitl.vehicle.rc``) and the joystick state
(``sitl.vehicle.joystick``). MANUAL_CONTROL becomes overrides of the six mapped channels
(scaled by the pilot gain) plus button requests; RC_CHANNELS_OVERRIDE sets channels directly
(no gain). The modes read the mapped channels as ``PilotAxes``. Both inputs count as the
pilot being there (FS_PILOT_TIMEOUT); ``check`` runs the pilot failsafe (ArduSub's
``failsafe_pilot_input_check``, FS_PILOT_INPUT): "Lost manual control", the six channels to
neutral, and (2) disarm. All times are simulated time (s), as in ArduPilot's SITL.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

from sitl.vehicle.failsafe import PilotFailsafe, Transition, pilot_transition
from sitl.vehicle.inputs import ManualInput, PilotAxes
from sitl.vehicle.joystick import DEFAULT_BUTTONS, ButtonRequest, GainSettings, Joystick
from sitl.vehicle.rc import DEFAULT_OVERRIDE_TIMEOUT_S, PWM_TRIM, RcChannels, RcMap, axes

PILOT_CHANNELS = ("pitch", "roll", "throttle", "yaw", "forward", "lateral")


@dataclass(frozen=True, slots=True, kw_only=True)
class PilotSettings:
    """What the pilot's input parameters say (ArduSub's names in the comments).

    Attributes:
        rcmap: RCMAP_PITCH .. RCMAP_LATERAL.
        override_timeout_s: RC_OVERRIDE_TIME (s): -1 never, 0 overrides disabled.
        gains: JS_GAIN_DEFAULT/MIN/MAX/STEPS, JS_THR_GAIN.
        buttons: (BTNn_FUNCTION, BTNn_SFUNCTION) for n = 0..31.
        failsafe: FS_PILOT_INPUT, FS_PILOT_TIMEOUT.
        climb_rate_m_s: PILOT_SPEED_UP: ALT_HOLD's depth-target rate at full stick up (m/s).
        descent_rate_m_s: PILOT_SPEED_DN (0 = PILOT_SPEED_UP), stick down (m/s).
    """

    rcmap: RcMap = field(default_factory=RcMap)
    override_timeout_s: float = DEFAULT_OVERRIDE_TIMEOUT_S
    gains: GainSettings = field(default_factory=GainSettings)
    buttons: tuple[tuple[int, int], ...] = DEFAULT_BUTTONS
    failsafe: PilotFailsafe = field(default_factory=PilotFailsafe)
    climb_rate_m_s: float = 0.5
    descent_rate_m_s: float = 0.0

    @property
    def descent_m_s(self) -> float:
        """The stick-down rate in force (m/s)."""
        return self.descent_rate_m_s if self.descent_rate_m_s > 0.0 else self.climb_rate_m_s


class Pilot:
    """One vehicle's pilot input: channels, joystick, the last time the pilot was heard."""

    def __init__(self, settings: PilotSettings, *, say: Callable[[str], None]) -> None:
        self.rc = RcChannels()
        self.joystick = Joystick(settings.gains, say=say)
        self.last_input_t: float | None = None
        self.failsafe_active = False

    def manual(
        self, inp: ManualInput, *, t: float, settings: PilotSettings, armed: bool
    ) -> list[ButtonRequest]:
        """A MANUAL_CONTROL at time t (s): the channel overrides; returns the button requests."""
        pwm, requests = self.joystick.transform(inp, gains=settings.gains,
                                                buttons=settings.buttons, armed=armed)  # fmt: skip
        for name, channel in zip(PILOT_CHANNELS, settings.rcmap.channels(), strict=True):
            self.rc.set(channel, pwm[name], t)
        self.last_input_t = t
        return requests

    def override(self, channels: Sequence[int | None], *, t: float) -> None:
        """RC_CHANNELS_OVERRIDE at time t (s): None leaves a channel, 0 releases it."""
        self.rc.override(channels, t)
        self.last_input_t = t

    def axes(self, *, t: float, settings: PilotSettings) -> PilotAxes:
        """The pilot axes the modes read now."""
        return axes(self.rc, settings.rcmap, t=t, timeout_s=settings.override_timeout_s)

    def channels(self, *, t: float, settings: PilotSettings) -> tuple[int, ...]:
        """Every RC channel's PWM now (us), for RC_CHANNELS."""
        return self.rc.values(t, settings.override_timeout_s)

    def check(self, *, t: float, settings: PilotSettings, in_pilot_mode: bool) -> Transition | None:
        """Run the pilot failsafe at time t (s); on a trigger the six channels go neutral."""
        silence = None if self.last_input_t is None else t - self.last_input_t
        change = pilot_transition(settings.failsafe, silence_s=silence,
                                  is_active=self.failsafe_active,
                                  in_pilot_mode=in_pilot_mode)  # fmt: skip
        if change is Transition.TRIGGERED:
            self.failsafe_active = True
            self.neutral(t=t, settings=settings)
        elif change is not None:
            self.failsafe_active = False
        return change

    def neutral(self, *, t: float, settings: PilotSettings) -> None:
        """ArduSub's set_neutral_controls: the six pilot channels to 1500 us, trims cleared."""
        for channel in settings.rcmap.channels():
            self.rc.set(channel, PWM_TRIM, t)
        self.joystick.neutral()
