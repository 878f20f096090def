"""The planned path of a mission as plain arrays for ``Recorder.mission`` (pure; no rerun)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionPath:
    """Where a mission goes, in flying order.

    Attributes:
        points_ned: n x 3 NED points (m): north, east, depth (home at depth 0).
        labels: n labels: "H" for home, else the item's sequence number.
    """

    points_ned: npt.NDArray[np.float64]
    labels: tuple[str, ...]


def mission_path(items: Sequence[Any]) -> MissionPath:
    """The places of typed mission items: home, then each waypoint and loiter centre.

    Args:
        items: ``autopilot.mission_items`` in sequence order: item 0 ``Home`` (``position``),
            ``Waypoint`` (``position``, ``depth``), ``Loiter`` (``center``, ``depth``);
            items that are not places (speed, heading, surface) are skipped.

    Returns:
        The path (empty when no item is a place).
    """
    points, labels = [], []
    for seq, item in enumerate(items):
        where = getattr(item, "position", None) or getattr(item, "center", None)
        if where is None:
            continue
        points.append((float(where.north), float(where.east), float(getattr(item, "depth", 0.0))))
        labels.append("H" if seq == 0 else str(seq))
    return MissionPath(
        points_ned=np.array(points, dtype=np.float64).reshape(-1, 3), labels=tuple(labels)
    )
