"""What the 10 Hz vehicle checks cost the core step: battery, pilot input, motor test (issue 18).

    python benchmarks/vehicle_checks.py

Every 0.1 s of simulated time the core draws the battery and runs its failsafe, expires RC
overrides and runs the pilot-input failsafe, and times the motor test. Side by side in one
process, alternating: ``Simulation.step`` with those checks, and with them replaced by no-ops,
in GUIDED at 1500 rpm holding 5 m (armed: the battery failsafe runs), no pilot. Best of 7
blocks of 1000 steps each. Target: the checks add at most 5 % to the step.
"""

from __future__ import annotations

import math
import time

import _harness  # noqa: F401 (puts this checkout first on sys.path)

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
    with_checks, without = _vehicle(), _vehicle()
    for name in ("_battery_tick", "_pilot_tick", "_motor_test_tick"):
        setattr(without, name, lambda: None)
    best_on = best_off = math.inf
    for _ in range(ROUNDS):
        best_on = min(best_on, _block_us(with_checks))
        best_off = min(best_off, _block_us(without))
    overhead = best_on / best_off - 1.0
    print(f"core step with the 10 Hz checks {best_on:7.1f} us, without {best_off:7.1f} us")
    print(f"overhead {overhead:+.1%} (target <= {TARGET_OVERHEAD:.0%})")
    return 0 if overhead <= TARGET_OVERHEAD else 1


if __name__ == "__main__":
    raise SystemExit(main())
