"""``remus-ground review RUN.rrd``: step-response tables from a SITL recording.

Reads the recording back with ``rerun.chunk.RrdReader`` + pyarrow + numpy only. Each plot
entity ``/control/<channel>_<unit>`` holds a vector of series whose first entry is the setpoint
(NaN = channel inactive) and last the actual value (``sitl.recording.SERIES``). For every
change of a channel's setpoint it measures the response until the next change:

* rise time: from 10 % to 90 % of the step (first crossings);
* overshoot: peak beyond the target, in % of the step;
* settling time: from the step until the error stays within the band
  ``max(SETTLE_FRACTION * |step|, channel tolerance)`` (tolerances in ``CHANNELS``);
  "-" when the response never settles before the next change or the end;
* steady-state error: mean of actual - target over the last ``SS_WINDOW_S`` of the segment;
* peak fin angle: largest |applied| stern plane (depth, pitch) or rudder (heading, yaw rate).

A moving setpoint (a goto's or an AUTO leg's line-of-sight heading, a ramp: three or more
changes each within 2 s of the one before) is not a series of steps: it is reviewed as one
tracking row, its RMS and largest error (``ground.review_tracking``).

A setpoint that appears (channel becomes active) is a step from the actual value at that time;
a "step" smaller than the channel tolerance (a hold at the current value) is not reported.
A recording made in an environment with sensors also has the navigation error: its maximum and
final values are reported below the table (``ground.review_nav``). A run that flew a mission
has its timeline: each item as it began and when it was done (``ground.review_mission``).
Last come the run's warnings and errors, the events recorded at ``WARN`` or above
(``ground.review_events``).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import logging
import math
import struct
import subprocess
import sys
import tempfile
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pyarrow as pa
import pyarrow.compute as pc

from ground.review_events import EVENTS_ENTITY, RunEvent, render_warnings, warnings_of
from ground.review_mission import MissionRow, mission_of, render_mission
from ground.review_nav import ERROR_ENTITY, NavErrorSummary, nav_summary, render_nav
from ground.review_tracking import TRACK_GAP_S, TRACK_MIN_CHANGES, Tracking, runs, tracking
from ground.tables import text_table

_log = logging.getLogger(__name__)

Vec = npt.NDArray[np.float64]

#: Settling band as a fraction of the step size (the classic 2 % criterion).
SETTLE_FRACTION = 0.02
#: Window at the end of a segment over which the steady-state error is averaged (s).
SS_WINDOW_S = 2.0


class ReviewError(RuntimeError):
    """The file is missing, is not a rerun recording, or lacks the SITL control series."""


@dataclass(frozen=True, slots=True, kw_only=True)
class Channel:
    """A reviewable setpoint channel of the recording (values in the entity's unit)."""

    name: str
    unit: str
    entity: str  # vector Scalars: [setpoint, ..., actual]
    tolerance: float  # settling band floor, in unit
    min_step: float  # setpoint changes smaller than this are ignored, in unit
    fin: str | None = None  # fin entity [command, applied]; peak |applied| is reported
    is_angle: bool = False  # wrap errors to [-180, 180) deg


#: In the order a scenario step applies its actions (ground.scenario.ACTIONS): changes that
#: land at the same step (lock-step runs put all of a step's actions on one) are listed so.
CHANNELS = (
    Channel(name="rpm", unit="rpm", entity="/control/rpm", tolerance=10.0, min_step=5.0),
    Channel(name="speed", unit="m/s", entity="/control/speed_m_s", tolerance=0.02, min_step=0.01),
    Channel(
        name="depth",
        unit="m",
        entity="/control/depth_m",
        tolerance=0.05,
        min_step=0.01,
        fin="/control/stern_plane_deg",
    ),
    Channel(
        name="pitch",
        unit="deg",
        entity="/control/pitch_deg",
        tolerance=0.5,
        min_step=0.1,
        fin="/control/stern_plane_deg",
    ),
    Channel(
        name="heading",
        unit="deg",
        entity="/control/heading_deg",
        tolerance=1.0,
        min_step=0.1,
        fin="/control/rudder_deg",
        is_angle=True,
    ),
    Channel(
        name="yaw_rate",
        unit="deg/s",
        entity="/control/yaw_rate_deg_s",
        tolerance=0.2,
        min_step=0.05,
        fin="/control/rudder_deg",
    ),
)


@dataclass(frozen=True, slots=True, kw_only=True)
class StepResponse:
    """Measured response to one setpoint change (NaN where not measurable)."""

    channel: str
    unit: str
    t_step_s: float
    from_value: float
    to_value: float
    rise_time_s: float
    overshoot_pct: float
    settling_time_s: float
    settling_band: float  # in unit
    steady_state_error: float  # actual - target, in unit
    peak_fin_deg: float


@dataclass(frozen=True, slots=True)
class Series:
    """A scalar series read back from the recording, sorted by simulated time."""

    t: Vec  # s
    v: Vec  # n x number of series


@dataclass(frozen=True, slots=True, kw_only=True)
class Recorded:
    """What review reads of a recording: the series asked for and every event, by time."""

    series: dict[str, Series]
    events: list[RunEvent]


#: The RRD framing a recording is made of (rerun 0.41): a file header, then messages of a
#: header (kind, byte length: little-endian u64) and that many bytes.
RRD_MAGIC, RRD_FILE_HEADER_BYTES = b"RRF2", 12
_RRD_MESSAGE = struct.Struct("<QQ")


def whole_messages(data: bytes) -> int:
    """The length of the longest prefix of an RRD file's bytes made of whole messages."""
    pos = RRD_FILE_HEADER_BYTES
    while pos + _RRD_MESSAGE.size <= len(data):
        _, length = _RRD_MESSAGE.unpack_from(data, pos)
        end = pos + _RRD_MESSAGE.size + length
        if end > len(data):
            break
        pos = end
    return pos


def read_series(path: Path, entities: Sequence[str]) -> dict[str, Series]:
    """Read the temporal scalar series of ``entities`` (``read_recording``).

    Raises:
        ReviewError: the file does not exist or cannot be read as a recording.
    """
    return read_recording(path, entities).series


def read_recording(path: Path, entities: Sequence[str]) -> Recorded:
    """Read the temporal scalar series of ``entities`` and the events (one pass over the file).

    A recording cut inside a message (its SITL killed, or its disk full, while writing) is
    read up to that message, with one warning.

    Raises:
        ReviewError: the file does not exist or cannot be read as a recording.
    """
    path = Path(path)
    if not path.is_file():
        raise ReviewError(f"{path}: no such file")
    try:
        out, ended = _series(path, set(entities))
        if not ended:
            _log.warning("%s: the recording has no end (its SITL was killed?): read in full",
                         path)  # fmt: skip
        return out
    except Exception as e:  # the reader raises plain exceptions for foreign/corrupt files
        error = ReviewError(f"{path}: not a readable rerun recording ({e})")
    data = path.read_bytes()
    whole = whole_messages(data) if data.startswith(RRD_MAGIC) else 0
    if not RRD_FILE_HEADER_BYTES < whole < len(data):
        raise error
    with tempfile.TemporaryDirectory(prefix="remus-review-") as tmp:
        head = Path(tmp) / path.name
        head.write_bytes(data[:whole])
        try:
            out, _ = _series(head, set(entities))
        except Exception:
            raise error from None
    _log.warning("%s: the recording is cut inside a message (its SITL was killed while "
                 "writing?): read the %d of %d bytes before it", path, whole,
                 len(data))  # fmt: skip
    return out


def _series(path: Path, wanted: set[str]) -> tuple[Recorded, bool]:
    """``read_recording`` of a file the reader takes whole, and whether it has its end.

    Raises what the reader raises.
    """
    from rerun.chunk import RrdReader

    ts: dict[str, list[Vec]] = {e: [] for e in wanted}
    vs: dict[str, list[Vec]] = {e: [] for e in wanted}
    events: list[RunEvent] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        reader = RrdReader(path)
    ended = not any("no footer" in str(w.message) for w in caught)
    for ch in reader.stream():
        if ch.is_static:
            continue
        if ch.entity_path == EVENTS_ENTITY:
            events += _events(ch.to_record_batch())
            continue
        if ch.entity_path not in wanted:
            continue
        rb = ch.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names or "sim_time" not in rb.schema.names:
            continue
        ts[ch.entity_path].append(rb.column("sim_time").cast(pa.int64()).to_numpy() / 1e9)
        col = rb.column("Scalars:scalars")
        width = len(col[0]) if len(col) else 1
        vs[ch.entity_path].append(np.asarray(pc.list_flatten(col)).reshape(-1, width))
    out: dict[str, Series] = {}
    for name in wanted:
        if ts[name]:
            t, v = np.concatenate(ts[name]), np.concatenate(vs[name]).astype(np.float64)
            order = np.argsort(t, kind="stable")
            out[name] = Series(t[order], v[order])
    return Recorded(series=out, events=sorted(events, key=lambda e: e.t_s)), ended


def _events(rb: pa.RecordBatch) -> list[RunEvent]:
    """The ``/events`` rows of one chunk (a text log: level and text, at a simulated time)."""
    names = rb.schema.names
    if "TextLog:text" not in names or "sim_time" not in names:
        return []
    t = rb.column("sim_time").cast(pa.int64()).to_numpy() / 1e9
    texts = rb.column("TextLog:text").to_pylist()
    levels = rb.column("TextLog:level").to_pylist() if "TextLog:level" in names else []
    out = []
    for i, text in enumerate(texts):
        level = levels[i] if i < len(levels) else None
        out.append(RunEvent(t_s=float(t[i]), level=str((level or ["INFO"])[0]),
                            text=str((text or [""])[0])))  # fmt: skip
    return out


def _changes(sp: Vec, ch: Channel) -> list[int]:
    """Indices where the setpoint takes a new value (or the channel becomes active)."""
    finite = np.isfinite(sp)
    was_finite = np.concatenate(([False], finite[:-1]))
    moved = np.concatenate(([False], sp[1:] != sp[:-1]))
    idx: list[int] = []
    last = math.nan
    for i in np.flatnonzero(finite & (~was_finite | moved)):
        d = float(sp[i] - last)
        if ch.is_angle:
            d = (d + 180.0) % 360.0 - 180.0
        if not was_finite[i] or abs(d) >= ch.min_step:
            idx.append(int(i))
            last = float(sp[i])
    return idx


def _measure(
    t: Vec, y: Vec, fin: Vec | None, *, ch: Channel, y_from: float, y_to: float
) -> StepResponse:
    """Step-response figures of one segment (t from the step, y the actual values)."""
    if ch.is_angle:  # express y and the start relative to the target, without wrap jumps
        y = y_to + (y - y_to + 180.0) % 360.0 - 180.0
        y_from = y_to - ((y_to - y_from + 180.0) % 360.0 - 180.0)
    step = y_to - y_from
    band = max(SETTLE_FRACTION * abs(step), ch.tolerance)
    rise = overshoot = math.nan
    if abs(step) > 0:
        p = (y - y_from) / step
        i10, i90 = np.flatnonzero(p >= 0.1), np.flatnonzero(p >= 0.9)
        if len(i10) and len(i90):
            rise = float(t[i90[0]] - t[i10[0]])
        overshoot = max(0.0, float(p.max()) - 1.0) * 100.0
    outside = np.flatnonzero(np.abs(y - y_to) > band)
    if len(outside) == 0:
        settle = 0.0
    elif outside[-1] == len(y) - 1:
        settle = math.nan
    else:
        settle = float(t[outside[-1] + 1] - t[0])
    tail = t >= t[-1] - SS_WINDOW_S
    peak_fin = float(np.nanmax(np.abs(fin))) if fin is not None and len(fin) else math.nan
    return StepResponse(
        channel=ch.name,
        unit=ch.unit,
        t_step_s=float(t[0]),
        from_value=y_from,
        to_value=y_to,
        rise_time_s=rise,
        overshoot_pct=overshoot,
        settling_time_s=settle,
        settling_band=band,
        steady_state_error=float(np.mean(y[tail] - y_to)),
        peak_fin_deg=peak_fin,
    )


def channel_steps(ch: Channel, series: dict[str, Series]) -> list[StepResponse]:
    """Step responses of one channel from its setpoint/actual (and fin) series."""
    return channel_review(ch, series)[0]


def channel_review(
    ch: Channel, series: dict[str, Series]
) -> tuple[list[StepResponse], list[Tracking]]:
    """One channel's step responses, and its moving setpoints (``ground.review_tracking``)."""
    plot = series.get(ch.entity)
    if plot is None or len(plot.t) == 0 or plot.v.shape[1] < 2:
        return [], []
    t, sp, y = plot.t, plot.v[:, 0], plot.v[:, -1]
    fin_s = series.get(ch.fin) if ch.fin else None
    fin = None if fin_s is None else np.interp(t, fin_s.t, fin_s.v[:, -1])
    starts = _changes(sp, ch)

    def segment_end(j: int) -> int:
        """Where change j's segment ends: the next change, the channel inactive, the end."""
        i = starts[j]
        end = starts[j + 1] if j + 1 < len(starts) else len(t)
        inactive = np.flatnonzero(~np.isfinite(sp[i:end]))
        return i + int(inactive[0]) if len(inactive) else end

    def start_value(j: int) -> float:
        """What change j steps from: the setpoint before it, or the actual value (inactive)."""
        i = starts[j]
        if j > 0 and i > 0 and bool(np.isfinite(sp[i - 1])):
            return float(sp[starts[j - 1]])
        # Row i is recorded after the first step under the new setpoint: the value it steps
        # from is the row before (the recording has no row before the first step).
        return float(y[max(i - 1, 0)])

    tracks: list[Tracking] = []
    moving: set[int] = set()
    for a, b in runs(t[starts]):
        i, end = starts[a], segment_end(b)
        tracks.append(tracking(ch.name, ch.unit, t[i:end], sp[i:end], y[i:end],
                               None if fin is None else fin[i:end], from_value=start_value(a),
                               changes=b - a + 1, is_angle=ch.is_angle))  # fmt: skip
        moving.update(range(a, b + 1))
    out = []
    for j, i in enumerate(starts):
        if j in moving:
            continue
        end = segment_end(j)
        y_from = start_value(j)
        d = float(sp[i] - y_from)
        if abs((d + 180.0) % 360.0 - 180.0 if ch.is_angle else d) < ch.tolerance:
            continue  # a hold at the current value (e.g. mode entry), not a step
        out.append(
            _measure(
                t[i:end],
                y[i:end],
                None if fin is None else fin[i:end],
                ch=ch,
                y_from=float(y_from),
                y_to=float(sp[i]),
            )
        )
    return out, tracks


def review(path: Path) -> list[StepResponse]:
    """All step responses of a recording, ordered by time.

    Raises:
        ReviewError: unreadable file, or no SITL control series in it.
    """
    return review_file(path)[0]


def review_file(path: Path) -> tuple[list[StepResponse], NavErrorSummary | None]:
    """The step responses (by time) and the navigation error, if recorded (one read).

    Raises:
        ReviewError: unreadable file, or no SITL control series in it.
    """
    r = review_run(path)
    return r.steps, r.nav


@dataclass(frozen=True, slots=True, kw_only=True)
class RunReview:
    """A recording reviewed (``review_run``).

    Attributes:
        steps: The step responses, by time.
        tracking: The moving setpoints (guidance, ramps), by time.
        nav: The navigation error, if recorded.
        mission: The mission's items as they began and were done (``ground.review_mission``).
        warnings: The warnings and errors (events at ``WARN`` or above), by time.
    """

    steps: list[StepResponse]
    tracking: list[Tracking]
    nav: NavErrorSummary | None
    mission: list[MissionRow]
    warnings: list[RunEvent]


def review_run(path: Path) -> RunReview:
    """Everything ``remus-ground review`` reports of a recording (one read of the file).

    Raises:
        ReviewError: unreadable file, or no SITL control series in it.
    """
    entities = [c.entity for c in CHANNELS] + [c.fin for c in CHANNELS if c.fin]
    got = read_recording(path, [*entities, ERROR_ENTITY])
    series = got.series
    if not set(series) - {ERROR_ENTITY}:
        raise ReviewError(f"{path}: no /control/... series: not a remus-sitl recording")
    reviewed = [channel_review(c, series) for c in CHANNELS]
    steps = sorted((s for r in reviewed for s in r[0]), key=lambda s: s.t_step_s)
    tracks = sorted((m for r in reviewed for m in r[1]), key=lambda m: m.t_start_s)
    return RunReview(steps=steps, tracking=tracks, nav=nav_summary(series),
                     mission=mission_of(got.events), warnings=warnings_of(got.events))  # fmt: skip


def _fmt(x: float, spec: str = ".2f") -> str:
    return "-" if not math.isfinite(x) else format(x, spec)


def display_value(row: StepResponse | Tracking, value: float) -> float:
    """A value of a row as printed: headings in [0, 360) (``from_value`` is kept unwrapped)."""
    return value % 360.0 if row.channel == "heading" and math.isfinite(value) else value


def render_table(steps: Sequence[StepResponse]) -> str:
    """Plain-text table: one row per setpoint change; "-" = not reached / not applicable."""
    head = (
        "t [s]",
        "channel",
        "from -> to",
        "rise [s]",
        "overshoot [%]",
        "settle [s]",
        "band",
        "ss error",
        "peak fin [deg]",
    )
    rows = [
        (
            f"{s.t_step_s:.2f}",
            s.channel,
            f"{_fmt(display_value(s, s.from_value))} -> {_fmt(display_value(s, s.to_value))} "
            f"{s.unit}",
            _fmt(s.rise_time_s),
            _fmt(s.overshoot_pct, ".1f"),
            _fmt(s.settling_time_s),
            _fmt(s.settling_band, ".3g"),
            _fmt(s.steady_state_error, ".3f"),
            _fmt(s.peak_fin_deg, ".1f"),
        )
        for s in steps
    ]
    lines = text_table([head, *rows], left=(1,))
    note = (
        f"rise 10-90 %; settling band max({SETTLE_FRACTION:.0%} of step, tolerance); "
        f"ss error = mean(actual - target) over the last {SS_WINDOW_S:g} s"
    )
    return "\n".join([*lines, "", note])


def render_tracking(rows: Sequence[Tracking]) -> str:
    """The review's table of moving setpoints (``ground.review_tracking``)."""
    head = ("t [s]", "to [s]", "channel", "from -> to", "changes", "rms error", "max error",
            "peak fin [deg]")  # fmt: skip
    cells = [
        (f"{r.t_start_s:.2f}", f"{r.t_end_s:.2f}", r.channel,
         f"{_fmt(display_value(r, r.from_value))} -> {_fmt(display_value(r, r.to_value))} "
         f"{r.unit}", str(r.changes), _fmt(r.rms_error, ".3f"), _fmt(r.max_error, ".3f"),
         _fmt(r.peak_fin_deg, ".1f"))
        for r in rows
    ]  # fmt: skip
    note = (f"moving setpoints: {TRACK_MIN_CHANGES} or more changes each within "
            f"{TRACK_GAP_S:g} s (guidance, ramps); error = actual - setpoint")  # fmt: skip
    return "\n".join([*text_table([head, *cells], left=(2,)), "", note])


def viewer_command(*paths: Path) -> list[str]:
    """Command that opens ``paths`` in the rerun viewer of this environment (one viewer)."""
    exe = Path(sys.executable).parent / "rerun"
    files = [str(p) for p in paths]
    return [str(exe), *files] if exe.is_file() else [sys.executable, "-m", "rerun_cli", *files]


def _print_review(path: Path, r: RunReview) -> None:
    """One recording's review on stdout: steps, tracking, navigation, mission, warnings."""
    if r.steps or not r.tracking:
        print(render_table(r.steps) if r.steps else f"{path}: no setpoint changes")
    if r.tracking:
        print(render_tracking(r.tracking))
    if r.nav is not None:
        print(render_nav(r.nav))
    if r.mission:
        print(render_mission(r.mission))
    print(render_warnings(r.warnings))


def review_json(path: Path, r: RunReview | None, error: str | None = None) -> dict[str, Any]:
    """One recording's review as JSON-ready data (``--json``): SI and the tables' units.

    Every figure the tables print, by name (headings in [0, 360), as printed), with None
    where a table prints "-" (not reached, not applicable); a file that could not be
    reviewed has only ``recording`` and ``error``.
    """
    if r is None:
        return {"recording": str(path), "error": error}

    def clean(row: Any) -> dict[str, Any]:
        d = dataclasses.asdict(row)
        if isinstance(row, StepResponse | Tracking):  # as the tables print them
            d["from_value"] = display_value(row, row.from_value)
            d["to_value"] = display_value(row, row.to_value)
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}  # fmt: skip

    return {
        "recording": str(path),
        "steps": [clean(x) for x in r.steps],
        "tracking": [clean(x) for x in r.tracking],
        "navigation": None if r.nav is None else clean(r.nav),
        "mission": [clean(x) for x in r.mission],
        "warnings": [dataclasses.asdict(x) for x in r.warnings],
    }


def main_review(argv: Sequence[str] | None = None) -> int:
    """CLI entry: ``review RUN.rrd... [--open] [--fail-on-warnings]``; prints the reviews.

    Several recordings are reviewed in turn, each under a line naming it; one that cannot
    be read is one error line, and the others are still reviewed.

    Returns:
        0; 1 with ``--fail-on-warnings`` when a run has a warning or an error; 2 when a file
        cannot be reviewed or the viewer cannot start.
    """
    ap = argparse.ArgumentParser(
        prog="remus-ground review", description="Step-response table of a SITL recording."
    )
    ap.add_argument("recordings", type=Path, nargs="+", metavar="recording",
                    help="the .rrd files of remus-sitl runs")  # fmt: skip
    ap.add_argument("--open", action="store_true", help="also open them in the rerun viewer")
    ap.add_argument("--fail-on-warnings", action="store_true",
                    help="exit 1 when a run logged a warning or an error")  # fmt: skip
    ap.add_argument("--json", action="store_true",
                    help="print the reviews as one JSON array instead of tables")  # fmt: skip
    args = ap.parse_args(argv)
    paths: list[Path] = args.recordings
    code, readable, docs = 0, [], []
    for n, path in enumerate(paths):
        if len(paths) > 1 and not args.json:
            print(("\n" if n else "") + f"== {path}", flush=True)
        try:
            r = review_run(path)
        except ReviewError as e:
            print(f"remus-ground review: error: {e}", file=sys.stderr, flush=True)
            docs.append(review_json(path, None, str(e)))
            code = 2
            continue
        readable.append(path)
        if args.json:
            docs.append(review_json(path, r))
        else:
            _print_review(path, r)
        if args.fail_on_warnings and r.warnings:
            code = max(code, 1)
    if args.json:
        print(json.dumps(docs, indent=2))
    if args.open and readable:
        try:
            subprocess.Popen(viewer_command(*readable), start_new_session=True)
        except OSError as e:
            print(f"remus-ground review: error: cannot start the viewer: {e}", file=sys.stderr)
            return 2
    return code
