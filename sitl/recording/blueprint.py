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
_EYE_M = (-2.1, 1.0, -0.65)
#: Eye of the mission map relative to the vehicle (NED, m): south of it and high above, so that
#: north is up and east is right, as on a chart; scroll to see a whole survey.
_MAP_EYE_M = (-40.0, 0.0, -150.0)
_LEGEND_CORNER = rrb.Corner2D.LeftTop


def log_static(
    rec: rr.RecordingStream, metadata: Mapping[str, str], *, length_m: float, diameter_m: float
) -> None:
    """Coordinates, geometry, series styles and the run metadata document (static).

    Args:
        rec: The recording stream.
        metadata: Run facts (vehicle file, gains, version, command line, ...) as a table.
        length_m: Hull length for the 3D view (m).
        diameter_m: Hull diameter for the 3D view (m).
    """
    log_world_static(rec, length_m=length_m, diameter_m=diameter_m)
    for path, leaves in SERIES.items():
        rec.log(
            path,
            rr.SeriesLines(
                colors=[_SERIES_STYLE[x][0] for x in leaves],
                widths=[_SERIES_STYLE[x][1] for x in leaves],
                names=list(leaves),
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
    return rrb.TimeSeriesView(
        name=name,
        origin=origin,
        axis_x=rrb.TimeAxis(view_range=whole),
        plot_legend=rrb.PlotLegend(corner=_LEGEND_CORNER),
    )


def _views_3d() -> Any:
    """The vehicle close up (the camera follows it) over the mission overview with the trail."""
    trail = rrb.VisibleTimeRange(
        "sim_time",
        start=rrb.TimeRangeBoundary.infinite(),
        end=rrb.TimeRangeBoundary.cursor_relative(),
    )
    vehicle = rrb.Spatial3DView(
        name="Vehicle (NED, camera follows)",
        origin="/world/vehicle/chase",  # position and heading: the camera stays behind the vehicle
        # Not the mission: a path running past the camera breaks up into a band across the view.
        contents=[
            "+ /world/**",
            "- /world/trajectory",
            "- /world/mission/**",
            "- /world/vehicle/marker",
        ],
        line_grid=rrb.LineGrid3D(visible=False),  # it would move with the vehicle: misleading
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital,
            position=_EYE_M,
            look_target=(0.0, 0.0, 0.0),
            eye_up=(0.0, 0.0, -1.0),
        ),
    )
    overview = rrb.Spatial3DView(
        name="Mission and track (NED, north up)",
        origin="/world/vehicle",  # its position only: a map that keeps the vehicle in the middle
        time_ranges=trail,
        contents=["+ /world/trajectory", "+ /world/mission/**", "+ /world/fence",
                  "+ /world/seafloor", "+ /world/current", "+ /world/vehicle/marker"],
        eye_controls=rrb.EyeControls3D(
            kind=rrb.Eye3DKind.Orbital, position=_MAP_EYE_M, look_target=(0.0, 0.0, 0.0),
            eye_up=(0.0, 0.0, -1.0),
        ),
    )  # fmt: skip
    return rrb.Vertical(vehicle, overview, row_shares=[3, 2])


def blueprint() -> Any:
    """Layout: 3D views | the paper's plots (pitch plane, yaw plane, propulsion) over events."""
    plots = rrb.Grid(
        _plot("Depth [m]", "/control/depth_m"),
        _plot("Heading [deg]", "/control/heading_deg"),
        _plot("Propeller [rpm]", "/control/rpm"),
        _plot("Pitch [deg]", "/control/pitch_deg"),
        _plot("Yaw rate [deg/s]", "/control/yaw_rate_deg_s"),
        _plot("Speed u [m/s]", "/control/speed_m_s"),
        _plot("Stern plane [deg]", "/control/stern_plane_deg"),
        _plot("Rudder [deg]", "/control/rudder_deg"),
        _plot("Roll [deg]", "/control/roll_deg"),
        grid_columns=3,
    )
    events = rrb.Tabs(
        rrb.TextLogView(name="Events", origin="/", contents=["+ /events/**", "+ /status/**"]),
        rrb.TextDocumentView(name="Run", origin="/run/metadata"),
    )
    right = rrb.Vertical(plots, events, row_shares=[4, 1])
    return rrb.Blueprint(
        rrb.Horizontal(_views_3d(), right, column_shares=[5, 6]),
        rrb.TimePanel(timeline="sim_time", state="collapsed"),
        collapse_panels=True,
    )
