"""Campaign throughput: runs per minute on 1 and 2 workers, real-time factor, Dask's cost.

    python benchmarks/campaign.py [--runs 8] [--rounds 2] [--campaign FILE] [--no-dask]
                                  [--headless-runs 5]

Rows (wall time: the workers run in parallel; best of ``--rounds``, the configurations
interleaved in every round so a load change on a shared machine hits them alike):

* runs per minute of the campaign's first ``--runs`` runs on a local pool of 1 and of 2
  workers (warm: each worker has run one run before the clock starts), and the scaling
  efficiency rate(2) / (2 rate(1)); target >= 0.90 on 2 cores;
* the same on a local Dask cluster of 2 workers, and Dask's cost per run over the local pool
  of 2: (wall(Dask) - wall(pool)) / runs;
* the real-time factor per core (simulated s per CPU s of one process): the simulation core
  alone flying the paper's 5000 rpm GUIDED steps, and a whole headless campaign run (core +
  remus-sitl's MAVLink vehicle + the ground client in one process), flown
  ``--headless-runs`` times: its best and median CPU seconds.

The load average before and after is printed: measure on a quiet machine.
"""

from __future__ import annotations

import argparse
import math
import os
import statistics
import sys
import time
from pathlib import Path

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

from ground.campaign.backends import DaskBackend, LocalPool
from ground.campaign.bundle import bundle_of, campaign_of
from ground.campaign.execute import fly_headless
from ground.campaign.plan import draw_run
from ground.campaign.spec import load_campaign
from sitl.core import simulation

DEFAULT = Path(__file__).resolve().parents[1] / "campaigns" / "paper-robustness.toml"
CORE_SIM_S = 150.0  # the paper scenario's length


def _timed(backend: LocalPool | DaskBackend, bundle: object, runs: range) -> float:
    start = time.perf_counter()
    rows = list(backend.rows(bundle, runs, sitl=False))  # type: ignore[arg-type]
    took = time.perf_counter() - start
    assert all(not r["error"] for r in rows), [r["error"] for r in rows if r["error"]]
    return took


def _core_rtf() -> float:
    """Simulated s per CPU s of the core alone: arm, GUIDED, 5000 rpm, depth and heading."""
    sim = simulation()
    sim.warm_up()
    sim.arm()
    sim.set_mode("GUIDED")
    sim.set_rpm(5000)
    sim.set_depth(5.0)
    sim.set_heading(0.0)
    steps = round(CORE_SIM_S / sim.dt)
    start = time.process_time()
    sim.step(steps // 3)
    sim.set_depth(15.0)
    sim.step(2 * steps // 3 - steps // 3)
    sim.set_heading(math.pi / 2)
    sim.step(steps - 2 * steps // 3)
    return CORE_SIM_S / (time.process_time() - start)


def _run_rtf(path: Path, n: int) -> tuple[float, float, float, float]:
    """One headless campaign run flown ``n`` times in this process (the same draw).

    Returns:
        (simulated s per CPU s, per wall s) of the best, and the best and median CPU s.
    """
    campaign = campaign_of(bundle_of(load_campaign(path)))
    fly_headless(campaign, draw_run(campaign, 0))  # warm: kernels loaded
    cpus, walls, sim_s = [], [], 0.0
    for _ in range(n):
        wall, cpu = time.perf_counter(), time.process_time()
        flight = fly_headless(campaign, draw_run(campaign, 1))
        walls.append(time.perf_counter() - wall)
        cpus.append(time.process_time() - cpu)
        sim_s = float(flight.samples.t_s[-1] - flight.t0_s)
    return sim_s / min(cpus), sim_s / min(walls), min(cpus), statistics.median(cpus)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--campaign", type=Path, default=DEFAULT)
    ap.add_argument("--runs", type=int, default=8, help="runs per measurement")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--no-dask", action="store_true")
    ap.add_argument("--headless-runs", type=int, default=5,
                    help="times the headless run is flown for its real-time factor")  # fmt: skip
    args = ap.parse_args()
    print(f"machine: {machine_figure()}  (python -m timeit 'sum(range(1000))')")
    print(f"cores: {os.cpu_count()}, load average before: {os.getloadavg()}")
    bundle = bundle_of(load_campaign(args.campaign))
    runs = range(2, 2 + args.runs)
    backends: dict[str, LocalPool | DaskBackend] = {"pool 1": LocalPool(1), "pool 2": LocalPool(2)}
    if not args.no_dask:
        backends["dask 2"] = DaskBackend(workers=2)
    best = dict.fromkeys(backends, math.inf)
    try:
        for backend in backends.values():  # warm: every worker has loaded its kernels
            list(backend.rows(bundle, range(backend.workers), sitl=False))
        for _ in range(args.rounds):
            for name, backend in backends.items():
                best[name] = min(best[name], _timed(backend, bundle, runs))
    finally:
        for backend in backends.values():
            backend.close()
    print(f"\n{args.campaign.name}, {args.runs} runs, best of {args.rounds} (wall s):")
    for name, took in best.items():
        print(f"  {name:7s} {took:7.2f} s  {args.runs / took * 60:6.1f} runs/min  "
              f"{took / args.runs:5.2f} s/run")  # fmt: skip
    eff = best["pool 1"] / (2 * best["pool 2"])
    print(f"scaling efficiency on 2 workers: {eff:.3f} (target >= 0.90)")
    if "dask 2" in best:
        extra = (best["dask 2"] - best["pool 2"]) / args.runs * 1000
        print(
            f"Dask's cost per run over the local pool (2 workers): {extra:+.0f} ms "
            f"({100 * extra / 1000 / (best['pool 2'] / args.runs * 2):+.1f} % of a run)"
        )
    cpu_rtf, wall_rtf, best_cpu, median_cpu = _run_rtf(args.campaign, args.headless_runs)
    print(
        f"real-time factor per core: core alone {_core_rtf():.0f}x, a headless campaign run "
        f"{cpu_rtf:.0f}x per CPU s ({wall_rtf:.0f}x per wall s); that run's CPU s: best "
        f"{best_cpu:.3f}, median {median_cpu:.3f} of {args.headless_runs}"
    )
    print(f"load average after: {os.getloadavg()}")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
