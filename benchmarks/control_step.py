"""Microseconds per control step: plant RK4 + NDI autopilot, no I/O (issue 10: <= 35 us).

    python benchmarks/control_step.py

Closed loop in process from 5 m depth at 1500 rpm, DEPTH + HEADING modes with the propeller
in RPM mode and in SPEED mode (the speed loop needs a fourth, thrust, probe of the model).
Side by side in one run: the autopilot's fast path (``VehicleModel.affine_probe``, one
compiled call for f and the input columns) and its generic path (the same model behind a
wrapper that only has ``derivatives``: one Python -> compiled call per probe). Best of 7.
"""

from __future__ import annotations

import math
import time
from typing import Any

import _harness  # noqa: F401 (puts this checkout first on sys.path)

import autopilot as ap
from sitl.plant import VehicleModel, load_vehicle

TARGET_US = 35.0
DT_S = 0.01
STEPS = 4000


class GenericOnly:
    """The same model with only the protocol's required method (the generic path)."""

    def __init__(self, model: VehicleModel) -> None:
        self.derivatives = model.derivatives


def _best_us(fn: Any, n: int = STEPS, repeats: int = 7) -> float:
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn(n)
        best = min(best, (time.perf_counter() - t0) / n * 1e6)
    return best


def main() -> None:
    plant = load_vehicle()
    gains = ap.load_gains().replace(fin_max=plant.params.fin_max)
    s0 = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(1500.0))

    def setpoint(mode: ap.SpeedMode) -> ap.Setpoint:
        return ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                           speed_mode=mode, depth=8.0, heading=math.radians(40.0), rpm=1500.0,
                           speed=1.8)  # fmt: skip

    def closed_loop(model: Any, sp: ap.Setpoint, *, with_plant: bool = True) -> Any:
        def run(n: int) -> None:
            s, st = s0, ap.initial_state(s0)
            for _ in range(n):
                cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=model,
                                  dt=DT_S)  # fmt: skip
                if with_plant:
                    s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)

        return run

    def plant_only(n: int) -> None:
        s = s0
        for _ in range(n):
            s = plant.step(s, (0.0, 0.0, 1500.0), DT_S)

    closed_loop(plant, setpoint(ap.SpeedMode.SPEED))(10)  # load the compiled cache
    rows = [("plant RK4 step alone", _best_us(plant_only), "")]
    generic = GenericOnly(plant)
    for mode in (ap.SpeedMode.RPM, ap.SpeedMode.SPEED):
        sp = setpoint(mode)
        fast = _best_us(closed_loop(plant, sp, with_plant=False))
        slow = _best_us(closed_loop(generic, sp, with_plant=False))
        rows.append((f"autopilot.step, {mode.name}, fast path", fast, f"{slow / fast:.2f}x faster"))
        rows.append((f"autopilot.step, {mode.name}, generic path", slow, ""))
        both = _best_us(closed_loop(plant, sp))
        both_slow = _best_us(closed_loop(generic, sp))
        verdict = "meets" if both <= TARGET_US else "MISSES"
        rows.append((f"plant + autopilot, {mode.name}, fast path", both,
                     f"target <= {TARGET_US:.0f} us: {verdict}"))  # fmt: skip
        rows.append((f"plant + autopilot, {mode.name}, generic path", both_slow, ""))
    print(f"control step, best of 7 x {STEPS} steps (closed loop, DEPTH + HEADING)")
    print(f"{'':44s} {'us/step':>8s} {'x real time':>12s}")
    for name, us, note in rows:
        print(f"{name:44s} {us:8.2f} {1e4 / us:12.0f}  {note}")


if __name__ == "__main__":
    main()
