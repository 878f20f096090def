"""The pilot's parameters, ArduSub's names: RCMAP_*, RC_OVERRIDE_TIME, JS_*, BTNn_*, FS_PILOT_*.

Also PILOT_SPEED_UP/DN, SURFACE_DEPTH and SURFTRAK_DEPTH. Each sets a field of
``Settings.pilot`` (or the surface depth, or SURFTRAK's ceiling).
"""

from __future__ import annotations

from collections.abc import Callable

from sitl.core import Simulation
from sitl.mavlink.param_hooks import Hook, checked, setting
from sitl.mavlink.parameters import INT8, INT16, REAL32, Param
from sitl.vehicle.failsafe import PilotAction
from sitl.vehicle.joystick import N_BUTTONS
from sitl.vehicle.rc import N_CHANNELS

_AXES = ("pitch", "roll", "throttle", "yaw", "forward", "lateral")
#: ArduSub's JSButton functions run 0..111.
MAX_BUTTON_FUNCTION = 111


def pilot_params(sim: Simulation) -> list[Param]:
    """The pilot's parameters of one vehicle."""
    ps = sim.settings.pilot
    params = [
        Param(name=f"RCMAP_{axis.upper()}", ptype=INT8, default=getattr(ps.rcmap, axis), lo=1,
              hi=N_CHANNELS, doc=f"RC channel of the pilot's {axis} input",
              apply=setting(sim, ("pilot", "rcmap", axis), int))
        for axis in _AXES
    ]  # fmt: skip
    params += [
        Param(name="RC_OVERRIDE_TIME", ptype=REAL32, default=ps.override_timeout_s, lo=-1.0,
              hi=120.0, unit="s", doc="RC override timeout, simulated time (-1 never, 0 "
              "overrides disabled)", apply=setting(sim, ("pilot", "override_timeout_s"), float)),
        *_gain_params(sim),
        Param(name="FS_PILOT_INPUT", ptype=INT8, default=int(ps.failsafe.action), lo=0, hi=2,
              doc="pilot input lost (MANUAL, STABILIZE, ALT_HOLD, SURFTRAK, once heard): 0 "
              "disabled, 1 warn + neutral sticks + propeller stopped, 2 disarm",
              apply=setting(sim, ("pilot", "failsafe", "action"), _pilot_action)),
        Param(name="FS_PILOT_TIMEOUT", ptype=REAL32, default=ps.failsafe.timeout_s, lo=0.1,
              hi=3.0, unit="s", doc="pilot input silence that counts as lost (simulated time)",
              apply=setting(sim, ("pilot", "failsafe", "timeout_s"), float)),
        Param(name="PILOT_SPEED_UP", ptype=INT16, default=ps.climb_rate_m_s * 100.0, lo=20,
              hi=500, unit="cm/s", doc="ALT_HOLD depth-target rate at full stick up",
              apply=setting(sim, ("pilot", "climb_rate_m_s"), lambda v: v / 100.0)),
        Param(name="PILOT_SPEED_DN", ptype=INT16, default=ps.descent_rate_m_s * 100.0, lo=0,
              hi=500, unit="cm/s", doc="the same, stick down (0 = PILOT_SPEED_UP)",
              apply=setting(sim, ("pilot", "descent_rate_m_s"), lambda v: v / 100.0)),
        Param(name="SURFACE_DEPTH", ptype=REAL32, default=-sim.settings.surface_depth_m * 100.0,
              lo=-100.0, hi=0.0, unit="cm", doc="shallower than this counts as at the surface "
              "(GNSS fix, floating)", apply=setting(sim, ("surface_depth_m",),
                                                    lambda v: -v / 100.0)),
        Param(name="SURFTRAK_DEPTH", ptype=REAL32, default=-sim.settings.surftrak_ceiling_m * 100,
              lo=-10000.0, hi=0.0, unit="cm", doc="SURFTRAK holds no shallower than this",
              apply=setting(sim, ("surftrak_ceiling_m",), lambda v: -v / 100.0)),
    ]  # fmt: skip
    return params + _button_params(sim)


def _pilot_action(value: float) -> PilotAction:
    return PilotAction(int(value))


def _gain_params(sim: Simulation) -> list[Param]:
    g = sim.settings.pilot.gains

    def gain(field: str, convert: Callable[[float], float | int] = float) -> Hook:
        return setting(sim, ("pilot", "gains", field), convert)

    def default(value: float) -> str | None:
        why = gain("default")(value)
        if why is None:
            sim.reset_pilot_gain()  # at once, also when the value is unchanged
        return why

    return [
        Param(name="JS_GAIN_DEFAULT", ptype=REAL32, default=g.default, lo=0.1, hi=1.0,
              doc="pilot gain at boot (also applied at once here); NAMED_VALUE_FLOAT PilotGain",
              apply=default),
        Param(name="JS_GAIN_MAX", ptype=REAL32, default=g.maximum, lo=0.2, hi=1.0,
              doc="largest pilot gain", apply=gain("maximum")),
        Param(name="JS_GAIN_MIN", ptype=REAL32, default=g.minimum, lo=0.1, hi=0.8,
              doc="smallest pilot gain", apply=gain("minimum")),
        Param(name="JS_GAIN_STEPS", ptype=INT8, default=g.steps, lo=1, hi=10,
              doc="gain steps between min and max (1: always JS_GAIN_DEFAULT)",
              apply=gain("steps", int)),
        Param(name="JS_THR_GAIN", ptype=REAL32, default=g.throttle, lo=0.5, hi=4.0,
              doc="extra gain on the throttle (vertical) axis", apply=gain("throttle")),
    ]  # fmt: skip


def _button_params(sim: Simulation) -> list[Param]:
    out: list[Param] = []
    for n in range(N_BUTTONS):
        function, shifted = sim.settings.pilot.buttons[n]
        for suffix, which, default in (("FUNCTION", 0, function), ("SFUNCTION", 1, shifted)):
            out.append(Param(
                name=f"BTN{n}_{suffix}", ptype=INT8, default=int(default), lo=0,
                hi=MAX_BUTTON_FUNCTION, family=f"BTNn_{suffix}",
                doc=f"joystick button function{' while shift is held' if which else ''} "
                "(ArduSub's numbers; ArduSub's default map)",
                apply=checked(_button_hook(sim, n, which), _whole),
            ))  # fmt: skip
    return out


def _whole(value: float) -> str | None:
    return None if value == int(value) else f"{value:g} is not a function number"


def _button_hook(sim: Simulation, n: int, which: int) -> Hook:
    def apply(value: float) -> str | None:
        buttons = [list(b) for b in sim.settings.pilot.buttons]
        buttons[n][which] = int(value)
        frozen = tuple((a, b) for a, b in buttons)
        return setting(sim, ("pilot", "buttons"), lambda _: frozen)(value)

    return apply
