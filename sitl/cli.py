"""``remus-sitl``: run the REMUS 100 SITL, an ArduSub-compatible MAVLink vehicle on UDP.

remus-sitl                                   # surface at home, disarmed, MANUAL, real time
remus-sitl --speedup max --duration 600 --no-record
remus-sitl --out udpin:127.0.0.1:14551 -I 1  # second vehicle: ports +10, sysid 2
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
import signal
import sys
import threading
import time
from datetime import datetime
from pathlib import Path
from typing import Any

from sitl import __version__
from sitl.endpoints import DEFAULT_OUT_PORTS, EndpointError, EndpointSpec, parse_url
from sitl.recording import options as recording_options  # i20 (no rerun import)
from sitl.telemetry import Home

log = logging.getLogger("remus-sitl")

#: ArduSub autotest start location (Tools/autotest/ardusub.py): lat, lon, alt m, heading deg.
DEFAULT_HOME = "33.810313,-118.393867,0,185"


def _home(text: str) -> Home:
    parts = text.split(",")
    try:
        lat, lon, alt, hdg = (float(v) for v in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"want LAT,LON,ALT,HEADING (deg, deg, m, deg), got {text!r}"
        ) from None
    if not (abs(lat) <= 90 and abs(lon) <= 180 and math.isfinite(alt) and math.isfinite(hdg)):
        raise argparse.ArgumentTypeError(f"home {text!r} out of range")
    return Home(lat_deg=lat, lon_deg=lon, alt_m=alt, heading=math.radians(hdg))


def _speedup(text: str) -> float:
    if text.lower() in ("max", "inf", "0"):
        return math.inf
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"want a number > 0 or 'max', got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"want a number > 0 or 'max', got {text!r}")
    return value


def _url(text: str) -> EndpointSpec:
    try:
        return parse_url(text)
    except EndpointError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def _duration(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value >= 0):
        raise argparse.ArgumentTypeError(f"want simulated seconds >= 0, got {text!r}")
    return value


def signing_key(text: str) -> bytes:
    """``--signing-key``: 64 hex digits are the 32-byte key; anything else is a passphrase.

    A passphrase is hashed with SHA-256 (as MAVProxy's ``signing setup`` and
    ``remus-ground --signing-key`` do), so both sides accept the same text.
    """
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) == 32:
        return key
    if not text:
        raise argparse.ArgumentTypeError("want 64 hex digits or a non-empty passphrase")
    return hashlib.sha256(text.encode()).digest()


def build_parser() -> argparse.ArgumentParser:
    """The command-line interface."""
    p = argparse.ArgumentParser(prog="remus-sitl", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument(
        "--home",
        type=_home,
        default=_home(DEFAULT_HOME),
        help=f"LAT,LON,ALT,HEADING of home at the surface (default {DEFAULT_HOME})",
    )
    p.add_argument(
        "--speedup",
        type=_speedup,
        default=1.0,
        help="1 = real time, N = N times faster, max = as fast as possible",
    )
    p.add_argument(
        "--out",
        type=_url,
        action="append",
        metavar="URL",
        help="udpout:HOST:PORT or udpin:HOST:PORT, repeatable (default udpout "
        "127.0.0.1:14550 and 127.0.0.1:14540)",
    )
    p.add_argument(
        "-I", "--instance", type=int, default=0, help="instance N: default ports +10*N, sysid +N"
    )
    p.add_argument("--sysid", type=int, default=1, help="MAVLink system id (before -I offset)")
    p.add_argument(
        "--paused",
        action="store_true",
        help="start with simulated time stopped; advance it with the SIM_STEP parameter "
        "(lock-step) or let it run with SIM_PAUSE=0",
    )
    p.add_argument("--vehicle", help="vehicle TOML file (default REMUS 100)")
    p.add_argument("--gains", help="autopilot gains TOML file (default shipped gains)")
    p.add_argument("--duration", type=_duration, help="exit after this much simulated time (s)")
    p.add_argument("--script", help="JSON file of MAVLink messages at simulated times")
    rec = p.add_mutually_exclusive_group()
    rec.add_argument("--record", metavar="PATH.rrd", help="recording file (default timestamped)")
    rec.add_argument("--no-record", action="store_true", help="do not record")
    recording_options.add_arguments(p)  # i20: --view, --connect, --record-hz
    p.add_argument(
        "--signing-key",
        type=signing_key,
        metavar="KEY",
        help="MAVLink 2 signing: 64 hex digits or a passphrase (SHA-256); telemetry is signed, "
        "unsigned or wrongly signed input is refused (STAT_BADSIG)",
    )
    p.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"])
    p.add_argument("--version", action="version", version=f"remus-sitl {__version__}")
    return p


class _Stop:
    """Stop flag set by SIGINT/SIGTERM (async-signal safe: a plain attribute write)."""

    def __init__(self) -> None:
        self.flag = threading.Event()

    def is_set(self) -> bool:
        return self.flag.is_set()

    def __call__(self, signum: int, frame: Any) -> None:
        self.flag.set()


def main(argv: list[str] | None = None) -> int:
    """Run the SITL; returns the exit code (0 clean, 1 start-up failure, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s")  # fmt: skip
    if not 0 <= args.instance <= 100 or not 1 <= args.sysid + args.instance <= 255:
        parser.error("instance 0..100 and sysid + instance within 1..255")
    recording_options.check_arguments(parser, args)  # i20
    stop = _Stop()
    signal.signal(signal.SIGINT, stop)
    signal.signal(signal.SIGTERM, stop)
    try:
        sim, duration_steps = _build(args)
    except Exception as exc:  # start-up errors are one clear line, never a traceback
        from sitl.errors import is_startup_error

        if not is_startup_error(exc):
            raise
        print(f"remus-sitl: error: {exc}", file=sys.stderr)
        return 1
    from sitl.loop import run

    try:
        result = run(sim, stop=stop, duration_steps=duration_steps)
    finally:
        sim.close()
    rtf = result.steps * sim.dt / result.wall_s if result.wall_s > 0 else math.inf
    log.info("stopped at t=%.2f s after %.2f s wall (real-time factor %.1f)",
             sim.t, result.wall_s, rtf)  # fmt: skip
    return 0


def _build(args: argparse.Namespace) -> tuple[Any, int | None]:
    import autopilot as ap
    from sitl.endpoints import UdpEndpoint, offset_spec
    from sitl.link import LinkSet
    from sitl.plant import load_vehicle
    from sitl.script import load_script
    from sitl.sim import Sim, SimConfig
    from sitl.telemetry import ENCODERS

    model = load_vehicle(args.vehicle)
    gains = ap.load_gains(args.gains)
    specs = args.out or [parse_url(f"udpout:127.0.0.1:{p}") for p in DEFAULT_OUT_PORTS]
    if not args.out:
        specs = [offset_spec(s, args.instance) for s in specs]
    sysid = args.sysid + args.instance
    config = SimConfig(home=args.home, sysid=sysid, boot_unix_s=time.time(),
                       speedup=args.speedup, paused=args.paused)  # fmt: skip
    script = load_script(args.script, dt=config.dt, target=(sysid, 1)) if args.script else ()
    endpoints: list[UdpEndpoint] = []
    try:
        for spec in specs:
            endpoints.append(UdpEndpoint(spec))
        links = LinkSet(endpoints, ids=(sysid, 1), dt=config.dt,
                        available=set(ENCODERS) | {42},
                        signing_key=args.signing_key)  # fmt: skip
        recorder = _recorder(args, model=model, dt=config.dt)  # i20: dt for --record-hz
    except BaseException:
        for ep in endpoints:
            ep.close()
        raise
    try:
        sim = Sim(config, model=model, gains=gains, links=links, recorder=recorder,
                  script=script)  # fmt: skip
    except (ValueError, ArithmeticError) as exc:  # e.g. a vehicle file with X_uu > 0
        from sitl.plant import VehicleFileError

        recorder.close()
        links.close()
        raise VehicleFileError(
            f"{model.params.source}: vehicle model unusable ({type(exc).__name__}: {exc})"
        ) from None
    where = ", ".join(f"{s.url}" for s in specs)
    log.info("sysid %d on %s, speed-up %s, %s%s", sysid, where,
             "max" if math.isinf(args.speedup) else f"{args.speedup:g}",
             getattr(recorder, "path", "no recording"),
             ", MAVLink 2 signing on" if args.signing_key else "")  # fmt: skip
    steps = None if args.duration is None else round(args.duration / config.dt)
    return sim, steps


def _recorder(args: argparse.Namespace, *, model: Any, dt: float) -> Any:
    from sitl import recording  # Recorder (and with it rerun) loads only when recording

    if args.no_record:
        return recording.NullRecorder()

    path = Path(args.record) if args.record else recording.default_recording_path(datetime.now())
    meta = {
        "version": __version__,
        "vehicle": model.params.source,
        "gains": args.gains or "default",
        "command line": " ".join(sys.argv),
    }
    config = recording.config_from_args(args, model=model, dt=dt)  # i20
    return recording.Recorder.open(path, metadata=meta, config=config)
