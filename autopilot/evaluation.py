"""Closed-loop step responses: plant + autopilot in process, simulated time only.

Used by the acceptance tests and ``benchmarks/autopilot_steps.py``. Pure like the rest of
the package: the plant is injected (anything with ``step(s, cmd, dt)``, e.g. the SITL's
``VehicleModel``), time is k * dt.

A case starts the vehicle at its steady speed for the case's rpm, holds depth and heading
for ``t_pre`` seconds, then applies the step in its channel while the other plane holds.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol, TypeAlias

import numpy as np
import numpy.typing as npt

from autopilot.angles import ssa
from autopilot.gains import Gains
from autopilot.inversion import InversionModel
from autopilot.metrics import step_metrics
from autopilot.ndi import initial_state, step
from autopilot.state import I_DR, I_DS, I_PSI, I_R, I_THETA, I_Z
from autopilot.types import PitchMode, Setpoint, SpeedMode, YawMode

Vec: TypeAlias = npt.NDArray[np.float64]


class Plant(Protocol):
    """The simulated vehicle (satisfied by ``sitl.plant.VehicleModel``)."""

    def step(self, s: Vec, cmd: Sequence[float], dt: float) -> Vec:
        """Advance the 15-entry state by dt (s) under (delta_s rad, delta_r rad, n rpm)."""
        ...


class Channel(enum.Enum):
    """The channel a case steps; the value is (state index, mode of the step)."""

    DEPTH = "depth"
    PITCH = "pitch"
    HEADING = "heading"
    YAW_RATE = "yaw_rate"


@dataclass(frozen=True, slots=True, kw_only=True)
class StepCase:
    """One step of the acceptance table (SI, rad).

    Attributes:
        channel: Stepped channel. rpm: Propeller command (rpm).
        start_depth: Depth held before the step (m). target: Step target (m, rad, rad/s).
        overshoot_max, band: Allowed overshoot and settling band (units of the target).
        settle_by: Settling-time requirement (s after the step).
        window: Simulated time after the step (s). t_pre: Hold time before it (s).
    """

    channel: Channel
    rpm: float
    start_depth: float
    target: float
    overshoot_max: float
    band: float
    settle_by: float
    window: float
    t_pre: float


@dataclass(frozen=True, slots=True, kw_only=True)
class StepResult:
    """Measured step response (units of the target unless stated).

    Attributes:
        overshoot: Largest excursion beyond the target, >= 0.
        settling_time: Time after the step from which the signal stays within the band (s);
            inf if it never settles inside the window.
        steady_error: Mean error over the last second of the window.
        peak_fin: Largest fin angle acting on the hull after the step, either fin (rad).
        peak_fin_cmd: Largest fin command after the step, either fin (rad).
        hold_dev: Largest deviation of the held channel (depth m for yaw steps, heading rad
            for pitch-plane steps).
        t_worst: Time after the step of the largest error beyond the band after settle_by (s).
    """

    overshoot: float
    settling_time: float
    steady_error: float
    peak_fin: float
    peak_fin_cmd: float
    hold_dev: float
    t_worst: float


def _setpoint(case: StepCase, *, stepped: bool, s0: Vec) -> Setpoint:
    base = Setpoint(
        pitch_mode=PitchMode.DEPTH, yaw_mode=YawMode.HEADING, speed_mode=SpeedMode.RPM,
        depth=case.start_depth, heading=float(s0[I_PSI]), rpm=case.rpm,
    )  # fmt: skip
    if not stepped:
        return base
    ch = case.channel
    if ch is Channel.DEPTH:
        return dataclasses.replace(base, depth=case.target)
    if ch is Channel.PITCH:
        return dataclasses.replace(base, pitch_mode=PitchMode.PITCH, pitch=case.target)
    if ch is Channel.HEADING:
        return dataclasses.replace(base, heading=float(s0[I_PSI]) + case.target)
    return dataclasses.replace(base, yaw_mode=YawMode.YAW_RATE, yaw_rate=case.target)


def _signal(case: StepCase, s: Vec, s0: Vec) -> float:
    ch = case.channel
    if ch is Channel.DEPTH:
        return float(s[I_Z])
    if ch is Channel.PITCH:
        return float(s[I_THETA])
    if ch is Channel.HEADING:
        return ssa(float(s[I_PSI]) - float(s0[I_PSI]) - case.target) + case.target
    return float(s[I_R])


def run_step(
    case: StepCase, *, plant: Plant, model: InversionModel, gains: Gains, s0: Vec, dt: float
) -> StepResult:
    """Simulate one case and measure its step response.

    Args:
        case: The step.
        plant: The true vehicle.
        model: The model the autopilot inverts (possibly deliberately wrong).
        gains: Autopilot gains.
        s0: Initial 15-entry plant state (steady speed at the case's start depth).
        dt: Physics and control step (s).

    Returns:
        The measured response.
    """
    n_pre, n_post = round(case.t_pre / dt), round(case.window / dt)
    s = s0
    ap = initial_state(s)
    held = _setpoint(case, stepped=False, s0=s0)
    stepped = _setpoint(case, stepped=True, s0=s0)
    y = np.empty(n_post)
    hold = np.empty(n_post)
    peak = peak_cmd = 0.0
    fmax = gains.fin_max
    for k in range(n_pre + n_post):
        sp = held if k < n_pre else stepped
        cmd, ap = step(ap, measurement=s, setpoint=sp, gains=gains, model=model, dt=dt)
        s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), dt)
        if k >= n_pre:
            peak_cmd = max(peak_cmd, abs(cmd.delta_s), abs(cmd.delta_r))
            peak = max(peak, min(fmax, abs(float(s[I_DS]))), min(fmax, abs(float(s[I_DR]))))
            i = k - n_pre
            y[i] = _signal(case, s, s0)
            if case.channel in (Channel.DEPTH, Channel.PITCH):
                hold[i] = ssa(float(s[I_PSI]) - float(s0[I_PSI]))
            else:
                hold[i] = float(s[I_Z]) - case.start_depth
    return _measure(case, y=y, hold=hold, peaks=(peak, peak_cmd), dt=dt)


#: The acceptance table's steady error is the mean error over the last second (s).
STEADY_WINDOW_S = 1.0


def _measure(
    case: StepCase, *, y: Vec, hold: Vec, peaks: tuple[float, float], dt: float
) -> StepResult:
    t: Vec = (np.arange(y.size, dtype=np.float64) + 1.0) * dt  # y[i]: state after step i
    m = step_metrics(
        t, y, start=float(y[0]), target=case.target, band=case.band,
        steady_window=STEADY_WINDOW_S, t_step=0.0,
    )  # fmt: skip
    late = np.abs(y[int(case.settle_by / dt) :] - case.target)
    return StepResult(
        overshoot=m.overshoot,
        settling_time=m.settling_time,
        steady_error=m.steady_error,
        peak_fin=peaks[0],
        peak_fin_cmd=peaks[1],
        hold_dev=float(np.max(np.abs(hold))),
        t_worst=case.settle_by + float(np.argmax(late)) * dt if late.size else 0.0,
    )


#: Pitch steps climb (10 deg at 5 m/s rises 0.9 m/s); they start deeper so the window does
#: not broach the surface.
PITCH_START_DEPTH_M = 20.0


def acceptance_cases(rpm: float) -> list[StepCase]:
    """The issue's acceptance table at one propeller speed (windows fit the 2x robust limit).

    Args:
        rpm: Propeller command (rpm); 5000 (about 5 m/s) and 1500 (about 1.5 m/s) in the issue.
    """
    d = math.pi / 180.0
    slow = rpm < 3000.0
    t_pre = 20.0 if slow else 10.0
    depth_by = 60.0 if slow else 15.0
    rows = [
        (Channel.DEPTH, 5.0, 15.0, 0.3, 0.1, depth_by),
        (Channel.PITCH, PITCH_START_DEPTH_M, 10.0 * d, 0.5 * d, 0.5 * d, 4.0),
        (Channel.HEADING, 5.0, 90.0 * d, 1.0 * d, 1.0 * d, 12.0),
        (Channel.YAW_RATE, 5.0, 5.0 * d, 0.5 * d, 0.2 * d, 5.0),
    ]
    return [
        StepCase(
            channel=ch,
            rpm=rpm,
            start_depth=z0,
            target=tgt,
            overshoot_max=os_max,
            band=band,
            settle_by=by,
            window=2.0 * by + 2.0,
            t_pre=t_pre,
        )
        for ch, z0, tgt, os_max, band, by in rows
    ]
