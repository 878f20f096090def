"""The simulation core stepped from Python: microseconds a step, flying and disarmed.

    python benchmarks/core_step.py [--steps 20000] [--rounds 5]

``Simulation.step(n)`` as a user of ``sitl.core`` (a campaign, a Gymnasium env, a script)
steps it, in still water and in the ``coastal_survey`` ocean (current, seafloor, sensors,
navigation; seed 1), each vehicle in two states: flying (armed GUIDED, 1500 rpm, holding
5 m and heading 90 deg, the autopilot every step) and disarmed at the surface (MANUAL, the
plant alone). Kernels loaded first (``warm_up``); the four rows interleaved round by round,
best of N, CPU time of this process. Between the 10 Hz instants both run as steady steps,
several to a compiled call (``docs/performance.md``).
"""

from __future__ import annotations

import argparse
import math

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import Rows, interleaved, machine_figure

from sitl.core import Simulation, simulation


def _vehicle(water: str | None, *, flying: bool) -> Simulation:
    sim = simulation(environment=water, seed=1)
    sim.warm_up()
    sim.step(10)
    if flying:
        sim.arm()
        sim.set_mode("GUIDED")
        sim.set_rpm(1500)
        sim.set_depth(5.0)
        sim.set_heading(math.radians(90))
    sim.step(500)
    return sim


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20_000, help="steps per row and round")
    ap.add_argument("--rounds", type=int, default=5)
    a = ap.parse_args()
    rows: Rows = {}
    dt = 0.0
    for water in (None, "coastal_survey"):
        for flying in (True, False):
            sim = _vehicle(water, flying=flying)
            name = f"{'flying' if flying else 'disarmed'}, {water or 'still water'}"
            rows[name], dt = (sim.step, a.steps), sim.dt
    best = interleaved(rows, a.rounds)
    print(f"the simulation core, Simulation.step({a.steps}), best of {a.rounds} (CPU time)")
    print(f"{'row':36s} {'us/step':>8s} {'real time':>10s}")
    for name, us in best.items():
        print(f"{name:36s} {us:8.2f} {dt / (us * 1e-6):9.0f}x")
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
