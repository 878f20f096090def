"""``remus-ground``: command-line ground control for ArduSub-compatible vehicles.

Every command connects to ``--url`` (default ``udpin:127.0.0.1:14550``, where the SITL sends
by default), does one thing and exits 0 on success. Errors are one line on stderr and a
non-zero exit code, never a traceback.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import signal
import sys
import threading
import time
from collections.abc import Sequence
from datetime import datetime
from pathlib import Path
from typing import Any

from ground.connection import signing_key
from ground.errors import GroundError, MissionError
from ground.telemetry import Telemetry
from ground.vehicle import Vehicle

DEFAULT_URL = "udpin:127.0.0.1:14550"
WATCH_PERIOD_S = 0.25  # wall
#: What ``status`` asks for (REQUEST_MESSAGE) so it has a complete picture at once, even of a
#: paused or slow vehicle: GLOBAL_POSITION_INT, ATTITUDE, VFR_HUD.
STATUS_MESSAGES = (33, 30, 74)
_CLEAR = "\x1b[H\x1b[2J"
_SETTERS = {
    "depth": ("set_depth", "M", "depth (m, positive down)", "depth {:g} m"),
    "heading": ("set_heading", "DEG", "heading (deg from north, clockwise)", "heading {:g} deg"),
    "yaw-rate": ("set_yaw_rate", "DEG_S", "yaw rate (deg/s, + starboard)", "yaw rate {:g} deg/s"),
    "pitch": ("set_pitch", "DEG", "pitch (deg, nose up +)", "pitch {:g} deg"),
    "speed": ("set_speed", "M_S", "speed through the water (m/s)", "speed {:g} m/s"),
    "rpm": ("set_rpm", "N", "propeller speed (rev/min)", "rpm {:g}"),
}  # fmt: skip


def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"not a finite number: {text!r}")
    return value


def _positive(text: str) -> float:
    value = _number(text)
    if value <= 0.0:
        raise argparse.ArgumentTypeError(f"want a number > 0, got {text!r}")
    return value


def _speedup(text: str) -> str:
    if text == "max":
        return text
    if _number(text) <= 0.0:
        raise argparse.ArgumentTypeError(f"want a positive number or max, got {text!r}")
    return text


def build_parser() -> argparse.ArgumentParser:
    """The argument parser (subcommand in ``args.command``)."""
    ap = argparse.ArgumentParser(
        prog="remus-ground", description="Ground control for ArduSub-compatible vehicles."
    )
    ap.add_argument("--url", default=DEFAULT_URL, help=f"pymavlink URL (default {DEFAULT_URL})")
    ap.add_argument("--timeout", type=_positive, default=10.0, metavar="S",
                    help="seconds to wait for the vehicle (default 10)")  # fmt: skip
    ap.add_argument("--signing-key", type=signing_key, metavar="KEY",
                    help="MAVLink 2 signing key: 64 hex digits or a passphrase")  # fmt: skip
    ap.add_argument("-v", "--verbose", action="store_true", help="log debug messages")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    sub.add_parser("status", help="print the vehicle's telemetry once")
    watch = sub.add_parser("watch", help="live telemetry view (Ctrl-C ends)")
    watch.add_argument("--for", dest="for_s", type=_positive, metavar="S",
                       help="stop after S wall seconds")  # fmt: skip
    for name in ("arm", "disarm"):
        p = sub.add_parser(name, help=f"{name} the vehicle")
        p.add_argument("--force", action="store_true", help="skip the vehicle's checks")
    sub.add_parser("mode", help="set the mode (ArduSub name, e.g. GUIDED)").add_argument("name")
    for name, (_, metavar, text, _fmt) in _SETTERS.items():
        sub.add_parser(name, help=f"set the {text}").add_argument("value", type=_number,
                                                                   metavar=metavar)  # fmt: skip
    goto = sub.add_parser("goto", help="go to a point at a depth (GUIDED: DO_REPOSITION)")
    goto.add_argument("a", type=_number, metavar="LAT", help="latitude (deg), or north (m)")
    goto.add_argument("b", type=_number, metavar="LON", help="longitude (deg), or east (m)")
    goto.add_argument("depth", type=_number, metavar="DEPTH", help="depth (m, positive down)")
    goto.add_argument("--of-home", action="store_true",
                      help="LAT LON are metres north and east of home")  # fmt: skip
    goto.add_argument("--speed", type=_positive, metavar="M_S",
                      help="speed on the way (m/s; default: the one in force)")  # fmt: skip
    goto.add_argument("--radius", type=_positive, metavar="M",
                      help="radius of the circle there (m; default: the vehicle's)")  # fmt: skip
    run = sub.add_parser("run", help="run a scenario file (exit 0: all checks passed)")
    run.add_argument("scenario", type=Path)
    run.add_argument(
        "--spawn",
        action="store_true",
        help="start a SITL for the run, in lock-step (repeatable results)",
    )
    run.add_argument(
        "--speedup",
        type=_speedup,
        default="max",
        metavar="X",
        help="with --spawn: the SITL's speed-up, a number or max (default max)",
    )
    run.add_argument(
        "--lockstep",
        action="store_true",
        help="without --spawn: pause a running remus-sitl and drive its time",
    )
    run.add_argument(
        "--replay",
        nargs=2,
        metavar=("CAMPAIGN", "RUN"),
        help="spawn run RUN of a campaign file (its vehicle, gains, ocean, seed) and fly the "
        "scenario against it, recorded (implies --spawn)",
    )
    run.add_argument("--junit", type=Path, metavar="PATH",
                     help="also write the results as JUnit XML to PATH (for CI)")  # fmt: skip
    rec = run.add_mutually_exclusive_group()
    rec.add_argument("--record", type=Path, metavar="PATH",
                     help="with --spawn: recording (default runs/<name>-<time>.rrd)")  # fmt: skip
    rec.add_argument("--no-record", action="store_true", help="with --spawn: do not record")
    _live_flags(run)  # i20: passed to the spawned SITL as they are
    mission = sub.add_parser("mission", help="mission transfer (QGC WPL 110 or .plan files)")
    msub = mission.add_subparsers(dest="mission_command", required=True, metavar="ACTION")
    msub.add_parser("upload", help="upload FILE").add_argument("file", type=Path)
    msub.add_parser("download", help="download to FILE").add_argument("file", type=Path)
    msub.add_parser("start", help="start the mission (AUTO)")
    param = sub.add_parser("param", help="read or set a parameter (e.g. a gain)")
    psub = param.add_subparsers(dest="param_command", required=True, metavar="ACTION")
    psub.add_parser("get", help="print NAME's value").add_argument("name")
    pset = psub.add_parser("set", help="set NAME to VALUE (confirmed by the echo)")
    pset.add_argument("name")
    pset.add_argument("value", type=_number)
    review = sub.add_parser("review", help="step-response tables of recordings")
    review.add_argument("recordings", type=Path, nargs="+", metavar="recording")
    review.add_argument("--open", action="store_true", help="also open the rerun viewer")
    review.add_argument("--fail-on-warnings", action="store_true",
                        help="exit 1 when a run logged a warning or an error")  # fmt: skip
    review.add_argument("--json", action="store_true",
                        help="print the reviews as one JSON array instead of tables")  # fmt: skip
    from ground.campaign.cli import add_parser as add_campaign  # light: no simulator import

    add_campaign(sub)
    return ap


def _live_flags(run: argparse.ArgumentParser) -> None:
    """The spawned SITL's recording flags: ``--view``, ``--connect``, ``--record-hz``, ..."""
    live = run.add_mutually_exclusive_group()
    live.add_argument(
        "--view", nargs="?", const="", metavar="PORT",
        help="with --spawn: also stream to a local rerun viewer (127.0.0.1, default port 9876)",
    )  # fmt: skip
    live.add_argument(
        "--connect", metavar="URL", help="with --spawn: also stream to a running rerun viewer"
    )
    run.add_argument(
        "--record-hz", metavar="N", help="with --spawn: record the time series at N Hz"
    )
    run.add_argument(
        "--record-process", action="store_true",
        help="with --spawn: the SITL writes its recording in a process of its own",
    )  # fmt: skip


def _live_args(args: argparse.Namespace) -> list[str]:
    """The SITL arguments of the live-view flags (the SITL checks their values)."""
    out = [] if args.view is None else ["--view", *([args.view] if args.view else [])]
    out += ["--connect", args.connect] if args.connect else []
    out += ["--record-hz", args.record_hz] if args.record_hz else []
    return out + (["--record-process"] if args.record_process else [])


def render(tel: Telemetry, url: str) -> str:
    """A multi-line human view of the telemetry."""

    def num(value: float | None, fmt: str, unit: str) -> str:
        return "-" if value is None else f"{value:{fmt}} {unit}"

    def target(value: float | None, fmt: str, unit: str) -> str:
        return "" if value is None else f"   (target {value:{fmt}} {unit})"

    rows = [
        ("link", url),
        ("time", f"{tel.time_boot_s:.2f} s (vehicle, simulated)"),
        ("mode", f"{tel.mode} ({'ARMED' if tel.armed else 'disarmed'})"),
        ("depth", num(tel.depth_m, ".2f", "m") + target(tel.depth_target_m, ".2f", "m")),
        ("heading", num(tel.heading_deg, ".1f", "deg")
         + target(tel.heading_target_deg, ".1f", "deg")),
        ("pitch", num(tel.pitch_deg, ".2f", "deg") + target(tel.pitch_target_deg, ".2f", "deg")),
        ("roll", num(tel.roll_deg, ".2f", "deg")),
        ("yaw rate", num(tel.yaw_rate_deg_s, ".2f", "deg/s")
         + target(tel.yaw_rate_target_deg_s, ".2f", "deg/s")),
        ("speed", num(tel.speed_m_s, ".2f", "m/s")),
        ("rpm", num(tel.rpm, ".0f", "rpm") if tel.rpm is not None
         else num(tel.throttle_pct, ".0f", "% throttle")),
        ("position", "-" if tel.lat_deg is None else f"{tel.lat_deg:.7f}, {tel.lon_deg:.7f}"),
        ("message", tel.last_statustext or "-"),
    ]  # fmt: skip
    return "\n".join(f"{k:<9} {v}" for k, v in rows)


def _connect(args: argparse.Namespace) -> Vehicle:
    return Vehicle.connect(args.url, timeout_s=args.timeout, signing_key=args.signing_key)


def _complete(tel: Telemetry) -> bool:
    return tel.depth_m is not None and tel.heading_deg is not None and tel.speed_m_s is not None


def _status(vehicle: Vehicle) -> int:
    for msgid in STATUS_MESSAGES:
        with contextlib.suppress(GroundError):  # not every vehicle answers every request
            vehicle.request_message(msgid)
    deadline = time.monotonic() + vehicle.ack_timeout_s  # its streams then fill the gaps
    while not _complete(vehicle.telemetry) and time.monotonic() < deadline:
        time.sleep(0.05)
    print(render(vehicle.telemetry, vehicle.url))
    return 0


def _watch(vehicle: Vehicle, for_s: float | None) -> int:
    end = None if for_s is None else time.monotonic() + for_s
    try:
        while end is None or time.monotonic() < end:
            frame = render(vehicle.telemetry, vehicle.url)
            print(f"{_CLEAR}{frame}\n\n(Ctrl-C to quit)", flush=True)
            time.sleep(WATCH_PERIOD_S)
    except KeyboardInterrupt:
        print()
    return 0


def _check_files(args: argparse.Namespace) -> None:
    """A mission file read, or the folder it goes to, before waiting for a vehicle.

    Raises:
        MissionError: The file to upload is not a mission, or the download has nowhere to go.
    """
    if args.command != "mission":
        return
    from ground import mission

    if args.mission_command == "upload":
        mission.load_file(args.file)
    elif args.mission_command == "download" and not args.file.parent.is_dir():
        raise MissionError(f"cannot download to {args.file}: directory "
                           f"{args.file.parent} does not exist")  # fmt: skip


def _command(args: argparse.Namespace) -> int:
    _check_files(args)
    vehicle = _connect(args)
    with vehicle:
        cmd = args.command
        if cmd == "status":
            return _status(vehicle)
        if cmd == "watch":
            return _watch(vehicle, args.for_s)
        if cmd in ("arm", "disarm"):
            getattr(vehicle, cmd)(force=args.force)
            print(f"{cmd}ed" if cmd == "arm" else "disarmed")
        elif cmd == "mode":
            vehicle.set_mode(args.name)
            print(f"mode {vehicle.telemetry.mode}")
        elif cmd in _SETTERS:
            method, _, _, fmt = _SETTERS[cmd]
            done = getattr(vehicle, method)(args.value)
            what = fmt.format(args.value)
            print(f"{what} accepted" if done.confirmed else f"{what} {done}")
        elif cmd == "goto":
            from ground.runner import fly_to
            from ground.scenario import Goto

            goto = Goto(point=(args.a, args.b), of_home=args.of_home, depth_m=args.depth,
                        speed_m_s=args.speed, radius_m=args.radius)  # fmt: skip
            done = fly_to(vehicle, goto)
            print(f"{goto.describe()} {'accepted' if done.confirmed else done}")
        elif cmd == "param" and args.param_command == "get":
            print(f"{args.name} = {vehicle.get_param(args.name):g}")
        elif cmd == "param":
            print(f"{args.name} = {vehicle.set_param(args.name, args.value):g}")
        elif args.mission_command == "upload":
            print(f"uploaded {vehicle.upload_mission(args.file)} items from {args.file}")
        elif args.mission_command == "download":
            print(f"downloaded {vehicle.download_mission(args.file)} items to {args.file}")
        else:
            vehicle.start_mission()
            print("mission started")
    return 0


FREE_RUNNING_NOTE = (
    "remus-ground: note: running free against a vehicle that was already running: when each "
    "command lands in simulated time, and so the results, depend on timing (use --spawn, or "
    "--lockstep with remus-sitl, for repeatable results)"
)


def _run(args: argparse.Namespace) -> int:
    from ground import runner, scenario  # only this command needs them

    plan = scenario.load(args.scenario)
    _check_writable(args.junit)  # before a run of minutes, not after it
    if args.replay:
        from ground.campaign.cli import replay_args

        module, extra = replay_args(Path(args.replay[0]), args.replay[1])
        return _run_spawned(args, plan, module=module, extra=extra)
    if args.spawn:
        return _run_spawned(args, plan)
    if args.speedup != "max" or args.record or args.no_record:
        raise ValueError("--speedup, --record and --no-record go with --spawn")
    if _live_args(args):  # i20
        raise ValueError("--view, --connect, --record-hz and --record-process go with --spawn")
    with _connect(args) as vehicle:
        if args.lockstep:
            vehicle.pause()
        else:
            print(FREE_RUNNING_NOTE, file=sys.stderr, flush=True)
        try:
            report = runner.Runner(vehicle, plan, out=sys.stdout, progress=sys.stderr).run()
        finally:
            if args.lockstep:
                vehicle.resume()
    print("\n" + runner.summary_table(report))
    _write_junit(args.junit, report)
    return 0 if report.passed else 1


def _check_writable(path: Path | None) -> None:
    """Raise ValueError now if a report cannot be written to ``path`` (None: no report)."""
    if path is None:
        return
    if path.is_dir() or not path.parent.is_dir():
        raise ValueError(f"--junit {path}: not a file in an existing directory")
    if not os.access(path.parent, os.W_OK) or (path.exists() and not os.access(path, os.W_OK)):
        raise ValueError(f"--junit {path}: not writable")


def _write_junit(path: Path | None, report: Any) -> None:
    """Write the run's JUnit XML report to ``path`` (None: none), and say where."""
    if path is None:
        return
    from ground import runner

    try:
        path.write_text(runner.junit_xml(report), encoding="utf-8")
    except OSError as exc:  # the run's table above stands; only the file is missing
        print(f"remus-ground: error: cannot write --junit {path}: {exc}", file=sys.stderr)
        return
    print(f"JUnit report: {path}")


def _run_spawned(
    args: argparse.Namespace, plan: Any, *, module: str = "sitl", extra: Sequence[str] = ()
) -> int:
    """Spawn ``python -m MODULE`` (remus-sitl, or a campaign run's vehicle) and fly ``plan``."""
    from ground import runner, spawn

    if args.lockstep:
        raise ValueError("--spawn runs in lock-step already; --lockstep is for a running SITL")
    # A campaign run's vehicle (``extra``) has the scenario's --home and --environment already
    # (``ground.campaign.spec``): the campaign sets the vehicle, the scenario's args are not
    # given again.
    sitl_args = () if extra else plan.sitl_args
    record = None
    if not args.no_record:
        stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
        name = f"{plan.name}-run{args.replay[1]}" if args.replay else plan.name
        record = args.record or Path("runs") / f"{name}-{stamp}.rrd"
        record.parent.mkdir(parents=True, exist_ok=True)
        record = record.resolve()

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    sim = spawn.spawn_sitl(record=record,
                           extra_args=[*sitl_args, *extra, *_live_args(args)],  # i20
                           speedup=args.speedup, lockstep=True, progress=say,
                           module=module)  # fmt: skip
    print(f"SITL pid {sim.process.pid}: {' '.join(sim.command[1:])}", flush=True)
    try:
        report = runner.Runner(sim.vehicle, plan, out=sys.stdout, progress=sys.stderr).run()
    finally:
        code = sim.stop()
    print("\n" + runner.summary_table(report))
    _write_junit(args.junit, report)
    if code != 0:
        print(f"SITL exited with code {code}: {sim.log_tail().splitlines()[-1:]}")
    print(f"recording: {record}" if record else "recording: none (--no-record)")
    if record and extra:
        print(f"open it: rerun {record}")
    return 0 if report.passed and code == 0 else 1


def _dispatch(args: argparse.Namespace) -> int:
    if args.command == "campaign":
        from ground.campaign.cli import main_campaign  # pulls in the simulator

        return main_campaign(args)
    if args.command == "review":
        from ground.review import main_review  # pulls in rerun and pyarrow

        flags = (["--open"] * args.open + ["--fail-on-warnings"] * args.fail_on_warnings
                 + ["--json"] * args.json)  # fmt: skip
        return main_review([*(str(p) for p in args.recordings), *flags])
    if args.command == "run":
        return _run(args)
    return _command(args)


def _interrupt(signum: int, frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``remus-ground``; returns the exit code.

    SIGTERM and SIGHUP (``kill``, a CI job's timeout, a closed terminal) end it as Ctrl-C does:
    a spawned SITL stopped, a campaign's rows saved and its workers ended.
    """
    args = build_parser().parse_args(argv)
    held = {}
    if threading.current_thread() is threading.main_thread():
        held = {s: signal.signal(s, _interrupt) for s in (signal.SIGTERM, signal.SIGHUP)}
    try:
        return _main(args)
    finally:
        for s, handler in held.items():
            signal.signal(s, handler)


def _main(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.DEBUG if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")  # fmt: skip
    try:
        return _dispatch(args)
    except KeyboardInterrupt:
        print("remus-ground: interrupted", file=sys.stderr)
        return 130
    except (GroundError, ValueError, OSError, NotImplementedError) as exc:
        print(f"remus-ground: error: {exc}", file=sys.stderr)
        return 1
    except Exception as exc:  # a bug: still one line, the type names it
        print(f"remus-ground: internal error: {type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
