"""The vehicle and the client in one process: what the client sees is what UDP delivers."""

from __future__ import annotations

import io
import math
from pathlib import Path

import pytest

from ground import runner, scenario
from ground.campaign import inprocess
from ground.campaign.host import build_vehicle
from ground.campaign.plan import draw_run, run_setup
from ground.campaign.spec import load_campaign
from ground.spawn import spawn_sitl
from ground.vehicle import Vehicle

DATA = Path(__file__).with_name("data")
ACK_S = 5.0


def _nominal_client() -> tuple[Vehicle, inprocess.InProcessConnection]:
    c = load_campaign(DATA / "sensors.toml")
    setup = run_setup(c, draw_run(c, 0))
    vehicle = build_vehicle(setup, [inprocess.MemoryEndpoint()])
    client = inprocess.connect(vehicle, ack_timeout_s=ACK_S, connect_timeout_s=ACK_S)
    conn = client.link.conn
    assert isinstance(conn, inprocess.InProcessConnection)
    return client, conn


def test_the_client_steps_the_in_process_vehicle_exactly() -> None:
    client, conn = _nominal_client()
    try:
        assert client.identity.steppable, "it is remus-sitl's vehicle: lock-step works"
        client.pause()
        t0 = client.time_boot_s
        assert client.step(150) == pytest.approx(t0 + 1.5)
        assert conn.vehicle.k == round((t0 + 1.5) / 0.01), "the vehicle stands where asked"
        client.arm()
        client.set_mode("GUIDED")
        assert client.telemetry.armed
        assert client.telemetry.mode == "GUIDED"
        assert conn.vehicle.k == round((t0 + 1.5) / 0.01), "commands take no simulated time"
        assert conn.vehicle.links.filenos() == [], "want no socket for a run loop to wait on"
    finally:
        client.close()
        conn.vehicle.close()


@pytest.mark.integration
def test_a_scenario_in_process_reads_like_remus_sitl_over_udp() -> None:
    """The default vehicle in still water: the in-process host and real remus-sitl agree."""
    plan = scenario.load(DATA / "short.toml")
    c = load_campaign(DATA / "small.toml")
    base = run_setup(c, draw_run(c, 0))
    nominal = type(base)(plant=c.base.vehicle, inversion=c.base.vehicle, battery=base.battery,
                         gains=c.base.gains, environment=c.base.environment, home=c.base.home,
                         initial_depth_m=None, seed=0)  # fmt: skip
    vehicle = build_vehicle(nominal, [inprocess.MemoryEndpoint()])
    client = inprocess.connect(vehicle, ack_timeout_s=ACK_S, connect_timeout_s=ACK_S)
    try:
        client.pause()
        here = runner.Runner(client, plan, out=io.StringIO()).run()
    finally:
        client.close()
        vehicle.close()
    sitl = spawn_sitl(lockstep=True)
    try:
        there = runner.Runner(sitl.vehicle, plan, out=io.StringIO()).run()
    finally:
        sitl.stop()
    assert runner.summary_table(here) == runner.summary_table(there)
    for a, b in zip(here.results, there.results, strict=True):
        same = a.value == b.value or (math.isnan(a.value) and math.isnan(b.value))  # type: ignore[arg-type]
        assert same, f"{a.what}: want {b.value} got {a.value}"
        assert a.t_s == b.t_s, f"{a.what}: want t={b.t_s} got t={a.t_s}"
