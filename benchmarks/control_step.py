"""Microseconds per control step: the plant alone, the autopilot, both compiled, and peers.

    python benchmarks/control_step.py [--rounds 7] [--issue17]   (PVS_PATH=... adds Fossen's peer)

``--issue17`` then prints every issue-17 figure with its ratio and target beside the peers:
the batch of K = 1024 (``batch_step.py``) and the SITL against its bare core loop
(``sitl_process.py``), measured in the same run.

Closed loop in process from 5 m depth at 1500 rpm, DEPTH + HEADING with the propeller in RPM
mode (and SPEED mode, whose speed loop needs a fourth, thrust, probe of the model). Rows:

* the plant's RK4 step alone (``VehicleModel.step``, and its bare compiled kernel);
* ``autopilot.step`` (the Python API on frozen dataclasses), fast path (the model's
  ``affine_probe``: one compiled call for the probe rows) and generic path (a model with only
  ``derivatives``: one call per probe); both call the same compiled control law;
* the compiled control step (``sitl.core.compiled.control_step``: the plant's affine kernel with
  the control law, packed vectors) and the compiled vehicle step (``vehicle_step``: that and
  the RK4 plant step in one call), against the target plant + autopilot <= 3x the plant step;
* peers: a straightforward numpy Prestero + NDI (``_peers.NumpyNDI``) and Fossen's Python
  Vehicle Simulator remus100 with its autopilot, per step at dt = 0.02 s.

Timing: every row runs ``STEPS`` steps per round, rows interleaved round by round (so a
load change on a shared machine hits them alike), best round kept. ``python -m timeit
"sum(range(1000))"`` is printed beside for comparing machines.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import _harness  # noqa: F401 (puts this checkout first on sys.path)
import numpy as np
from _peers import NumpyNDI, fossen_remus
from _timing import Rows, interleaved, machine_figure

import autopilot as ap
from autopilot.layout import N_AP, pack_setpoint, pack_state
from sitl.core import compiled as cm
from sitl.plant import VehicleModel, kernel, load_vehicle

TARGET_RATIO = 3.0  # plant + autopilot compiled <= 3x the plant step alone
DT_S = 0.01
PEER_DT_S = 0.02
STEPS = 2000


class GenericOnly:
    """The same model with only the protocol's required method (the generic path)."""

    def __init__(self, model: VehicleModel) -> None:
        self.derivatives = model.derivatives


def _setpoint(mode: ap.SpeedMode) -> ap.Setpoint:
    return ap.Setpoint(pitch_mode=ap.PitchMode.DEPTH, yaw_mode=ap.YawMode.HEADING,
                       speed_mode=mode, depth=8.0, heading=math.radians(40.0), rpm=1500.0,
                       speed=1.8)  # fmt: skip


def rows_ours(plant: VehicleModel, gains: ap.Gains) -> Rows:
    s0 = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(1500.0))
    vc, out, c = np.zeros(3), np.empty_like(s0), plant.coeffs
    rows: Rows = {}

    def plant_only(n: int) -> None:
        s = s0
        for _ in range(n):
            s = plant.step(s, (0.0, 0.0, 1500.0), DT_S)

    def kernel_only(n: int) -> None:
        for _ in range(n):
            kernel.rk4_kernel(s0, 0.0, 0.0, 1500.0, c, vc, DT_S, out)

    rows["plant step alone (VehicleModel.step)"] = (plant_only, STEPS)
    rows["plant kernel alone (rk4_kernel)"] = (kernel_only, STEPS)
    for mode in (ap.SpeedMode.RPM, ap.SpeedMode.SPEED):
        sp = _setpoint(mode)
        for label, model in (("fast", plant), ("generic", GenericOnly(plant))):
            rows[f"autopilot.step, {mode.name}, {label} path"] = (
                _api_loop(plant, model, gains, sp, s0, with_plant=False), STEPS)  # fmt: skip
        rows[f"plant + autopilot.step, {mode.name}, fast"] = (
            _api_loop(plant, plant, gains, sp, s0, with_plant=True), STEPS)  # fmt: skip
        rows[f"compiled control step, {mode.name}"] = (
            _compiled(plant, gains, sp, s0, False),
            STEPS,
        )
        rows[f"plant + autopilot compiled, {mode.name}"] = (_compiled(plant, gains, sp, s0, True),
                                                           STEPS)  # fmt: skip
    return rows


def _api_loop(plant, model, gains, sp, s0, *, with_plant):  # type: ignore[no-untyped-def]
    def run(n: int) -> None:
        s, st = s0, ap.initial_state(s0)
        for _ in range(n):
            cmd, st = ap.step(st, measurement=s, setpoint=sp, gains=gains, model=model, dt=DT_S)
            if with_plant:
                s = plant.step(s, (cmd.delta_s, cmd.delta_r, cmd.n), DT_S)

    return run


def _compiled(plant, gains, sp, s0, with_plant):  # type: ignore[no-untyped-def]
    spv, g, c, vc = pack_setpoint(sp), gains.vector, plant.coeffs, np.zeros(3)
    probes, out, work = np.empty((4, 12)), np.empty(N_AP), cm.new_work()

    def run(n: int) -> None:
        s, st = s0.copy(), pack_state(ap.initial_state(s0)).copy()
        for _ in range(n):
            if with_plant:
                cm.vehicle_step(s, spv, g, st, c, c, vc, DT_S, DT_S, work)
            else:
                cm.control_step(s, spv, g, st, c, DT_S, probes, out)

    return run


def rows_peers(plant: VehicleModel, gains: ap.Gains) -> tuple[Rows, list[str]]:
    rows: Rows = {}
    notes: list[str] = []
    peer = NumpyNDI(plant, gains)
    s0 = plant.initial_state(depth_m=5.0, u_m_s=plant.speed_for_rpm(1500.0))

    def numpy_ndi(n: int) -> None:
        x, act = s0[:12].copy(), s0[12:].copy()
        for _ in range(n):
            cmd = peer.autopilot(x, act, (8.0, math.radians(40.0), 1500.0), PEER_DT_S)
            x, act = peer.step(x, act, cmd, PEER_DT_S)

    rows["peer: numpy Prestero + NDI (dt 0.02 s)"] = (numpy_ndi, STEPS // 10)
    fossen = fossen_remus(PEER_DT_S)
    if isinstance(fossen, str):
        notes.append(f"peer Fossen remus100 skipped: {fossen}")
    else:
        rows["peer: Fossen PVS remus100 + autopilot (dt 0.02 s)"] = (fossen[0], STEPS // 10)
    return rows, notes


def main() -> int:
    arg = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arg.add_argument("--rounds", type=int, default=7, help="interleaved rounds (best kept)")
    arg.add_argument(
        "--issue17",
        action="store_true",
        help="then every issue-17 figure: the batch, the SITL against its core",
    )
    arg.add_argument("--sim-s", type=float, default=120.0,
                     help="simulated s per SITL run (--issue17)")  # fmt: skip
    a = arg.parse_args()
    plant = load_vehicle()
    gains = ap.load_gains().replace(fin_max=plant.params.fin_max)
    rows = rows_ours(plant, gains)
    peers, notes = rows_peers(plant, gains)
    rows.update(peers)
    for fn, _ in rows.values():
        fn(5)  # load the compiled cache (or compile) before timing
    best = interleaved(rows, a.rounds)
    base = best["plant step alone (VehicleModel.step)"]
    print(f"control step, best of {a.rounds} interleaved rounds (closed loop, DEPTH + HEADING)")
    print(f"{'':52s} {'us/step':>9s} {'x plant':>8s}")
    for name, us in best.items():
        print(f"{name:52s} {us:9.2f} {us / base:8.2f}")
    for note in notes:
        print(note)
    for mode in ("RPM", "SPEED"):
        ratio = best[f"plant + autopilot compiled, {mode}"] / base
        verdict = "meets" if ratio <= TARGET_RATIO else "MISSES"
        print(f"target plant + autopilot compiled <= {TARGET_RATIO:g}x plant step, {mode}: "
              f"{ratio:.2f}x {verdict}")  # fmt: skip
    if a.issue17:
        issue17(best, rounds=a.rounds, sim_s=a.sim_s)
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


def issue17(best: dict[str, float], *, rounds: int, sim_s: float) -> None:
    """Every issue-17 figure with its ratio and target, the peers beside (one run).

    Items 1 and the peers from the table above; item 4 from ``batch_step.py`` (CPU time on
    one thread; wall time on every core); item 2 from ``sitl_process.py``; item 3 (start-up)
    is ``sitl_process.py``'s own row and ``cold_start.py``.
    """
    import batch_step  # the sibling benchmarks, measured now
    import sitl_process

    plant = best["plant step alone (VehicleModel.step)"]
    kern = best["plant kernel alone (rk4_kernel)"]
    nominal = load_vehicle()
    batch = interleaved(batch_step.thread_rows(nominal), rounds)  # CPU: one thread
    k1024 = min(us for name, us in batch.items() if "1 thread" in name or name.endswith("1024"))
    wall = interleaved(batch_step.thread_rows(nominal), rounds, clock=time.perf_counter)
    threaded = min(us for name, us in wall.items() if "threads=True" in name)
    sw, bw, sc, bc, ss = sitl_process.core_ratio(sim_s=sim_s, repeats=2)
    both = best["plant + autopilot compiled, RPM"]
    rows = [
        ("1 plant + autopilot compiled (RPM)", f"{both:.2f} us", both / plant, "<= 3x plant"),
        ("2 SITL flying + recording (wall)", f"{sw:.0f}x RT", sw / bw, ">= 0.60x bare loop"),
        ("2 the same, steady (1 s windows)", f"{ss:.0f}x RT", ss / bw, ">= 0.60x bare loop"),
        ("2 the same per CPU s", f"{sc:.0f}x RT", sc / bc, ">= 0.60x bare loop"),
        ("4 batch K=1024, one thread (CPU)", f"{k1024:.2f} us", k1024 / kern, "<= 1x kernel"),
        ("4 batch K=1024, every core (wall)", f"{threaded:.2f} us", threaded / wall[
            "plant kernel alone (rk4_kernel)"], "<= 1x kernel"),
    ]  # fmt: skip
    for name, us in best.items():
        if name.startswith("peer"):
            rows.append((name, f"{us:.0f} us", us / plant, "(x plant step)"))
    print(f"issue 17, measured in this run (bare core loop {bw:.0f}x real time)")
    print(f"{'figure':44s} {'measured':>12s} {'ratio':>7s}  target")
    for name, value, ratio, target in rows:
        print(f"{name:44s} {value:>12s} {ratio:7.2f}  {target}")


if __name__ == "__main__":
    sys.exit(main())
