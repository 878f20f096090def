"""Per vehicle-step cost of K vehicles in one compiled call, against one plant step.

    python benchmarks/batch_step.py [--rounds 5]

``sitl.core.batch.VehicleBatch`` steps K vehicles (DEPTH + HEADING at 1500 rpm, each with its own
dispersed plant: hydrodynamics and mass x U(0.8, 1.2), nominal inversion model, a horizontal
current; the plant-alone rows step in a current of the same size, and one batch and one kernel
row in still water)
for K = 1, 16, 256, 1024, autopilot + RK4 plant every step. Side by side in one run: the
single plant step (``VehicleModel.step``) and its bare compiled kernel, and K separate
single-vehicle steps (one Python call of the compiled ``vehicle_step`` per vehicle, and the
Python API ``autopilot.step`` + ``VehicleModel.step`` per vehicle). Target: per vehicle-step
at K = 1024 no more than the plant kernel alone costs "today": ``--baseline DIR`` (a checkout
or ``git archive`` of the commit the work started from, e.g. 4da9fff) adds that commit's
``rk4_kernel`` as a row, measured in the same run; the current kernel is the stricter bar.
Rows interleaved, best of ``--rounds``.
"""

from __future__ import annotations

import argparse
import importlib.util
import sys
import time
from pathlib import Path

import _harness  # noqa: F401 (puts this checkout first on sys.path)
import numba
import numpy as np
from _timing import Rows, interleaved, machine_figure

import autopilot as ap
from autopilot.layout import pack_setpoint, pack_state
from sitl.core import compiled as cm
from sitl.core.batch import VehicleBatch
from sitl.plant import VehicleModel, kernel, load_vehicle

DT_S = 0.01
KS = (1, 16, 256, 1024)
VEHICLE_STEPS = 8192  # per row and round
SEP_K = 16  # vehicles in the "K separate single steps" rows


#: The plant-alone rows' current (NED m/s): the fleet's currents are of this size.
CURRENT_NED = np.array([0.2, -0.1, 0.0])


def _fleet(
    nominal: VehicleModel, k: int, *, still: bool = False, threads: bool = False
) -> VehicleBatch:
    rng = np.random.default_rng(np.random.SeedSequence(17).spawn(1)[0])
    plants = [VehicleModel(nominal.params.scaled(hydro=h, mass=m))
              for h, m in rng.uniform(0.8, 1.2, (k, 2))]  # fmt: skip
    batch = VehicleBatch(plants, gains=ap.load_gains(), dt=DT_S, inversions=[nominal] * k,
                         threads=threads)  # fmt: skip
    batch.reset(slice(None), nominal.initial_state(depth_m=5.0, u_m_s=1.2))
    batch.set_setpoint(slice(None), _setpoint())
    if not still:
        batch.current[:, :2] = rng.normal(0.0, 0.2, (k, 2))  # horizontal currents
    return batch


def _setpoint() -> ap.Setpoint:
    return ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING, depth=8.0,
                       heading=0.7, rpm=1500.0)  # fmt: skip


def rows(nominal: VehicleModel) -> Rows:
    s0 = nominal.initial_state(depth_m=5.0, u_m_s=1.2)
    out, c, still = np.empty_like(s0), nominal.coeffs, np.zeros(3)
    out_rows: Rows = {}

    def plant_only(n: int) -> None:
        s = s0
        for _ in range(n):
            s = nominal.step(s, (0.0, 0.0, 1500.0), DT_S, current_ned=CURRENT_NED)

    def kernel_only(vc):  # type: ignore[no-untyped-def]
        def run(n: int) -> None:
            for _ in range(n):
                kernel.rk4_kernel(s0, 0.0, 0.0, 1500.0, c, vc, DT_S, out)

        return run

    out_rows["plant step alone (VehicleModel.step)"] = (plant_only, VEHICLE_STEPS)
    out_rows["plant kernel alone (rk4_kernel)"] = (kernel_only(CURRENT_NED), VEHICLE_STEPS)
    out_rows["plant kernel alone, still water"] = (kernel_only(still), VEHICLE_STEPS)
    out_rows[f"{SEP_K} separate compiled vehicle_step calls"] = (_separate(nominal), VEHICLE_STEPS)
    out_rows[f"{SEP_K} separate autopilot.step + plant.step"] = (_separate_api(nominal),
                                                                 VEHICLE_STEPS // 8)  # fmt: skip
    for k in KS:
        batch = _fleet(nominal, k)
        out_rows[f"VehicleBatch K={k}"] = (_batch_run(batch), VEHICLE_STEPS)
    calm = _fleet(nominal, KS[-1], still=True)
    out_rows[f"VehicleBatch K={KS[-1]}, still water"] = (_batch_run(calm), VEHICLE_STEPS)
    return out_rows


def thread_rows(nominal: VehicleModel) -> Rows:
    """Wall-time rows: the kernel alone, and K = 1024 on one thread and on every core."""
    s0 = nominal.initial_state(depth_m=5.0, u_m_s=1.2)
    out, c = np.empty_like(s0), nominal.coeffs

    def kernel_only(n: int) -> None:
        for _ in range(n):
            kernel.rk4_kernel(s0, 0.0, 0.0, 1500.0, c, CURRENT_NED, DT_S, out)

    def threaded(count: int):  # type: ignore[no-untyped-def]
        run = _batch_run(_fleet(nominal, KS[-1], threads=True))

        def on(n: int) -> None:
            numba.set_num_threads(count)
            run(n)

        return on

    every = numba.config.NUMBA_NUM_THREADS
    return {
        "plant kernel alone (rk4_kernel)": (kernel_only, VEHICLE_STEPS),
        f"VehicleBatch K={KS[-1]}": (_batch_run(_fleet(nominal, KS[-1])), VEHICLE_STEPS),
        f"VehicleBatch K={KS[-1]}, threads=True, 1 thread": (threaded(1), VEHICLE_STEPS),
        f"VehicleBatch K={KS[-1]}, threads=True, {every} threads": (threaded(every),
                                                                    VEHICLE_STEPS * 2),
    }  # fmt: skip


def _batch_run(batch: VehicleBatch):  # type: ignore[no-untyped-def]
    k = len(batch)
    start = (batch.state.copy(), batch.ap_state.copy())

    def run(n: int) -> None:  # n vehicle-steps from the same start every round
        batch.state[:], batch.ap_state[:] = start
        batch.steps[:] = 0
        batch.step(max(1, n // k))
        if batch.fault.any():
            raise SystemExit(f"K={k}: faults {batch.fault_messages()}")

    return run


def _separate(nominal: VehicleModel):  # type: ignore[no-untyped-def]
    b = _fleet(nominal, SEP_K)
    work, g, sp = cm.new_work(), b._coeffs[0], b.setpoint
    models = [(b._coeffs[1][i], b._coeffs[2][i]) for i in range(SEP_K)]

    def run(n: int) -> None:  # n vehicle-steps
        for _ in range(max(1, n // SEP_K)):
            for i, (ci, cp) in enumerate(models):
                cm.vehicle_step(b.state[i], sp[i], g[i], b.ap_state[i], ci, cp, b.current[i],
                                DT_S, DT_S, work)  # fmt: skip

    return run


def _separate_api(nominal: VehicleModel):  # type: ignore[no-untyped-def]
    rng = np.random.default_rng(3)
    plants = [VehicleModel(nominal.params.scaled(hydro=h)) for h in rng.uniform(0.8, 1.2, SEP_K)]
    gains = ap.load_gains().replace(fin_max=nominal.params.fin_max)
    s0 = nominal.initial_state(depth_m=5.0, u_m_s=1.2)
    states = [(s0, ap.initial_state(s0)) for _ in plants]
    sp = _setpoint()

    def run(n: int) -> None:
        for _ in range(max(1, n // SEP_K)):
            for i, p in enumerate(plants):
                s, st = states[i]
                cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=nominal,
                                  dt=DT_S)  # fmt: skip
                states[i] = (p.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S), st)

    _ = pack_state, pack_setpoint  # the packed layouts the batch uses (autopilot.layout)
    return run


def baseline_row(directory: str, nominal: VehicleModel) -> Rows:
    """The plant kernel of another checkout (its sitl/plant/kernel.py), same inputs."""
    path = Path(directory) / "sitl" / "plant" / "kernel.py"
    if not path.is_file():
        raise SystemExit(f"--baseline {directory}: no sitl/plant/kernel.py there")
    spec = importlib.util.spec_from_file_location("baseline_kernel", path)
    assert spec is not None
    assert spec.loader is not None
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # numba's cache pickles the module by name
    spec.loader.exec_module(mod)
    s0 = nominal.initial_state(depth_m=5.0, u_m_s=1.2)
    out, c = np.empty_like(s0), nominal.coeffs

    def run(n: int) -> None:  # that commit's kernel with the same current
        for _ in range(n):
            mod.rk4_kernel(s0, 0.0, 0.0, 1500.0, c, CURRENT_NED, DT_S, out)

    return {"plant kernel at --baseline": (run, VEHICLE_STEPS)}


def main() -> int:
    arg = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arg.add_argument("--rounds", type=int, default=5, help="interleaved rounds (best kept)")
    arg.add_argument("--baseline", help="checkout whose plant kernel is the 'today' row")
    a = arg.parse_args()
    nominal = load_vehicle()
    table = rows(nominal)
    if a.baseline:
        table.update(baseline_row(a.baseline, nominal))
    for fn, _ in table.values():
        fn(64)  # load the compiled cache (or compile) before timing
    best = interleaved(table, a.rounds)
    kern = best["plant kernel alone (rk4_kernel)"]
    plant = best["plant step alone (VehicleModel.step)"]
    print(f"per vehicle-step, best of {a.rounds} interleaved rounds (autopilot + plant, DEPTH + "
          "HEADING, dispersed plants)")  # fmt: skip
    print(f"{'':44s} {'us/veh-step':>11s} {'x kernel':>9s} {'x step':>7s}")
    for name, us in best.items():
        print(f"{name:44s} {us:11.3f} {us / kern:9.2f} {us / plant:7.2f}")
    big = best[f"VehicleBatch K={KS[-1]}"]
    verdict = "meets" if big <= kern else "MISSES"
    print(f"target K={KS[-1]} per vehicle-step <= plant kernel alone: {big:.3f} vs "
          f"{kern:.3f} us, {verdict}")  # fmt: skip
    calm, kern_calm = (
        best[f"VehicleBatch K={KS[-1]}, still water"],
        best["plant kernel alone, still water"],
    )
    verdict = "meets" if calm <= kern_calm else "MISSES"
    print(f"target K={KS[-1]} still water <= plant kernel alone in still water: {calm:.3f} vs "
          f"{kern_calm:.3f} us, {verdict}")  # fmt: skip
    if "plant kernel at --baseline" in best:
        old = best["plant kernel at --baseline"]
        verdict = "meets" if big <= old else "MISSES"
        print(f"target K={KS[-1]} per vehicle-step <= plant kernel at the baseline: {big:.3f} "
              f"vs {old:.3f} us, {verdict}")  # fmt: skip
    report_threads(nominal, a.rounds)
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


def report_threads(nominal: VehicleModel, rounds: int) -> None:
    """The threaded batch against the kernel, in wall time (a shared machine: a ratio)."""
    table = thread_rows(nominal)
    for fn, _ in table.values():
        fn(64)  # compile or load the threaded kernel before timing
    best = interleaved(table, rounds, clock=time.perf_counter)
    kern = best["plant kernel alone (rk4_kernel)"]
    print(f"wall time, best of {rounds} interleaved rounds (threads: numba, "
          f"{numba.config.NUMBA_NUM_THREADS} cores; other users' load counts here)")  # fmt: skip
    for name, us in best.items():
        print(f"{name:52s} {us:11.3f} {us / kern:9.2f}")
    fast = min(us for name, us in best.items() if "threads=True" in name)
    verdict = "meets" if fast <= kern else "MISSES"
    print(f"target K={KS[-1]} per vehicle-step <= plant kernel alone (threaded, wall): "
          f"{fast:.3f} vs {kern:.3f} us, {verdict}")  # fmt: skip


if __name__ == "__main__":
    sys.exit(main())
