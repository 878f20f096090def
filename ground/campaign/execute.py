"""One run of a campaign, start to row: build its vehicle, fly the scenario, measure.

:func:`execute` is what every worker runs (local pool or Dask): a pure function of the
campaign and the run index, apart from ``wall_s`` and ``worker``. It never raises for the
run's sake: a run that fails to build or fly becomes a row with ``error`` and
``traceback``. Headless (default) the vehicle is in this process behind an in-process link;
with ``sitl=True`` it is a SITL process (``ground.campaign.host``) over loopback UDP in
lock-step. Either way the scenario is flown by the same ground client and runner as
``remus-ground run --spawn``, so both give the same row.
"""

from __future__ import annotations

import dataclasses
import io
import json
import math
import os
import socket
import tempfile
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ground import runner
from ground.campaign import inprocess
from ground.campaign.bundle import Bundle, campaign_of, materialise
from ground.campaign.columns import row_of
from ground.campaign.host import NavError, build_vehicle
from ground.campaign.metrics import SampleLog, Samples, step_metrics_of
from ground.campaign.plan import RunDraw, draw_run, run_setup
from ground.campaign.spec import Campaign
from ground.vehicle import Vehicle

#: The client's answer timeout (wall s): generous, two runs share each core under --sitl.
ACK_TIMEOUT_S = 10.0
#: Wall seconds to wait for a vehicle's first HEARTBEAT (in process: it is sent at once).
CONNECT_TIMEOUT_S = 60.0
#: The module a ``--sitl`` run starts (``python -m``).
HOST_MODULE = "ground.campaign.host"


@dataclass(frozen=True, slots=True, kw_only=True)
class Flight:
    """What one flown scenario gives: the report, the samples, its start, the nav error."""

    report: runner.Report
    samples: Samples
    t0_s: float
    nav: NavError | None = None


def _fly(client: Vehicle, campaign: Campaign) -> Flight:
    """Pause the vehicle and fly the scenario (the navigation error is the vehicle's)."""
    client.pause()
    log = SampleLog(client.link, target_system=client.target_system,
                    target_component=client.target_component)  # fmt: skip
    try:
        flight = runner.Runner(client, campaign.scenario, out=io.StringIO())
        report = flight.run()
    finally:
        samples = log.close()
    return Flight(report=report, samples=samples, t0_s=flight.t0)


def fly_headless(campaign: Campaign, run: RunDraw) -> Flight:
    """Fly run ``run`` in this process (no sockets)."""
    vehicle = build_vehicle(run_setup(campaign, run), [inprocess.MemoryEndpoint()])
    try:
        client = inprocess.connect(vehicle, ack_timeout_s=ACK_TIMEOUT_S,
                                   connect_timeout_s=CONNECT_TIMEOUT_S)  # fmt: skip
        try:
            flight = _fly(client, campaign)
        finally:
            client.close()
    finally:
        vehicle.close()
    return dataclasses.replace(flight, nav=vehicle.probe.result())


def fly_sitl(campaign_path: Path, campaign: Campaign, run: RunDraw) -> Flight:
    """Fly run ``run`` against a SITL process over loopback UDP, in lock-step."""
    from ground.spawn import spawn_sitl

    with tempfile.TemporaryDirectory(prefix="remus-run-") as tmp:
        nav_path = Path(tmp) / "nav.json"
        extra = ["--campaign", str(campaign_path), "--run", str(run.index), "--nav-out",
                 str(nav_path)]  # fmt: skip
        sim = spawn_sitl(lockstep=True, module=HOST_MODULE, extra_args=extra,
                         ack_timeout_s=ACK_TIMEOUT_S)  # fmt: skip
        try:
            flight = _fly(sim.vehicle, campaign)
        finally:
            code = sim.stop()
        if code != 0 or not nav_path.exists():
            raise RuntimeError(f"the SITL of run {run.index} exited with code {code}: "
                               f"{sim.log_tail().splitlines()[-1:]}")  # fmt: skip
        nav = NavError(**json.loads(nav_path.read_text()))
    return dataclasses.replace(flight, nav=nav)


def execute(bundle: Bundle, index: int, *, sitl: bool = False) -> dict[str, Any]:
    """Run ``index`` of the bundled campaign: its row (never raises for the run's sake)."""
    start = time.perf_counter()
    campaign = campaign_of(bundle)
    run = draw_run(campaign, index)
    flight: Flight | None = None
    error = trace = ""
    try:
        if sitl:
            flight = fly_sitl(materialise(bundle), campaign, run)
        else:
            flight = fly_headless(campaign, run)
    except Exception as exc:  # the run's failure is its row, not the campaign's crash
        error, trace = f"{type(exc).__name__}: {exc}", traceback.format_exc()
    metrics = None
    if flight is not None:
        metrics = step_metrics_of(campaign.scenario, flight.samples, t0_s=flight.t0_s)
    return row_of(
        campaign, run, report=flight.report if flight else None, metrics=metrics,
        nav=flight.nav if flight else None, error=error, trace=trace,
        wall_s=time.perf_counter() - start, worker=f"{socket.gethostname()}:{os.getpid()}",
    )  # fmt: skip


def failed_row(bundle: Bundle, index: int, error: str) -> dict[str, Any]:
    """The row of a run that could not be executed at all (e.g. its workers kept dying)."""
    campaign = campaign_of(bundle)
    return row_of(campaign, draw_run(campaign, index), report=None, metrics=None, nav=None,
                  error=error, trace="", wall_s=math.nan, worker="")  # fmt: skip
