"""The ground client's reading of telemetry: pymavlink's parser against ``ground.parse``.

    python benchmarks/ground_parse.py [--sim-s 60] [--rounds 5]

Collects every datagram an in-process vehicle (the campaign host's, ``sensors.toml`` run 0,
armed GUIDED at 1500 rpm and 5 m, every default stream) sends over ``--sim-s`` simulated
seconds, then reads them all with a fresh parser, rows interleaved round by round, best of
``--rounds`` (CPU time): pymavlink's ``parse_buffer`` and ``ground.parse.parse_datagram``
(the same message objects; ``tests/ground/test_parse.py``). Prints microseconds per message
and what a ground client of a ``--speedup max`` vehicle could keep up with.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure
from pymavlink.dialects.v20 import ardupilotmega as mavlink

from ground.campaign import inprocess
from ground.campaign.host import build_vehicle
from ground.campaign.plan import draw_run, run_setup
from ground.campaign.spec import load_campaign
from ground.parse import parse_datagram

CAMPAIGN = Path(__file__).resolve().parents[1] / "tests" / "ground" / "campaign" / "data"


def _datagrams(sim_s: float) -> list[bytes]:
    c = load_campaign(CAMPAIGN / "sensors.toml")
    endpoint = inprocess.MemoryEndpoint()
    vehicle = build_vehicle(run_setup(c, draw_run(c, 0)), [endpoint], paused=False)
    try:
        sim = vehicle.sim
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_rpm(1500)
        sim.set_depth(5.0)
        for _ in range(round(sim_s / sim.dt)):
            vehicle.step(1)
    finally:
        vehicle.close()
    out = []
    while not endpoint.outbox.empty():
        out.append(endpoint.outbox.get())
    return out


def _read(datagrams: list[bytes], fast: bool) -> tuple[float, int]:
    mav = mavlink.MAVLink(None)
    mav.robust_parsing = True
    t0 = time.process_time()
    n = 0
    for d in datagrams:
        n += len(parse_datagram(mav, d) if fast else mav.parse_buffer(d) or [])
    return time.process_time() - t0, n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=60.0)
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    datagrams = _datagrams(a.sim_s)
    best = {False: float("inf"), True: float("inf")}
    n = 0
    for _ in range(a.rounds):
        for fast in (False, True):
            took, n = _read(datagrams, fast)
            best[fast] = min(best[fast], took)
    per_sim_s = n / a.sim_s
    print(f"{len(datagrams)} datagrams, {n} messages ({per_sim_s:.1f} per simulated s), "
          f"best of {a.rounds} (CPU time)")  # fmt: skip
    print(f"{'reader':<36} {'us/msg':>7} {'keeps up to':>12}")
    for fast, name in ((False, "pymavlink parse_buffer"), (True, "ground.parse.parse_datagram")):
        us = best[fast] / n * 1e6
        print(f"{name:<36} {us:7.2f} {1e6 / (us * per_sim_s):11.0f}x")
    print(f"ratio: {best[False] / best[True]:.2f}x faster")
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
