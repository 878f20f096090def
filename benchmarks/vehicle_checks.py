"""What the 10 Hz vehicle checks cost the core step: battery, pilot input, motor test (issue 18).

    python benchmarks/vehicle_checks.py

Every 0.1 s of simulated time the core draws the battery and runs its failsafe, expires RC
overrides and runs the pilot-input failsafe, times the motor test, the velocity setpoint's
timeout, the fence and the leak detector. Where none of them can act (no pilot heard, no
fence on, nothing low: the usual flight) the battery's tick runs inside the block of steady
steps and the others are known to do nothing (``Reactions.ticks_are_quiet``). Side by side
in one process, alternating, in GUIDED at 1500 rpm holding 5 m (armed: the battery failsafe
judges the pack), no pilot: ``Simulation.step`` with the checks as it runs them; with no
battery modelled and the checks' Python replaced by no-ops (the step without them); and with
every instant's checks run in Python (``ticks_are_quiet`` False: what a flight with a pilot
or a fence on pays). Best of 7 blocks of 1000 steps each. Target: the checks add at most 5 %
to the step.
"""

from __future__ import annotations

import math
import time

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

from sitl.core import Simulation, simulation

TARGET_OVERHEAD = 0.05
STEPS = 1000
ROUNDS = 7


def _vehicle() -> Simulation:
    sim = simulation()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500)
    sim.set_depth(5.0)
    sim.step(300)
    return sim


def _block_us(sim: Simulation) -> float:
    t0 = time.perf_counter()
    sim.step(STEPS)
    return (time.perf_counter() - t0) / STEPS * 1e6


def main() -> int:
    """Print the step with and without the checks, and their ratio."""
    with_checks, without, python = _vehicle(), _vehicle(), _vehicle()
    without.energy.params = None  # no pack: nothing to draw
    for name in ("_battery_tick", "_pilot_tick", "_motor_test_tick", "_velocity_tick",
                 "_fence_tick", "_leak_tick"):  # fmt: skip
        setattr(without, name, lambda: None)
    python.ticks_are_quiet = lambda q: False  # type: ignore[method-assign]
    best = {"on": math.inf, "off": math.inf, "python": math.inf}
    for _ in range(ROUNDS):
        best["on"] = min(best["on"], _block_us(with_checks))
        best["off"] = min(best["off"], _block_us(without))
        best["python"] = min(best["python"], _block_us(python))
    overhead = best["on"] / best["off"] - 1.0
    print(f"core step with the 10 Hz checks {best['on']:7.2f} us, without {best['off']:7.2f} us")
    print(f"overhead {overhead:+.1%} (target <= {TARGET_OVERHEAD:.0%})")
    print(f"every instant's checks in Python: {best['python']:7.2f} us "
          f"({best['python'] / best['off'] - 1.0:+.1%})")  # fmt: skip
    print(f"machine: {machine_figure()}")
    return 0 if overhead <= TARGET_OVERHEAD else 1


if __name__ == "__main__":
    raise SystemExit(main())
