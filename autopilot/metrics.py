"""Step-response metrics: one set of definitions for the autopilot's evaluation and review.

Pure numpy on a sampled response y(t) to a setpoint step from ``start`` to ``target`` at
t_step (times in s, values in any unit, angles already unwrapped about the target):

* overshoot: the largest excursion beyond the target in the direction of the step, >= 0, in
  the signal's unit (``overshoot``) and in % of |step| (``overshoot_pct``; NaN for a zero step);
* rise time: from the first sample at >= 10 % of the step to the first at >= 90 % (s; NaN if
  either is never reached, or the step is zero);
* settling time: the time after the step of the last sample outside the band
  |y - target| <= ``band`` (the caller's band, e.g. max(2 % of the step, a tolerance)); 0 when
  no sample is outside; ``math.inf`` when the last sample is still outside (never settled:
  one way, so that ``settling_time <= limit`` is simply False);
* steady error: mean of y - target over the samples of the last ``steady_window`` s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TypeAlias

import numpy as np
import numpy.typing as npt

Vec: TypeAlias = npt.NDArray[np.float64]

#: Rise-time thresholds, fractions of the step.
RISE_FROM, RISE_TO = 0.1, 0.9
#: Slack (s) on the steady-error window's start, against float rounding of k * dt.
_WINDOW_SLACK_S = 1e-9


@dataclass(frozen=True, slots=True, kw_only=True)
class StepMetrics:
    """Measured step response (units of the signal unless stated).

    Attributes:
        step: target - start.
        overshoot: Largest excursion beyond the target in the step's direction, >= 0.
        overshoot_pct: The same in % of |step| (NaN for a zero step).
        rise_time: 10-90 % rise time (s), NaN if not reached or a zero step.
        settling_time: Time after the step of the last sample outside the band (s); 0 if
            none; inf if the response has not settled by the last sample.
        band: The settling band used (half-width).
        steady_error: Mean of y - target over the last ``steady_window`` s.
    """

    step: float
    overshoot: float
    overshoot_pct: float
    rise_time: float
    settling_time: float
    band: float
    steady_error: float

    @property
    def settled(self) -> bool:
        """Whether the response is inside the band from some sample to the end."""
        return math.isfinite(self.settling_time)


def step_metrics(
    t: Vec, y: Vec, *, start: float, target: float, band: float, steady_window: float,
    t_step: float | None = None,
) -> StepMetrics:  # fmt: skip
    """Measure one step response.

    Args:
        t: Sample times (s), increasing, at or after the step.
        y: The response at those times (same length, >= 1 sample).
        start: Value the step starts from (the previous setpoint, or the actual value when
            the channel became active).
        target: The new setpoint.
        band: Settling band half-width (units of y), >= 0.
        steady_window: Length (s) of the final stretch the steady error is averaged over.
        t_step: Time of the step (s); None for ``t[0]``.

    Returns:
        The metrics.

    Raises:
        ValueError: empty or mismatched arrays.
    """
    t, y = np.asarray(t, dtype=np.float64), np.asarray(y, dtype=np.float64)
    if t.shape != y.shape or t.ndim != 1 or t.size == 0:
        raise ValueError(f"want equal 1-D t and y with samples, got {t.shape} and {y.shape}")
    t0 = float(t[0]) if t_step is None else t_step
    step = target - start
    err = y - target
    direction = 1.0 if step >= 0.0 else -1.0
    overshoot = max(0.0, float(np.max(direction * err)))
    rise = pct = math.nan
    if step != 0.0:
        pct = 100.0 * overshoot / abs(step)
        p = (y - start) / step
        lo, hi = np.flatnonzero(p >= RISE_FROM), np.flatnonzero(p >= RISE_TO)
        if lo.size and hi.size:
            rise = float(t[hi[0]] - t[lo[0]])
    outside = np.flatnonzero(np.abs(err) > band)
    if outside.size == 0:
        settle = 0.0
    elif outside[-1] == err.size - 1:
        settle = math.inf
    else:
        settle = float(t[outside[-1]]) - t0
    tail = t > t[-1] - steady_window + _WINDOW_SLACK_S
    return StepMetrics(
        step=step, overshoot=overshoot, overshoot_pct=pct, rise_time=rise,
        settling_time=settle, band=band, steady_error=float(np.mean(err[tail])),
    )  # fmt: skip
