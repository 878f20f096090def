"""Moving setpoints in a recording: guidance and ramps, reviewed as tracking, not as steps.

A guided goto, an AUTO leg or a ramp moves a setpoint every few tenths of a second (the
line-of-sight heading to a waypoint changes at 10 Hz). Step figures of each change mean
nothing there: ``remus-ground review`` groups a run of at least ``TRACK_MIN_CHANGES``
changes, each within ``TRACK_GAP_S`` of the one before, into one tracking row: from the first
change to the next isolated one (or the end, or the channel going inactive), how far the
actual value stayed from the moving setpoint (RMS and largest error) and the largest fin
angle. Isolated changes stay steps.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

Vec = npt.NDArray[np.float64]

#: Changes at most this far apart (s of simulated time) belong to one moving setpoint: a step
#: test leaves each step longer than this to settle.
TRACK_GAP_S = 2.0
#: The fewest changes that make a moving setpoint (two quick steps stay steps).
TRACK_MIN_CHANGES = 3


@dataclass(frozen=True, slots=True, kw_only=True)
class Tracking:
    """How one channel followed a moving setpoint (values in its unit; times s)."""

    channel: str
    unit: str
    t_start_s: float
    t_end_s: float
    from_value: float  # the setpoint before it moved (or the actual value, inactive before)
    to_value: float  # the setpoint at the last change
    changes: int
    rms_error: float  # actual - setpoint
    max_error: float  # the largest |actual - setpoint|
    peak_fin_deg: float


def runs(times: Sequence[float] | Vec) -> list[tuple[int, int]]:
    """The runs of changes that make moving setpoints, as (first, last) positions in ``times``.

    Args:
        times: The changes' times (s, ascending).

    Returns:
        Each run of at least ``TRACK_MIN_CHANGES`` changes, each within ``TRACK_GAP_S`` of
        the one before.
    """
    out, first = [], 0
    for i in range(1, len(times) + 1):
        if i == len(times) or times[i] - times[i - 1] > TRACK_GAP_S:
            if i - first >= TRACK_MIN_CHANGES:
                out.append((first, i - 1))
            first = i
    return out


def tracking(
    channel: str, unit: str, t: Vec, sp: Vec, y: Vec, fin: Vec | None, *, from_value: float,
    changes: int, is_angle: bool,
) -> Tracking:  # fmt: skip
    """The tracking figures of one segment (t, the setpoint sp and actual y over it).

    ``from_value`` is where the setpoint started moving from (the setpoint before, or the
    actual value where the channel was inactive). Samples where the channel is inactive
    (setpoint NaN) are left out of the errors.
    """
    err = (y - sp)[np.isfinite(sp) & np.isfinite(y)]
    if is_angle:
        err = (err + 180.0) % 360.0 - 180.0
    peak_fin = float(np.nanmax(np.abs(fin))) if fin is not None and len(fin) else math.nan
    return Tracking(
        channel=channel, unit=unit, t_start_s=float(t[0]), t_end_s=float(t[-1]),
        from_value=from_value, to_value=float(sp[-1]), changes=changes,
        rms_error=float(np.sqrt(np.mean(err * err))), max_error=float(np.max(np.abs(err))),
        peak_fin_deg=peak_fin,
    )  # fmt: skip
