"""What an environment is built from (its options, checked once) and its action mapping.

Options of every environment (keyword arguments of ``gymnasium.make`` and ``make_vec``):

    ====================  ==================  =============================================
    option                default             meaning
    ====================  ==================  =============================================
    ``action``            ``"actuators"``     ``"actuators"`` (fins and rpm, MANUAL) or
                                              ``"setpoints"`` (the NDI loops, GUIDED)
    ``environment``       ``"coastal_survey"``  the ocean: a shipped name, a file, an
                                              ``Environment``, or None (still, bottomless
                                              water, perfect sensors)
    ``dispersion``        ``"default"``       a ``Dispersion``, ``"default"``
                                              (``DEFAULT_DISPERSION``) or None (nominal)
    ``control_period_s``  0.1                 time one action is held (whole plant steps)
    ``episode_s``         the task's          time limit (truncation)
    ``start``             ``"under_way"``     at depth at the reference speed, or
                                              ``"surface"``: at rest at home, as the SITL boots
    ``speed_m_s``         1.5                 speed reference through the water (m/s)
    ``vehicle``           None                vehicle file (None: the REMUS 100)
    ``gains``             None                gains file (None: the shipped gains)
    ====================  ==================  =============================================
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
import numpy.typing as npt

import autopilot as ap
from autopilot.angles import ssa
from sitl.gym.dispersion import DEFAULT_DISPERSION, Dispersion
from sitl.ocean import Environment, load_environment
from sitl.plant import VehicleModel, load_vehicle

Vec: TypeAlias = npt.NDArray[np.float64]

#: Plant step (s): the SITL's.
DT_S = 0.01
#: Setpoint action ranges: depth (m), speed through the water (m/s).
SETPOINT_DEPTH_MAX_M = 30.0
SETPOINT_SPEED_MIN_M_S, SETPOINT_SPEED_MAX_M_S = 0.5, 2.5


class Action(enum.Enum):
    """What an action commands."""

    ACTUATORS = "actuators"
    SETPOINTS = "setpoints"


class Start(enum.Enum):
    """Where an episode starts."""

    UNDER_WAY = "under_way"
    SURFACE = "surface"


@dataclass(frozen=True, slots=True, kw_only=True)
class EnvConfig:
    """An environment's checked options (module docstring) and what they load.

    Attributes:
        action, environment, dispersion, control_steps, episode_s, start, speed_m_s: The
            options (``control_steps`` plant steps per action).
        model: The nominal vehicle (the autopilot's inversion model). gains: The gains.
        fin_max: Fin limit (rad). rpm_max: Propeller limit (rpm).
    """

    action: Action
    environment: Environment
    dispersion: Dispersion | None
    control_steps: int
    episode_s: float
    start: Start
    speed_m_s: float
    model: VehicleModel
    gains: ap.Gains
    fin_max: float
    rpm_max: float

    @property
    def control_period_s(self) -> float:
        """Time one action is held (s)."""
        return self.control_steps * DT_S

    @property
    def max_steps(self) -> int:
        """Actions per episode before truncation."""
        return max(1, math.ceil(self.episode_s / self.control_period_s - 1e-9))


def make_config(task_episode_s: float, **options: Any) -> EnvConfig:
    """Check the options (module docstring) and load the vehicle, gains and ocean.

    Args:
        task_episode_s: The task's default time limit (s); an ``episode_s`` option overrides it.
        **options: The environment's keyword arguments.

    Raises:
        ValueError: an unknown option or a bad value (the message names it).
    """
    known = {"action", "environment", "dispersion", "control_period_s", "episode_s", "start",
             "speed_m_s", "vehicle", "gains"}  # fmt: skip
    unknown = sorted(set(options) - known)
    if unknown:
        raise ValueError(f"unknown option(s) {unknown}; known: {sorted(known)}")
    period = _positive(options.get("control_period_s", 0.1), "control_period_s")
    steps = round(period / DT_S)
    if steps < 1 or abs(steps * DT_S - period) > 1e-9:
        raise ValueError(f"control_period_s: want a whole number of {DT_S} s steps, got {period}")
    model = load_vehicle(_path(options.get("vehicle"), "vehicle"))
    gains = ap.load_gains(_path(options.get("gains"), "gains"))
    return EnvConfig(
        action=_enum(Action, options.get("action", "actuators"), "action"),
        environment=_environment(options.get("environment", "coastal_survey")),
        dispersion=_dispersion(options.get("dispersion", "default")),
        control_steps=steps,
        episode_s=_positive(options.get("episode_s", task_episode_s), "episode_s"),
        start=_enum(Start, options.get("start", "under_way"), "start"),
        speed_m_s=_speed(options.get("speed_m_s", 1.5)),
        model=model, gains=gains, fin_max=model.params.fin_max,
        rpm_max=min(model.params.max_rpm, gains.rpm_max),
    )  # fmt: skip


def _positive(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not value > 0.0:
        raise ValueError(f"{name}: want a number > 0, got {value!r}")
    if not math.isfinite(value):
        raise ValueError(f"{name}: want a finite number, got {value!r}")
    return float(value)


def _speed(value: Any) -> float:
    v = _positive(value, "speed_m_s")
    if not SETPOINT_SPEED_MIN_M_S <= v <= SETPOINT_SPEED_MAX_M_S:
        lo, hi = SETPOINT_SPEED_MIN_M_S, SETPOINT_SPEED_MAX_M_S
        raise ValueError(f"speed_m_s: want {lo}..{hi} m/s, got {v}")
    return v


def _enum(kind: type[enum.Enum], value: Any, name: str) -> Any:
    try:
        return value if isinstance(value, kind) else kind(value)
    except ValueError:
        names = [m.value for m in kind]
        raise ValueError(f"{name}: want one of {names}, got {value!r}") from None


def _path(value: Any, name: str) -> str | Path | None:
    if value is None or isinstance(value, str | Path):
        return value
    raise ValueError(f"{name}: want a file path or None, got {value!r}")


def _environment(value: Any) -> Environment:
    if isinstance(value, Environment):
        return value
    if value is None or isinstance(value, str | Path):
        return load_environment(value)
    raise ValueError(f"environment: want a name, a file, an Environment or None, got {value!r}")


def _dispersion(value: Any) -> Dispersion | None:
    if value == "default":
        return DEFAULT_DISPERSION
    if value is None or isinstance(value, Dispersion):
        return value
    raise ValueError(f"dispersion: want a Dispersion, 'default' or None, got {value!r}")


# ----------------------------------------------------------------------------- actions
@dataclass(frozen=True, slots=True, kw_only=True)
class Commands:
    """One action per vehicle in SI (K each): fins (rad) and rpm, or depth, heading, speed."""

    a: Vec
    b: Vec
    c: Vec


def to_commands(config: EnvConfig, action: npt.NDArray[Any]) -> Commands:
    """Actions (K x 3, clipped to [-1, 1]) -> commands in SI (``sitl.gym.layout``).

    One definition for the single and the vector environment, so both command the same
    numbers: actuators (delta_s rad, delta_r rad, n rpm) or setpoints (depth m, heading rad,
    speed m/s).
    """
    a = np.clip(np.asarray(action, dtype=np.float64).reshape(-1, 3), -1.0, 1.0)
    if config.action is Action.ACTUATORS:
        return Commands(a=a[:, 0] * config.fin_max, b=a[:, 1] * config.fin_max,
                        c=a[:, 2] * config.rpm_max)  # fmt: skip
    depth = (a[:, 0] + 1.0) * 0.5 * SETPOINT_DEPTH_MAX_M
    heading = math.pi * a[:, 1]  # in [-pi, pi]; the vehicle wraps it (ssa) as it takes it
    span = SETPOINT_SPEED_MAX_M_S - SETPOINT_SPEED_MIN_M_S
    speed = SETPOINT_SPEED_MIN_M_S + (a[:, 2] + 1.0) * 0.5 * span
    return Commands(a=depth, b=heading, c=speed)


def setpoint_action(config: EnvConfig, *, depth: Vec, heading: Vec, speed: Vec) -> Vec:
    """The setpoint action (K x 3) that commands depth (m), heading (rad) and speed (m/s)."""
    span = SETPOINT_SPEED_MAX_M_S - SETPOINT_SPEED_MIN_M_S
    out = np.empty((np.size(depth), 3))
    out[:, 0] = np.asarray(depth) / SETPOINT_DEPTH_MAX_M * 2.0 - 1.0
    out[:, 1] = np.array([ssa(float(h)) for h in np.atleast_1d(heading)]) / math.pi
    out[:, 2] = (np.asarray(speed) - SETPOINT_SPEED_MIN_M_S) / span * 2.0 - 1.0
    return np.clip(out, -1.0, 1.0)
