"""A campaign run's vehicle: remus-sitl's MAVLink vehicle, built from one run of a campaign.

The same function builds it for both ways a campaign runs, so both see the same vehicle:

* headless (the default): in this process, behind an in-process link
  (:mod:`ground.campaign.inprocess`), no sockets;
* ``--sitl`` and ``remus-ground run ... --replay``: as a SITL process over UDP,
  ``python -m ground.campaign.host --campaign FILE --run N`` plus remus-sitl's options
  (``--out``, ``--paused``, ``--speedup``, ``--record``/``--no-record``, ``--signing-key``),
  run by remus-sitl's own loop (``sitl.loop``).

The vehicle is remus-sitl's ``MavlinkVehicle`` with the run's plant, the nominal model for
the autopilot to invert, its gains, ocean, seed and start, and the GCS failsafe off: its
heartbeat timeout is wall time, so on a loaded machine it would make a run's result depend
on the load (a campaign's ground station is part of the run and never goes away). It also
measures what only the simulation knows, the navigation error (the true position against
the vehicle's estimate, :class:`NavProbe`); the process writes it to ``--nav-out`` when it
stops.
"""

from __future__ import annotations

import argparse
import json
import logging
import math
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from ground.campaign.plan import draw_run, run_setup
from ground.campaign.spec import load_campaign
from ground.campaign.targets import RunSetup
from ground.errors import GroundError
from sitl import __version__
from sitl.core import Recorder, Settings, SimConfig, Simulation
from sitl.mavlink.addressing import Ids
from sitl.mavlink.encoders import ENCODERS
from sitl.mavlink.endpoints import UdpEndpoint
from sitl.mavlink.link import LinkSet
from sitl.mavlink.vehicle import MavlinkVehicle
from sitl.pacing import Pacing
from sitl.plant import VehicleModel
from sitl.recording import options as recording_options
from sitl.vehicle.failsafe import GcsAction, GcsFailsafe

log = logging.getLogger("remus-sitl")
#: The vehicle's MAVLink ids (remus-sitl's defaults: sysid 1, MAV_COMP_ID_AUTOPILOT1).
SYSID, COMPID = 1, 1
#: How often the navigation error is sampled (steps; 0.1 s at dt = 0.01 s).
NAV_PROBE_STEPS = 10


@dataclass(frozen=True, slots=True, kw_only=True)
class NavError:
    """Horizontal navigation error over a run: |true - estimated| north/east position (m)."""

    max_m: float
    rms_m: float
    final_m: float


class NavProbe:
    """The navigation error sampled every ``NAV_PROBE_STEPS`` steps (phase-locked to k = 0)."""

    def __init__(self) -> None:
        self._max = self._sum2 = self._last = 0.0
        self._count = 0

    def sample(self, sim: Simulation) -> None:
        """Take a sample if this step is due."""
        if sim.k % NAV_PROBE_STEPS:
            return
        err = sim.nav_error_m()
        self._max = max(self._max, err)
        self._sum2 += err * err
        self._count += 1
        self._last = err

    def result(self) -> NavError:
        """The error so far (zeros before the first sample)."""
        rms = math.sqrt(self._sum2 / self._count) if self._count else 0.0
        return NavError(max_m=self._max, rms_m=rms, final_m=self._last)


class CampaignVehicle(MavlinkVehicle):
    """remus-sitl's MAVLink vehicle plus the navigation-error probe."""

    def __init__(self, sim: Simulation, **kwargs: Any) -> None:
        super().__init__(sim, **kwargs)
        self.probe = NavProbe()

    def step(self, max_steps: int = 1) -> int:
        """Physics steps as remus-sitl runs them, then the probe.

        A block of steps ends at every probe instant, so the samples do not depend on how
        the loop groups the steps.
        """
        to_probe = NAV_PROBE_STEPS - self.sim.k % NAV_PROBE_STEPS
        ran = super().step(min(max_steps, to_probe))
        self.probe.sample(self.sim)
        return ran


def build_simulation(run: RunSetup, *, recorder: Recorder | None = None) -> Simulation:
    """The run's simulation core: dispersed plant, nominal inversion model, ocean, start."""
    plant = VehicleModel(run.plant)
    start = None  # at rest and level at the surface, heading home.heading
    if run.initial_depth_m is not None:
        start = plant.initial_state(depth_m=run.initial_depth_m, heading_rad=run.home.heading)
    settings = Settings(gcs_failsafe=GcsFailsafe(action=GcsAction.DISABLED))
    return Simulation(
        SimConfig(home=run.home), model=plant, gains=run.gains, recorder=recorder,
        settings=settings, battery=run.battery, inversion_model=VehicleModel(run.inversion),
        environment=run.environment, seed=run.seed, initial_state=start,
    )  # fmt: skip


def build_vehicle(
    run: RunSetup, endpoints: Sequence[UdpEndpoint], *, paused: bool = True,
    speedup: float = math.inf, recorder: Recorder | None = None, signing_key: bytes | None = None,
) -> CampaignVehicle:  # fmt: skip
    """The run's MAVLink vehicle on ``endpoints`` (kernels loaded: ready for a HEARTBEAT).

    Args:
        run: The run's setup.
        endpoints: Where it speaks MAVLink (UDP, or an in-process endpoint).
        paused: Start with simulated time stopped (lock-step), as ``--paused``.
        speedup: Steps' pacing once running (math.inf: as fast as possible).
        recorder: Where to record each step, or None.
        signing_key: MAVLink 2 signing key, or None.
    """
    pacing = Pacing(speedup=speedup, paused=paused)
    sim = build_simulation(run, recorder=recorder)
    ids = Ids(SYSID, COMPID)
    links = LinkSet(endpoints, ids=ids, dt=sim.dt, available=set(ENCODERS),
                    signing_key=signing_key)  # fmt: skip
    vehicle = CampaignVehicle(sim, links=links, ids=ids, pacing=pacing)
    sim.warm_up()
    return vehicle


# -- the SITL process -----------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """remus-sitl's options a spawned SITL takes, plus the run to build."""
    from sitl.cli import build_parser as sitl_parser

    p = sitl_parser()
    p.prog = "python -m ground.campaign.host"
    p.description = "A campaign run's vehicle as a SITL (remus-sitl's MAVLink vehicle)."
    p.add_argument("--campaign", required=True, type=Path, help="campaign file")
    p.add_argument("--run", required=True, type=int, help="run index (0-based)")
    p.add_argument("--nav-out", type=Path, help="write the navigation error here on exit")
    return p


def _recorder(args: argparse.Namespace, *, run: RunSetup, label: str) -> Recorder | None:
    if args.no_record or args.record is None:
        return None
    from sitl import recording  # the recorder; rerun itself loads after the first steps

    meta = {"version": __version__, "campaign run": label, "command line": " ".join(sys.argv)}
    # the run's own hull and the SITL's rate, live view and decimation flags, as remus-sitl
    config = recording.config_from_args(args, model=VehicleModel(run.plant),
                                        dt=SimConfig(home=run.home).dt)  # fmt: skip
    rec: Recorder = recording.Recorder.open(Path(args.record), metadata=meta, config=config)
    return rec


def _serve(args: argparse.Namespace) -> int:
    from sitl.loop import run as run_loop
    from sitl.stopping import stop_flag

    for option in ("vehicle", "gains", "script"):
        if getattr(args, option):
            raise ValueError(f"--{option}: the campaign sets the vehicle of run {args.run}")
    campaign = load_campaign(args.campaign)
    run = run_setup(campaign, draw_run(campaign, args.run))
    endpoints = [UdpEndpoint(spec) for spec in args.out or ()]
    if not endpoints:
        raise ValueError("--out URL is required (where the ground station listens)")
    stop = stop_flag(lifeline=args.lifeline)
    recorder = _recorder(args, run=run, label=f"{campaign.path} run {args.run}")
    vehicle = build_vehicle(run, endpoints, paused=args.paused, speedup=args.speedup,
                            recorder=recorder, signing_key=args.signing_key)  # fmt: skip
    log.info("campaign %s run %d: seed %d", campaign.name, args.run, run.seed)
    try:
        run_loop(vehicle, stop=stop)
    finally:
        vehicle.close()
        if args.nav_out is not None:
            args.nav_out.write_text(json.dumps(asdict(vehicle.probe.result())))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    """Run one campaign run's vehicle until SIGINT; 0 on a clean stop, 1 on a bad start."""
    parser = build_parser()
    args = parser.parse_args(argv)
    recording_options.check_arguments(parser, args)  # --view, --connect, --record-hz
    logging.basicConfig(level=args.log_level, stream=sys.stderr,
                        format="%(asctime)s %(name)s %(levelname)s: %(message)s")  # fmt: skip
    from sitl.errors import is_startup_error

    try:
        return _serve(args)
    except Exception as exc:  # bad files, runs, ports: one line, never a traceback
        if not (is_startup_error(exc) or isinstance(exc, GroundError | ValueError | OSError
                                                    | IndexError)):  # fmt: skip
            raise
        print(f"ground.campaign.host: error: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
