"""Step metrics of a scenario run, measured on the telemetry the ground client received.

:class:`SampleLog` keeps every sample of the channels a scenario steps (depth, pitch,
heading, yaw rate, speed) as the client decoded them: one sample per distinct vehicle time,
with the values after every ATTITUDE / GLOBAL_POSITION_INT / VFR_HUD of that time. So the
metrics see what the checks see (quantised encodings, stream instants), the same headless
and over UDP.

For each step action that sets one of these channels, :func:`step_metrics` measures the
response from the action to the next step (``autopilot.metrics``, the one definition):
overshoot beyond the target (channel unit), 10-90 % rise time (s), settling time into the
band (s), steady error over the window's last ``STEADY_WINDOW_S`` (channel unit). The band is
the tolerance of the step's first ``near`` check on that channel, else ``DEFAULT_BAND``. The
step starts from the previous target of the channel, or the value at the action for the
first; a target within the band of that start is a hold (no overshoot or rise time).
Headings are unwrapped along the
turn the vehicle made and placed to end about the target.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from autopilot.metrics import step_metrics
from ground.conditions import Near, NearAngle
from ground.link import Link
from ground.scenario import Scenario, Step
from ground.telemetry import TelemetryTracker
from ground.waits import to_ms

#: Scenario action -> the telemetry field it moves (they share the name).
CHANNELS = ("depth_m", "pitch_deg", "heading_deg", "yaw_rate_deg_s", "speed_m_s")
#: Settling band when the step checks nothing on the channel (channel units).
DEFAULT_BAND = {"depth_m": 0.1, "pitch_deg": 0.5, "heading_deg": 1.0, "yaw_rate_deg_s": 0.2,
                "speed_m_s": 0.1}  # fmt: skip
#: The steady error is averaged over the last this much of a step's window (s).
STEADY_WINDOW_S = 2.0
#: The metrics of each stepped channel (column suffixes; units: the channel's or s).
METRICS = ("overshoot", "rise_s", "settling_s", "steady_error")
#: Each channel's unit (the unit of its overshoot and steady error).
UNITS = {"depth_m": "m", "pitch_deg": "deg", "heading_deg": "deg", "yaw_rate_deg_s": "deg/s",
         "speed_m_s": "m/s"}  # fmt: skip
_FOLDED = frozenset({"ATTITUDE", "GLOBAL_POSITION_INT", "VFR_HUD"})


class SampleLog:
    """Every sample of the stepped channels from the moment it is opened, in order."""

    def __init__(self, link: Link, *, target_system: int, target_component: int) -> None:
        self._link = link
        self._journal = link.open_subscription(_FOLDED)
        self._tracker = TelemetryTracker(target_system=target_system,
                                         target_component=target_component)  # fmt: skip
        self._rows: dict[int, tuple[float, ...]] = {}

    def close(self) -> Samples:
        """Stop recording; the samples received so far."""
        while (msg := self._journal.get(0.0)) is not None:
            if not self._tracker.is_from_vehicle(msg):
                continue
            self._tracker.update(msg)
            if not self._tracker.has_time:
                continue
            fields = self._tracker.fields()  # the snapshot's values, no Telemetry built
            values = (fields.get(name) for name in CHANNELS)  # unset: None, as in Telemetry
            self._rows[to_ms(fields["time_boot_s"])] = tuple(
                math.nan if v is None else float(v) for v in values
            )
        self._link.close_subscription(self._journal)
        times = np.array(sorted(self._rows), dtype=np.float64)
        data = np.array([self._rows[int(t)] for t in times], dtype=np.float64)
        return Samples(t_s=times / 1000.0, values=data.reshape(len(times), len(CHANNELS)))


@dataclass(frozen=True, slots=True, kw_only=True)
class Samples:
    """Sample times (s since boot) and the channels' values (rows: samples, CHANNELS order)."""

    t_s: np.ndarray
    values: np.ndarray

    def channel(self, name: str) -> np.ndarray:
        """One channel's values."""
        return self.values[:, CHANNELS.index(name)]


def metric_unit(column: str) -> str:
    """The unit of a metric column ``step.J.CHANNEL.METRIC``."""
    _, _, channel, metric = column.split(".")
    return "s" if metric.endswith("_s") else UNITS[channel]


def metric_columns(scenario: Scenario) -> list[str]:
    """The metric columns a scenario's results have: ``step.J.CHANNEL.METRIC`` (J 1-based)."""
    return [f"step.{j + 1}.{ch}.{m}" for j, step, ch in _stepped(scenario) for m in METRICS]


def _stepped(scenario: Scenario) -> Iterator[tuple[int, Step, str]]:
    for j, step in enumerate(scenario.steps):
        for key, _ in step.actions:
            if key in CHANNELS:
                yield j, step, key


def _band(step: Step, channel: str) -> float:
    for e in step.expects:
        if e.field == channel and isinstance(e.condition, Near):
            return float(e.condition.tol)
        if e.field == channel and isinstance(e.condition, NearAngle):
            return float(e.condition.tol_deg)
    return DEFAULT_BAND[channel]


def _about(value: float, target: float) -> float:
    """An angle (deg) moved by whole turns to within 180 deg of ``target``."""
    return target + (value - target + 180.0) % 360.0 - 180.0


def step_metrics_of(scenario: Scenario, samples: Samples, *, t0_s: float) -> dict[str, float]:
    """Every metric column of ``scenario`` measured on ``samples`` (NaN where undefined).

    Args:
        scenario: The scenario that ran.
        samples: What the client received.
        t0_s: The vehicle time (s since boot) the scenario started at.
    """
    out: dict[str, float] = {}
    targets: dict[str, float] = {}
    steps = scenario.steps
    for j, step, channel in _stepped(scenario):
        target = float(dict(step.actions)[channel])
        start_t = t0_s + step.at_s
        end_t = t0_s + steps[j + 1].at_s if j + 1 < len(steps) else math.inf
        window = (samples.t_s >= start_t - 1e-9) & (samples.t_s < end_t - 1e-9)
        y = samples.channel(channel)[window]
        t = samples.t_s[window]
        names = [f"step.{j + 1}.{channel}.{m}" for m in METRICS]
        keep = np.isfinite(y)
        if not keep.any():
            out.update(dict.fromkeys(names, math.nan))
            continue
        t, y = t[keep], y[keep]
        start = targets.get(channel, float(y[0]))
        if channel == "heading_deg":
            # The path the vehicle turned (unwrapped sample to sample), by whole turns to
            # end about the target: a turn of nearly 180 deg is measured the way it went,
            # not folded at 180 deg from the target.
            y = np.degrees(np.unwrap(np.radians(y)))
            y = y + 360.0 * round((target - float(y[-1])) / 360.0)
            start = _about(start, float(y[0]))
        targets[channel] = target
        band = _band(step, channel)
        m = step_metrics(t, y, start=start, target=target, band=band,
                         steady_window=STEADY_WINDOW_S, t_step=start_t)  # fmt: skip
        # A target within the band of where the channel was is a hold, not a step: it has
        # no overshoot or rise time, only settling and a steady error.
        hold = abs(target - start) <= band
        over, rise = (math.nan, math.nan) if hold else (m.overshoot, m.rise_time)
        out.update(zip(names, (over, rise, m.settling_time, m.steady_error), strict=True))
    return out
