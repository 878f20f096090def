"""Static content and layout: series styles, the run metadata document and the blueprint."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import rerun as rr
import rerun.blueprint as rrb

from sitl.recording.columns import SERIES
from sitl.recording.scene import log_world_static

_SERIES_STYLE = {  # leaf name -> (colour, width)
    "setpoint": ([130, 130, 130], 1.5),
    "desired": ([255, 150, 0], 1.5),
    "command": ([130, 130, 130], 1.5),
    "actual": ([0, 120, 255], 2.0),
    "applied": ([0, 120, 255], 2.0),
}


#: Initial eye of the vehicle view relative to the vehicle (NED, m): aft, to starboard, above.
_EYE_M = (-3.0, 2.5, -1.5)


def log_static(rec: rr.RecordingStream, metadata: Mapping[str, str]) -> None:
    """Coordinates, geometry, series styles and the run metadata document (static).

    Args:
        rec: The recording stream.
        metadata: Run facts (vehicle file, gains, version, command line, ...) as a table.
    """
    log_world_static(rec)
    for path, leaves in SERIES.items():
        quantity = path.rsplit("/", 1)[1]
        rec.log(
            path,
            rr.SeriesLines(
                colors=[_SERIES_STYLE[x][0] for x in leaves],
                widths=[_SERIES_STYLE[x][1] for x in leaves],
                names=[f"{quantity} {x}" for x in leaves],
            ),
            static=True,
        )
    lines = ["# REMUS 100 SITL run", "", "| key | value |", "|---|---|"]
    lines += ["| " + " | ".join(_md_escape(x) for x in kv) + " |" for kv in metadata.items()]
    rec.log(
        "/run/metadata",
        rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def _md_escape(x: object) -> str:
    return str(x).replace("|", "\\|").replace("\n", " ")


def _plot(name: str, origin: str) -> Any:
    """A time-series plot over the whole run (not only a window around the cursor)."""
    whole = rr.TimeRange(
        start=rrb.TimeRangeBoundary.infinite(), end=rrb.TimeRangeBoundary.infinite()
    )
    return rrb.TimeSeriesView(name=name, origin=origin, axis_x=rrb.TimeAxis(view_range=whole))


def _left_column() -> Any:
    """3D views (vehicle, trajectory with an infinite trail), events and run metadata."""
    trail = rrb.VisibleTimeRange(
        "sim_time",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    return rrb.Vertical(
        rrb.Horizontal(
            rrb.Spatial3DView(
                name="Vehicle (NED)",
                origin="/world",
                contents=["+ /world/**", "- /world/trajectory"],
                eye_controls=rrb.EyeControls3D(  # close behind, above and to starboard; follows
                    kind=rrb.Eye3DKind.Orbital,
                    eye_up=(0.0, 0.0, -1.0),
                    tracking_entity="/world/vehicle",
                ),
            ),
            rrb.Spatial3DView(
                name="Trajectory (NED)",
                origin="/world",
                time_ranges=trail,
                contents=["+ /world/trajectory", "+ /world/surface", "+ /world/depth_setpoint"],
            ),
        ),
        rrb.TextLogView(name="Events", origin="/", contents=["+ /events/**", "+ /status/**"]),
        rrb.TextDocumentView(name="Run", origin="/run/metadata"),
        row_shares=[3, 2, 1],
    )


def blueprint() -> Any:
    """Layout: 3D views and events | pitch plane | yaw plane | propulsion and roll."""
    left = _left_column()
    pitch = rrb.Vertical(
        _plot("Depth [m]", "/control/depth_m"),
        _plot("Pitch [deg]", "/control/pitch_deg"),
        _plot("Stern plane [deg]", "/control/stern_plane_deg"),
        name="Pitch plane",
    )
    yaw = rrb.Vertical(
        _plot("Heading [deg]", "/control/heading_deg"),
        _plot("Yaw rate [deg/s]", "/control/yaw_rate_deg_s"),
        _plot("Rudder [deg]", "/control/rudder_deg"),
        name="Yaw plane",
    )
    prop = rrb.Vertical(
        _plot("Propeller [rpm]", "/control/rpm"),
        _plot("Speed u [m/s]", "/control/speed_m_s"),
        _plot("Roll [deg]", "/control/roll_deg"),
        name="Propulsion and roll",
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, pitch, yaw, prop, column_shares=[3, 2, 2, 2]),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        collapse_panels=True,
    )
