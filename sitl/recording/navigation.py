"""The navigation in an ocean, recorded beside the truth (issue 15): a few entities at 10 Hz.

Entities (vector ``Scalars``, simulated time): ``/navigation/error_m`` = [horizontal error
|estimate - truth|, the filter's 1-sigma uncertainty] (m); ``/navigation/north_m`` and
``/navigation/east_m`` = [truth, estimate] (m, NED). ``remus-ground review`` reports the error
(max, final) when the file has it. Logged directly, not through the per-step row buffer: at
10 Hz it costs about 0.1 % of a step.
"""

from __future__ import annotations

import numpy as np
import rerun as rr

#: The entities (review reads ``ERROR_ENTITY``).
ERROR_ENTITY = "/navigation/error_m"
NORTH_ENTITY = "/navigation/north_m"
EAST_ENTITY = "/navigation/east_m"


def log_navigation(
    rec: rr.RecordingStream, t: float, *, truth: tuple[float, float],
    estimate: tuple[float, float], pos_sd_m: float,
) -> None:  # fmt: skip
    """Log the estimate beside the truth at simulated time t (s).

    Args:
        rec: The recording.
        t: Simulated time (s).
        truth: True (north, east) (m, NED).
        estimate: The navigation estimate's (north, east) (m, NED).
        pos_sd_m: The estimate's horizontal 1-sigma uncertainty (m, radial).
    """
    error = float(np.hypot(estimate[0] - truth[0], estimate[1] - truth[1]))
    rec.set_time("sim_time", duration=np.timedelta64(round(t * 1e9), "ns"))
    rec.log(ERROR_ENTITY, rr.Scalars([error, pos_sd_m]))
    rec.log(NORTH_ENTITY, rr.Scalars([truth[0], estimate[0]]))
    rec.log(EAST_ENTITY, rr.Scalars([truth[1], estimate[1]]))
