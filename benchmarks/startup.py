"""Start-up: process start -> first HEARTBEAT on loopback (issue 17 item 3).

    python benchmarks/startup.py [--runs 7] [--importtime] [--source DIR]

Each run starts ``python -m sitl`` as a user does (real time, default streams, recording to a
temporary file, or ``--no-record``) with ``--out`` pointing at a loopback socket of this
script, and times ``Popen`` to the first HEARTBEAT's arrival, three ways: with the kernels
compiled ahead of time (``remus-sitl --build-kernels``, built first into a temporary
``REMUS_KERNEL_DIR``), and with numba loading them from its warm cache (``REMUS_KERNELS=jit``,
the fallback), with recording on and off. The variants alternate run by run, so a load change
on the shared machine hits them alike; median and min of N are printed with ``python -m
timeit "sum(range(1000))"`` for comparing machines. Numba's cache is warmed by one run
first. The phases (interpreter, imports, build, kernel load, collector freeze) come from N
runs of a child that does what ``remus-sitl`` does before its first HEARTBEAT, with a clock
between the steps, both ways. ``--importtime`` adds one ``python -X importtime`` run and
prints the import time of the heavy top-level packages until the vehicle is built.

``--source`` measures another checkout (e.g. ``git archive`` of an earlier commit) with this
interpreter.

Target: <= 1.0 s to the first HEARTBEAT with recording on, the vehicle ready when it speaks
(kernels loaded, sockets bound, recording file checked writable).
"""

from __future__ import annotations

import argparse
import itertools
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import REPO
from _timing import machine_figure
from pymavlink import mavutil

TARGET_S = 1.0
FIRST_HEARTBEAT_BOUND_S = 600.0  # wall: a cold compile on a slow machine (the warm-up run)
#: Packages listed one by one in the import table (the heaviest first).
HEAVY_ROWS = 10


def once(
    source: Path, record: Path | None, *, extra_env: dict[str, str] | None = None
) -> tuple[float, str]:
    """(Popen -> first HEARTBEAT wall s, the SITL's stderr) of one start."""
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                      source_component=190)  # fmt: skip
    port = conn.port.getsockname()[1]
    rec = ["--no-record"] if record is None else ["--record", str(record)]
    env = _env(source, extra_env)
    with tempfile.TemporaryFile() as err:
        start = time.monotonic()
        proc = subprocess.Popen(
            [sys.executable, "-m", "sitl", *rec, "--no-params", "--out",
             f"udpout:127.0.0.1:{port}"],
            cwd=source, env=env, stdout=subprocess.DEVNULL, stderr=err,
        )  # fmt: skip
        try:
            hb = conn.wait_heartbeat(timeout=FIRST_HEARTBEAT_BOUND_S)
            took = time.monotonic() - start
            if hb is None:
                raise SystemExit(f"no HEARTBEAT within {FIRST_HEARTBEAT_BOUND_S:g} s")
        finally:
            proc.terminate()
            proc.wait(timeout=60)
            conn.close()
        err.seek(0)
        return took, err.read().decode(errors="replace")


#: What ``remus-sitl`` does before its first HEARTBEAT (``sitl.cli.main``, ``sitl.loop.run``),
#: with a clock after each phase; prints the phase ends (s after the interpreter started).
PHASES = """
import time, sys
t0 = time.monotonic()
import gc, os
try:
    from sitl import aot  # a checkout without it (--source) runs numba only
    aot.activate()
except ImportError:
    pass
ta = time.monotonic()
from sitl.cli import build_parser
from sitl.app import build
from sitl.loop import run
t1 = time.monotonic()
args = build_parser().parse_args(sys.argv[1:])
app = build(args)
t2 = time.monotonic()
app.vehicle.sim.warm_up()
t3 = time.monotonic()
gc.freeze()
t4 = time.monotonic()
app.vehicle.wall_now = time.monotonic()
app.vehicle.send_heartbeat()
t5 = time.monotonic()
app.vehicle.close()
print(t0, ta, t1, t2, t3, t4, t5, int("numba" in sys.modules))
"""
PHASE_NAMES = ("compiled kernels (sitl.aot.activate)", "imports (sitl.cli, sitl.app, sitl.loop)",
               "build (files, sockets, recorder, simulation)", "kernel load (first dispatch)",
               "gc.freeze", "first HEARTBEAT sent")  # fmt: skip


def _env(source: Path, extra: dict[str, str] | None) -> dict[str, str]:
    """The SITL's environment: this checkout first, the variant's variables."""
    return dict(os.environ, PYTHONPATH=str(source), **(extra or {}))


def phases(
    source: Path, record: Path, extra_env: dict[str, str]
) -> tuple[float, list[float], bool]:
    """(Popen -> interpreter running s, each phase's duration s, numba loaded) of one child."""
    start = time.monotonic()
    out = subprocess.run(
        [sys.executable, "-c", PHASES, "--record", str(record), "--no-params", "--out",
         "udpout:127.0.0.1:9"],
        cwd=source, env=_env(source, extra_env), capture_output=True, text=True, check=True,
    )  # fmt: skip
    *ends, numba = (float(v) for v in out.stdout.split())
    return ends[0] - start, [b - a for a, b in itertools.pairwise(ends)], bool(numba)


def build_kernels(source: Path, kernel_dir: Path) -> float:
    """Compile the kernels ahead of time into kernel_dir (``sitl.aot_build``); wall s."""
    start = time.monotonic()
    subprocess.run([sys.executable, "-m", "sitl.aot_build", str(kernel_dir)], cwd=source,
                   env=_env(source, None), check=True, stdout=subprocess.DEVNULL)  # fmt: skip
    return time.monotonic() - start


#: The loop thread's view of rerun importing on another thread: the gaps of a 1 ms sleep
#: loop for as long as the import takes, and for 1.5 s without it (numpy and numba loaded, as
#: in the SITL). Prints: import s, worst and p99 gap with the import, worst and p99 without.
STALL = """
import threading, time, numpy, numba

def gaps(until):
    last, out = time.perf_counter(), []
    while not until(last):
        time.sleep(0.001)
        now = time.perf_counter()
        out.append(now - last)
        last = now
    out.sort()
    return out[-1], out[int(len(out) * 0.99)]

t0 = time.perf_counter()
base = gaps(lambda now: now - t0 > 1.5)
done = threading.Event()
threading.Thread(target=lambda: (__import__("rerun"), done.set()), daemon=True).start()
t1 = time.perf_counter()
during = gaps(lambda now: done.is_set())
print(time.perf_counter() - t1, *during, *base)
"""


def import_stall(source: Path) -> list[float]:
    """(rerun import s, worst and p99 loop gap during it, worst and p99 without) in s."""
    env = dict(os.environ, PYTHONPATH=str(source))
    out = subprocess.run([sys.executable, "-c", STALL], cwd=source, env=env,
                         capture_output=True, text=True, check=True)  # fmt: skip
    return [float(v) for v in out.stdout.split()]


def import_times(stderr: str) -> dict[str, float]:
    """Import time (s) by top-level package in a ``-X importtime`` log: the self time of every
    module of the package (its dependencies count for themselves), up to the line the SITL
    logs when the vehicle is built (what comes later is after start-up)."""
    out: dict[str, float] = {}
    stderr = stderr.split(" on udpout:", 1)[0]
    for m in re.finditer(r"import time:\s+(\d+) \|\s+\d+ \| *(\S+)", stderr):
        package = m.group(2).split(".")[0]
        out[package] = out.get(package, 0.0) + int(m.group(1)) / 1e6
    return out


#: The variants: name -> the SITL's extra environment.
VARIANTS = {
    "compiled, recording on": {},
    "compiled, --no-record": {},
    "numba, recording on": {"REMUS_KERNELS": "jit"},
    "numba, --no-record": {"REMUS_KERNELS": "jit"},
}


def main() -> int:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--importtime", action="store_true", help="one -X importtime run as well")
    ap.add_argument("--source", type=Path, default=REPO, help="checkout to run (default: this)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="startup-") as d:
        path, kernel_dir = Path(d) / "run.rrd", Path(d) / "kernels"
        src = args.source.resolve()
        has_aot = (src / "sitl" / "aot_build.py").is_file()
        variants = {n: dict(e, REMUS_KERNEL_DIR=str(kernel_dir)) for n, e in VARIANTS.items()
                    if has_aot or e}  # fmt: skip
        once(src, path, extra_env=variants["numba, recording on"])  # warms numba's cache
        built_s = build_kernels(src, kernel_dir) if has_aot else math.nan
        times: dict[str, list[float]] = {name: [] for name in variants}
        for _ in range(args.runs):
            for name, env in variants.items():
                times[name].append(once(src, None if "no-record" in name else path,
                                        extra_env=env)[0])  # fmt: skip
        kinds = [k for k in ("compiled", "numba") if f"{k}, recording on" in variants]
        parts = {k: [phases(src, path, variants[f"{k}, recording on"]) for _ in range(args.runs)]
                 for k in kinds}  # fmt: skip
        stalls = [import_stall(src) for _ in range(3)]
        imports = {}
        if args.importtime:
            log = once(src, path, extra_env=dict(variants[next(iter(variants))],
                                                 PYTHONPROFILEIMPORTTIME="1"))[1]  # fmt: skip
            imports = import_times(log)
    print(f"source: {args.source}")
    print(f"machine: {machine_figure()}")
    if has_aot:
        print(f"kernels compiled ahead of time in {built_s:.1f} s (remus-sitl --build-kernels)")
    print(f"process start -> first HEARTBEAT, {args.runs} runs each (numba: warm cache):")
    for name, runs in times.items():
        med, best = statistics.median(runs), min(runs)
        verdict = (f"ok, {TARGET_S - med:.2f} s under the {TARGET_S:g} s target" if med <= TARGET_S
                   else f"OVER the {TARGET_S:g} s target by {med - TARGET_S:.2f} s")  # fmt: skip
        print(f"  {name:23s} median {med:5.2f} s, min {best:5.2f} s ({verdict})")
    print("where it goes, recording on (median of the child runs; monotonic clock, s):")
    print(f"  {'':45s} " + " ".join(f"{kind:>8s}" for kind in parts))
    rows = [("interpreter start (Popen -> first line)", lambda p: p[0])]
    rows += [(name, lambda p, i=i: p[1][i]) for i, name in enumerate(PHASE_NAMES)]
    for name, get in rows:
        print(f"  {name:45s} " + " ".join(f"{statistics.median(get(p) for p in runs):8.3f}"
                                          for runs in parts.values()))  # fmt: skip
    print(f"  {'numba imported before the first HEARTBEAT':45s} "
          + " ".join(f"{'yes' if any(p[2] for p in runs) else 'no':>8s}"
                     for runs in parts.values()))  # fmt: skip
    print("the loop thread while rerun imports on another (1 ms sleep loop, 3 runs, ms):")
    for imp, worst, p99, base_worst, base_p99 in stalls:
        print(f"  import {imp:5.2f} s: gaps worst {worst * 1e3:4.0f}, p99 {p99 * 1e3:5.1f}; "
              f"without it worst {base_worst * 1e3:4.0f}, p99 {base_p99 * 1e3:5.1f}")  # fmt: skip
    if imports:
        print("imports until the vehicle is built (self time by package, -X importtime):")
        top = sorted(imports.items(), key=lambda kv: -kv[1])
        for name, s in top[:HEAVY_ROWS]:
            print(f"  {name:12s} {s:5.3f} s")
        rest = sum(s for _, s in top[HEAVY_ROWS:])
        print(f"  {'the rest':12s} {rest:5.3f} s ({len(top) - HEAVY_ROWS} packages)")
        print("  (rerun absent: it is imported after the first HEARTBEAT)"
              if "rerun" not in imports else "")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
