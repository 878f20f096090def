"""Per-step cost of the ocean (current, contact, sensors, navigation) against the simulation step.

    python benchmarks/ocean_step.py

Side by side in one run, interleaved, best of 9 (the machines are noisy), in a closed loop from
10 m depth
at 1500 rpm, DEPTH + HEADING modes:

* the default step: plant RK4 + NDI autopilot, still bottomless water, perfect sensors (the
  ocean is the identity and is skipped);
* the realistic step: the same plus ``OceanRun.step`` in the shipped ``coastal_survey``
  environment (tidal current with shear and variation, 25 m seafloor, REMUS 100 sensors at
  their rates, the Kalman dead-reckoning filter), the autopilot measuring the estimate;
* the ocean step alone, and a proxy of the compiled step being built (about 3 plant steps);
* the core (``sitl.core.Simulation.step``: mode logic, compiled autopilot + plant, the ocean,
  the 10 Hz tasks and the navigation hook, no recorder) armed in GUIDED at 1500 rpm, 10 m, in
  the default environment and in ``coastal_survey``: what a MAVLink vehicle pays per step.

Target (issue 15): the realistic environment costs at most 30 % more per step than the
default one. The ratio is printed against today's step and against the compiled-step proxy.
"""

from __future__ import annotations

import math
import time
from typing import Any

import _harness  # noqa: F401 (puts this checkout first on sys.path)

import autopilot as ap
from sitl.core import Simulation, simulation
from sitl.ocean import Ocean, OceanRun, load_environment
from sitl.plant import VehicleModel, load_params

TARGET_RATIO = 1.30
DT_S = 0.01
STEPS = 3000


def _best_us(fns: list[Any], n: int = STEPS, repeats: int = 9) -> list[float]:
    """Best per-step time (us) of each function, interleaved so that both see the same load."""
    best = [math.inf] * len(fns)
    for _ in range(repeats):
        for i, fn in enumerate(fns):
            t0 = time.perf_counter()
            fn(n)
            best[i] = min(best[i], (time.perf_counter() - t0) / n * 1e6)
    return best


def _cruising(environment: str | None) -> Simulation:
    sim = simulation(environment=environment, seed=1)
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(1500.0)
    sim.set_depth(10.0)
    sim.step(1000)  # compiled kernels loaded, under way
    return sim


def _core_ratio() -> tuple[float, float]:
    still, sea = _cruising(None), _cruising("coastal_survey")
    return tuple(_best_us([still.step, sea.step], n=1000, repeats=21))  # type: ignore[return-value]


def main() -> None:
    ocean = Ocean(environment=load_environment("coastal_survey"), vehicle=load_params(), dt=DT_S)
    model = VehicleModel(ocean.vehicle_in_water)
    gains = ap.load_gains().replace(fin_max=model.params.fin_max)
    s0 = model.initial_state(depth_m=10.0, heading_rad=0.4, u_m_s=model.speed_for_rpm(1500.0))
    sp = ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                     speed_mode=ap.SpeedMode.RPM, depth=10.0, heading=0.4, rpm=1500.0)  # fmt: skip

    def default(n: int) -> None:
        s, st = s0, ap.initial_state(s0)
        for _ in range(n):
            cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=model, dt=DT_S)
            s = model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)

    def realistic(n: int) -> None:
        s, run = s0, OceanRun(ocean, s0, seed=1)
        st = ap.initial_state(run.measurement)
        for _ in range(n):
            cmd, st = ap.step(st, measurement=run.measurement, setpoint=sp, gains=gains,
                              model=model, dt=DT_S)  # fmt: skip
            s = run.step(model.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S, run.current_ned))

    run = OceanRun(ocean, s0, seed=2)

    def ocean_only(n: int) -> None:
        s = s0.copy()
        for _ in range(n):
            run.step(s)  # the kernel advances k: every sensor samples on its grid

    def plant_only(n: int) -> None:
        s = s0
        for _ in range(n):
            s = model.step(s, (0.0, 0.0, 1500.0), DT_S)

    realistic(10)  # compile / load the caches
    t_default, t_real = _best_us([default, realistic])
    t_ocean, t_plant = _best_us([ocean_only, plant_only], 20000)
    compiled = 3.0 * t_plant
    print(f"{'per simulation step':48s} {'us':>8s}")
    print(f"{'default: plant + autopilot (ocean skipped)':48s} {t_default:8.2f}")
    print(f"{'coastal_survey: plant + autopilot + ocean':48s} {t_real:8.2f}")
    print(f"{'ocean step alone (OceanRun.step)':48s} {t_ocean:8.2f}")
    print(f"{'plant step alone (VehicleModel.step)':48s} {t_plant:8.2f}")
    print(f"{'compiled-step proxy (3 plant steps)':48s} {compiled:8.2f}")
    rows = [
        ("realistic / default, today's step", t_real / t_default),
        ("(ocean + today's step) / today's step", (t_ocean + t_default) / t_default),
        ("(ocean + compiled proxy) / compiled proxy", (t_ocean + compiled) / compiled),
    ]
    c_default, c_real = _core_ratio()
    print(f"{'core Simulation.step, default environment':48s} {c_default:8.2f}")
    print(f"{'core Simulation.step, coastal_survey':48s} {c_real:8.2f}")
    rows.insert(0, ("core: coastal_survey / default", c_real / c_default))
    for name, ratio in rows:
        verdict = "meets" if ratio <= TARGET_RATIO else "MISSES"
        print(f"{name:48s} {ratio:8.3f}  target <= {TARGET_RATIO:.2f}: {verdict}")


if __name__ == "__main__":
    main()
