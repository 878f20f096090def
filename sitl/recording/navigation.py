"""The navigation in an ocean, recorded beside the truth (issue 15): a few entities at 10 Hz.

Entities (vector ``Scalars``, simulated time): ``/navigation/error_m`` = [horizontal error
|estimate - truth|, the filter's 1-sigma uncertainty] (m); ``/navigation/north_m`` and
``/navigation/east_m`` = [truth, estimate] (m, NED). ``remus-ground review`` reports the error
(max, final) when the file has it. The rows wait in ``NavigationRows`` until the file's next
chunk (and its close) and go as three column sends: logged row by row (three ``rr.log``
calls) they cost about 350 µs a row, 3.5 ms a simulated second, several times the core's
own steps.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import rerun as rr

from sitl.recording.columns import ns

#: The entities (review reads ``ERROR_ENTITY``).
ERROR_ENTITY = "/navigation/error_m"
NORTH_ENTITY = "/navigation/north_m"
EAST_ENTITY = "/navigation/east_m"


class NavigationRows:
    """The navigation's rows since the last send: t (s), truth and estimate north/east, sd (m)."""

    __slots__ = ("_rows",)

    def __init__(self) -> None:
        self._rows: list[tuple[float, float, float, float, float, float]] = []

    def add(
        self, t: float, *, truth: tuple[float, float], estimate: tuple[float, float],
        pos_sd_m: float,
    ) -> None:  # fmt: skip
        """Keep the estimate beside the truth at simulated time t (s).

        Args:
            t: Simulated time (s).
            truth: True (north, east) (m, NED).
            estimate: The navigation estimate's (north, east) (m, NED).
            pos_sd_m: The estimate's horizontal 1-sigma uncertainty (m, radial).
        """
        self._rows.append((t, truth[0], truth[1], estimate[0], estimate[1], pos_sd_m))

    def send(self, sink: Any) -> None:
        """The rows kept so far, as columns to ``sink`` (``send(path, times, columns)``)."""
        if not self._rows:
            return
        a = np.array(self._rows, dtype=np.float64)
        self._rows = []
        times = [rr.TimeColumn("sim_time", duration=ns(a[:, 0]))]
        error = np.hypot(a[:, 3] - a[:, 1], a[:, 4] - a[:, 2])
        sink.send(
            ERROR_ENTITY, times, rr.Scalars.columns(scalars=np.column_stack((error, a[:, 5])))
        )
        sink.send(NORTH_ENTITY, times, rr.Scalars.columns(scalars=a[:, [1, 3]]))
        sink.send(EAST_ENTITY, times, rr.Scalars.columns(scalars=a[:, [2, 4]]))
