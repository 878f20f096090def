"""Lock-step throughput: simulated seconds per wall second when the client drives time.

    python benchmarks/lockstep.py [--sim-s 100] [--rounds 3]

What ``remus-ground run --spawn``, the pytest fixture and every lock-step client get: a
``remus-sitl --paused`` stepped by SIM_STEP chunks (``ground.lockstep``, 1 s of simulated
time each by default), each chunk confirmed with TIMESYNC and its telemetry folded into the
client's samples before the next. Rows, best of ``--rounds``, wall time:

* idle: the vehicle disarmed at the surface, ``Vehicle.sleep_until`` over ``--sim-s``;
* flying: armed GUIDED at 1500 rpm and 5 m, the same sleep;
* flying with 5 s chunks (``Vehicle.pause(chunk_s=5)``): how much of a chunk is its round
  trips;
* the paper scenario (``scenarios/paper.toml``, 170 simulated s of steps and checks) through
  ``ground.runner``, as ``remus-ground run --spawn`` flies it (the spawn not counted).

Each row is the real-time factor and the wall milliseconds one default chunk costs. The
figures depend on the machine: compare them against another checkout in the same session.
"""

from __future__ import annotations

import argparse
import io
import time
from collections.abc import Callable
from pathlib import Path

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

from ground import runner, scenario
from ground.spawn import spawn_sitl
from ground.vehicle import Vehicle

ROOT = Path(__file__).resolve().parents[1]


def _sleep_row(v: Vehicle, sim_s: float) -> Callable[[], float]:
    def run() -> float:
        t0 = time.perf_counter()
        v.sleep_until(v.time_boot_s + sim_s)
        return time.perf_counter() - t0

    return run


def _best(run: Callable[[], float], rounds: int) -> float:
    return min(run() for _ in range(rounds))


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=100.0, help="simulated s per sleep row")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    rows: list[tuple[str, float, float]] = []  # (name, simulated s, best wall s)
    sim = spawn_sitl(lockstep=True)
    try:
        v = sim.vehicle
        v.sleep_until(v.time_boot_s + 5.0)
        rows.append(("idle, 1 s chunks", a.sim_s, _best(_sleep_row(v, a.sim_s), a.rounds)))
        v.arm()
        v.set_mode("GUIDED")
        v.set_rpm(1500)
        v.set_depth(5.0)
        rows.append(("flying, 1 s chunks", a.sim_s, _best(_sleep_row(v, a.sim_s), a.rounds)))
        v.pause(chunk_s=5.0)
        rows.append(("flying, 5 s chunks", a.sim_s, _best(_sleep_row(v, a.sim_s), a.rounds)))
    finally:
        sim.stop()
    plan = scenario.load(ROOT / "scenarios" / "paper.toml")
    best, span = float("inf"), 0.0
    for _ in range(a.rounds):
        sim = spawn_sitl(lockstep=True)
        try:
            t0, start = time.perf_counter(), sim.vehicle.time_boot_s
            report = runner.Runner(sim.vehicle, plan, out=io.StringIO()).run()
            best = min(best, time.perf_counter() - t0)
            span = sim.vehicle.time_boot_s - start
            if not report.passed:
                print("note: the paper scenario did not pass on this run")
        finally:
            sim.stop()
    rows.append(("paper scenario (ground.runner)", span, best))
    print(f"lock-step (SIM_STEP + TIMESYNC), best of {a.rounds}, wall time")
    print(f"{'row':<32} {'sim s':>7} {'wall s':>7} {'x real time':>12} {'ms per sim s':>13}")
    for name, sim_s, wall in rows:
        print(f"{name:<32} {sim_s:7.1f} {wall:7.3f} {sim_s / wall:12.0f} "
              f"{wall / sim_s * 1000:13.2f}")  # fmt: skip
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
