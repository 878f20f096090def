"""The navigation error in a remus-sitl recording made in an environment with sensors.

remus-sitl records ``/navigation/error_m`` = [|estimate - truth| horizontally, the filter's
1-sigma uncertainty] (m) at 10 Hz of simulated time; ``remus-ground review`` reports its
maximum and final values when the file has it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import numpy.typing as npt

#: The recorded entity (``sitl.recording.navigation.ERROR_ENTITY``).
ERROR_ENTITY = "/navigation/error_m"


class _Series(Protocol):
    t: npt.NDArray[np.float64]
    v: npt.NDArray[np.float64]


@dataclass(frozen=True, slots=True, kw_only=True)
class NavErrorSummary:
    """Horizontal navigation error over a run (m) and when (s of simulated time)."""

    max_m: float
    t_max_s: float
    final_m: float
    t_final_s: float
    final_sd_m: float  # the vehicle's own 1-sigma uncertainty at the end


def nav_summary(series: dict[str, _Series]) -> NavErrorSummary | None:
    """The summary of the error series, None when the recording has none."""
    s = series.get(ERROR_ENTITY)
    if s is None or len(s.t) == 0:
        return None
    err = s.v[:, 0]
    i = int(np.nanargmax(err))
    sd = float(s.v[-1, 1]) if s.v.shape[1] > 1 else float("nan")
    return NavErrorSummary(max_m=float(err[i]), t_max_s=float(s.t[i]), final_m=float(err[-1]),
                           t_final_s=float(s.t[-1]), final_sd_m=sd)  # fmt: skip


def render_nav(n: NavErrorSummary) -> str:
    """One line for the review output."""
    return (
        f"navigation error (|estimate - truth|): max {n.max_m:.2f} m at t={n.t_max_s:.1f} s, "
        f"final {n.final_m:.2f} m at t={n.t_final_s:.1f} s (vehicle's 1-sigma "
        f"{n.final_sd_m:.2f} m)"
    )
