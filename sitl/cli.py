"""``remus-sitl``: run the REMUS 100 SITL, an ArduSub-compatible MAVLink vehicle on UDP.

remus-sitl                                   # surface at home, disarmed, MANUAL, real time
remus-sitl --speedup max --duration 600 --no-record
remus-sitl --out udpin:127.0.0.1:14551 -I 1  # second vehicle: ports +10, sysid 2
remus-sitl --wipe                            # forget the parameters kept in remus-sitl-I0.parm
remus-sitl --environment coastal_survey --seed 7   # currents, seafloor, sensors, navigation
remus-sitl --build-kernels                   # once: compile the kernels for a faster start
"""

from __future__ import annotations

import argparse
import hashlib
import logging
import math
import sys

from sitl import __version__, aot
from sitl.geo import DEFAULT_HOME, Home
from sitl.mavlink.endpoints import EndpointError, EndpointSpec, parse_url
from sitl.recording import options as recording_options  # i20 (no rerun import)
from sitl.stopping import stop_flag

log = logging.getLogger("remus-sitl")

#: The default home as the command line writes it.
DEFAULT_HOME_TEXT = (f"{DEFAULT_HOME.lat_deg},{DEFAULT_HOME.lon_deg},{DEFAULT_HOME.alt_m:g},"
                     f"{math.degrees(DEFAULT_HOME.heading):g}")  # fmt: skip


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


def _seed(text: str) -> int:
    try:
        value = int(text, 0)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"want an integer >= 0, got {text!r}")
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
        default=DEFAULT_HOME,
        help=f"LAT,LON,ALT,HEADING of home at the surface (default {DEFAULT_HOME_TEXT})",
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
    p.add_argument(
        "--environment",
        metavar="FILE|NAME",
        help="ocean: an environment TOML file or a shipped one (coastal_survey, shelf_edge); "
        "default still, bottomless water with perfect sensors",
    )
    p.add_argument(
        "--seed",
        type=_seed,
        default=0,
        help="run seed: every random draw of the ocean (current variation, sensor noise)",
    )
    p.add_argument("--duration", type=_duration, help="exit after this much simulated time (s)")
    p.add_argument("--script", help="JSON file of MAVLink messages at simulated times")
    prm = p.add_mutually_exclusive_group()
    prm.add_argument(
        "--params",
        metavar="PATH.parm",
        help="parameter file: values set through "
        "PARAM_SET are kept there between runs (default remus-sitl-I<N>.parm in "
        "the working directory, as ArduPilot's SITL keeps eeprom.bin)",
    )
    prm.add_argument("--no-params", action="store_true", help="keep no parameters between runs")
    p.add_argument(
        "-w",
        "--wipe",
        action="store_true",
        help="start from the default parameters (delete the parameter file)",
    )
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
    p.add_argument(
        "--build-kernels",
        action="store_true",
        help="compile the kernels ahead of time into the user cache (REMUS_KERNEL_DIR) for a "
        "start without numba, and exit (needs a C compiler; docs/performance.md)",
    )
    p.add_argument("--lifeline", action="store_true",
                   help="stop when standard input closes: for a program that starts this SITL "
                   "with a pipe as its input (the pytest fixture, --spawn); when it ends, even "
                   "killed, the SITL stops and closes its recording")  # fmt: skip
    p.add_argument("--log-level", default="INFO", choices=["DEBUG", "INFO", "WARNING", "ERROR"])
    p.add_argument("--version", action="version", version=f"remus-sitl {__version__}")
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the SITL; returns the exit code (0 clean, 1 start-up failure, 2 usage)."""
    parser = build_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=args.log_level, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s")  # fmt: skip
    if args.build_kernels:
        from sitl import aot_build

        return aot_build.main([])
    if aot.status:
        log.info("%s", aot.status)
    if not 0 <= args.instance <= 100 or not 1 <= args.sysid + args.instance <= 255:
        parser.error("instance 0..100 and sysid + instance within 1..255")
    recording_options.check_arguments(parser, args)  # i20
    stop = stop_flag(lifeline=args.lifeline)
    from sitl.app import build
    from sitl.errors import is_startup_error

    try:
        app = build(args, command_line=" ".join(sys.argv))
    except Exception as exc:  # start-up errors are one clear line, never a traceback
        if not is_startup_error(exc):
            raise
        print(f"remus-sitl: error: {exc}", file=sys.stderr)
        return 1
    from sitl.loop import run

    vehicle = app.vehicle
    try:
        result = run(vehicle, stop=stop, duration_steps=app.duration_steps)
    finally:
        vehicle.close()
    rtf = result.steps * vehicle.dt / result.wall_s if result.wall_s > 0 else math.inf
    log.info("stopped at t=%.2f s after %.2f s wall (real-time factor %.1f)",
             vehicle.t, result.wall_s, rtf)  # fmt: skip
    return 0
