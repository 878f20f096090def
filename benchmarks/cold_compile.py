"""Cold compile time (empty numba cache) of what the SITL loads before its first HEARTBEAT.

    python benchmarks/cold_compile.py [--baseline DIR] [--runs 2]

Each set runs in a fresh interpreter with its own empty ``NUMBA_CACHE_DIR`` (the first run
after an install), then once more with that cache filled (every later run). Figures are the
child's CPU seconds (compiling is single-threaded, so on an idle machine this is the wall
time; on a shared one it leaves out the time other users took). Sets:

* ``sitl warm-up``: what ``sitl/loop.py`` calls before the first HEARTBEAT: the plant step
  (``rk4_kernel``), ``affine_probe`` and one ``autopilot.step`` (the compiled control law);
* ``compiled vehicle step``: the same plus ``sitl.core.compiled.vehicle_step`` (what the simulation
  core will call per step once it is wired);
* ``batch``: ``VehicleBatch.step`` (campaigns, vector environments);
* ``batch, threads=True``: the same spread over numba's threads (its own compiled kernel).

``--baseline DIR`` runs the branch point's warm-up (a ``git archive`` of that commit: its
plant step and ``affine_probe``; its autopilot was pure Python) the same way, side by side.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import _harness  # noqa: F401 (puts this checkout first on sys.path)
from _timing import machine_figure

REPO = Path(__file__).resolve().parents[1]

_PRELUDE = """
import time
t0 = time.process_time()
import numpy as np
import autopilot as ap
from sitl.plant import load_vehicle
model = load_vehicle()
gains = ap.load_gains().replace(fin_max=model.params.fin_max)
s = model.initial_state(depth_m=5.0, u_m_s=1.5)
t1 = time.process_time()
model.step(s, (0.0, 0.0, 0.0), 0.01)
model.affine_probe(s)
"""
_AP = """
ap.step(ap.initial_state(s), measurement=s, setpoint=ap.Setpoint(), gains=gains, model=model,
        dt=0.01)
"""
_VEHICLE = """
from autopilot.layout import pack_setpoint, pack_state
from sitl.core import compiled as cm
cm.vehicle_step(s.copy(), pack_setpoint(ap.Setpoint()), gains.vector,
                pack_state(ap.initial_state(s)).copy(), model.coeffs, model.coeffs,
                np.zeros(3), 0.01, 0.01, cm.new_work())
"""
_BATCH = """
from sitl.core.batch import VehicleBatch
VehicleBatch([model] * 2, gains=gains, dt=0.01).step(2)
"""
_THREADS = """
from sitl.core.batch import VehicleBatch
VehicleBatch([model] * 2, gains=gains, dt=0.01, threads=True).step(2)
"""
_END = "print(f'{t1 - t0:.3f} {time.process_time() - t1:.3f}')\n"
SETS = {
    "sitl warm-up": _PRELUDE + _AP,
    "compiled vehicle step": _PRELUDE + _AP + _VEHICLE,
    "batch": _PRELUDE + _BATCH,
    "batch, threads=True": _PRELUDE + _THREADS,
}
BASELINE = _PRELUDE  # the branch point: the plant step and affine_probe only


def timed(code: str, *, path: Path, cache: str) -> tuple[float, float]:
    """(import s, first calls s) of code run by a fresh interpreter with that cache."""
    env = dict(os.environ, PYTHONPATH=str(path), NUMBA_CACHE_DIR=cache)
    out = subprocess.run([sys.executable, "-c", code + _END], env=env, cwd=path,
                         capture_output=True, text=True, check=True)  # fmt: skip
    a, b = out.stdout.split()
    return float(a), float(b)


def measure(code: str, path: Path, runs: int) -> tuple[float, float, float]:
    """(best cold compile s, best warm load s, import s) over runs fresh caches."""
    cold = warm = imp = float("inf")
    for _ in range(runs):
        with tempfile.TemporaryDirectory(prefix="numba-cold-") as cache:
            i, c = timed(code, path=path, cache=cache)
            _, w = timed(code, path=path, cache=cache)
        cold, warm, imp = min(cold, c), min(warm, w), min(imp, i)
    return cold, warm, imp


def main() -> int:
    arg = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    arg.add_argument("--baseline", help="checkout of the branch point (e.g. git archive 4da9fff)")
    arg.add_argument("--runs", type=int, default=2, help="fresh caches per set (best kept)")
    a = arg.parse_args()
    rows = []
    if a.baseline:
        rows.append(("baseline: sitl warm-up", measure(BASELINE, Path(a.baseline), a.runs)))
    for name, code in SETS.items():
        rows.append((name, measure(code, REPO, a.runs)))
    print(f"CPU s of the first calls with an empty numba cache (cold) and a filled one (warm), "
          f"best of {a.runs}")  # fmt: skip
    print(f"{'':32s} {'cold s':>8s} {'warm s':>8s} {'import s':>9s}")
    for name, (cold, warm, imp) in rows:
        print(f"{name:32s} {cold:8.2f} {warm:8.3f} {imp:9.3f}")
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
