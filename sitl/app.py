"""Build the MAVLink vehicle a ``remus-sitl`` command line describes (files, sockets, recorder).

Start-up errors (a bad vehicle, gains or script file, a port in use, an unwritable recording)
are raised as the exceptions ``sitl.errors.is_startup_error`` knows, with sockets and the
recording closed again.
"""

from __future__ import annotations

import argparse
import logging
import math
import sys
import time
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

import autopilot as ap
from sitl import __version__
from sitl.core import SimConfig, Simulation
from sitl.mavlink.addressing import Ids
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.endpoints import DEFAULT_OUT_PORTS, UdpEndpoint, offset_spec, parse_url
from sitl.mavlink.link import LinkSet
from sitl.mavlink.param_store import ParamFileError, ParamStore, default_path
from sitl.mavlink.script import load_script
from sitl.mavlink.vehicle import MavlinkVehicle
from sitl.ocean import load_environment
from sitl.pacing import Pacing
from sitl.plant import VehicleFileError, load_vehicle
from sitl.vehicle.battery import load_battery

log = logging.getLogger("remus-sitl")
#: MAV_COMP_ID_AUTOPILOT1: the component id every client expects of the autopilot.
COMPID = 1


@dataclass(frozen=True, slots=True)
class App:
    """A built vehicle and how long to run it (None: until stopped)."""

    vehicle: MavlinkVehicle
    duration_steps: int | None


def build(args: argparse.Namespace, *, command_line: str = "") -> App:
    """The vehicle of parsed ``remus-sitl`` arguments, with its sockets open."""
    model = load_vehicle(args.vehicle)
    battery = load_battery(args.vehicle)
    gains = ap.load_gains(args.gains)
    environment = load_environment(args.environment) if args.environment else None
    specs = args.out or [parse_url(f"udpout:127.0.0.1:{p}") for p in DEFAULT_OUT_PORTS]
    if not args.out:
        specs = [offset_spec(s, args.instance) for s in specs]
    ids = Ids(args.sysid + args.instance, COMPID)
    config = SimConfig(home=args.home)
    script = load_script(args.script, dt=config.dt, target=(ids.sysid, ids.compid)) if (
        args.script) else ()  # fmt: skip
    store = _store(args)  # before any socket or file: a bad parameter file leaves nothing
    endpoints: list[UdpEndpoint] = []
    try:
        for spec in specs:
            endpoints.append(UdpEndpoint(spec))
        links = LinkSet(endpoints, ids=ids, dt=config.dt, available=set(ENCODERS),
                        signing_key=args.signing_key)  # fmt: skip
        recorder = _recorder(args, model=model, command_line=command_line, dt=config.dt)
    except BaseException:
        for ep in endpoints:
            ep.close()
        raise
    try:
        sim = Simulation(config, model=model, gains=gains, recorder=recorder, battery=battery,
                         environment=environment, seed=args.seed)  # fmt: skip
        vehicle = MavlinkVehicle(sim, links=links, ids=ids, boot_unix_s=time.time(),
                                 pacing=Pacing(speedup=args.speedup, paused=args.paused),
                                 script=script, store=store)  # fmt: skip
        vehicle.load_params()
    except ParamFileError:
        _abandon(recorder, links)
        raise
    except (ValueError, ArithmeticError) as exc:  # e.g. a vehicle file with X_uu > 0
        _abandon(recorder, links)
        raise VehicleFileError(
            f"{model.params.source}: vehicle model unusable ({type(exc).__name__}: {exc})"
        ) from None
    where = ", ".join(f"{s.url}" for s in specs)
    log.info("sysid %d on %s, speed-up %s, %s, %s, %s%s", ids.sysid, where,
             "max" if math.isinf(args.speedup) else f"{args.speedup:g}",
             getattr(recorder, "path", "no recording"),
             f"environment {args.environment} seed {args.seed}" if args.environment else
             "default environment",
             f"parameters {store.path}" if store.path else "no parameter file",
             ", MAVLink 2 signing on" if args.signing_key else "")  # fmt: skip
    steps = None if args.duration is None else round(args.duration / config.dt)
    return App(vehicle=vehicle, duration_steps=steps)


def _abandon(recorder: Any, links: LinkSet) -> None:
    """A start that failed once the recording was open: close both, and drop the recording.

    The run never started, so its file (the metadata alone) would only be a stray one.
    """
    try:
        recorder.close()
    finally:
        links.close()
        path = getattr(recorder, "path", None)
        if path is not None:
            Path(path).unlink(missing_ok=True)


def _store(args: argparse.Namespace) -> ParamStore:
    """The parameter file of the command line (``--params``, ``--no-params``, ``--wipe``)."""
    path = None if args.no_params else Path(args.params) if args.params else default_path(
        args.instance)  # fmt: skip
    if path is not None and not path.parent.is_dir():
        raise ParamFileError(f"cannot keep parameters in {path}: directory {path.parent} "
                             "does not exist")  # fmt: skip
    store = ParamStore(path)
    if args.wipe:
        store.wipe()
    store.read()  # a malformed file is a start-up error, not a surprise at the first set
    return store


def _recorder(args: argparse.Namespace, *, model: Any, command_line: str, dt: float) -> Any:
    from sitl import recording  # Recorder (and with it rerun) loads only when recording

    if args.no_record:
        return recording.NullRecorder()
    path = Path(args.record) if args.record else recording.default_recording_path(datetime.now())
    meta = {
        "version": __version__,
        "vehicle": model.params.source,
        "gains": args.gains or "default",
        "command line": command_line or " ".join(sys.argv),
    }
    if getattr(args, "environment", None):  # the default run's metadata stays as it was
        meta |= {"environment": args.environment, "seed": str(args.seed)}
    config = recording.config_from_args(args, model=model, dt=dt)  # i20: rate, live view, hull
    return recording.Recorder.open(path, metadata=meta, config=config)
