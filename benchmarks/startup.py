"""Start-up: process start -> first HEARTBEAT on loopback, warm numba cache (issue 17 item 3).

    python benchmarks/startup.py [--runs 7] [--importtime] [--source DIR]

Each run starts ``python -m sitl`` as a user does (real time, default streams, recording to a
temporary file, or ``--no-record``) with ``--out`` pointing at a loopback socket of this
script, and times ``Popen`` to the first HEARTBEAT's arrival. The two variants alternate run by
run, so a load change on the shared machine hits them alike; median and min of N are printed
with ``python -m timeit "sum(range(1000))"`` for comparing machines. The cache is warmed by
one run first. The phases (interpreter, imports, build, kernel load, collector freeze) come
from N runs of a child that does what ``remus-sitl`` does before its first HEARTBEAT, with a
clock between the steps. ``--importtime`` adds one ``python -X importtime`` run and prints
the cumulative import time of the heavy top-level packages until the vehicle is built.

``--source`` measures another checkout (e.g. ``git archive`` of an earlier commit) with this
interpreter.

Target: <= 1.0 s to the first HEARTBEAT with recording on, the vehicle ready when it speaks
(kernels loaded, sockets bound, recording file checked writable).
"""

from __future__ import annotations

import argparse
import itertools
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
    env = dict(os.environ, PYTHONPATH=str(source), **(extra_env or {}))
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
from sitl.cli import build_parser
from sitl.app import build
from sitl.loop import run
t1 = time.monotonic()
args = build_parser().parse_args(sys.argv[1:])
app = build(args)
t2 = time.monotonic()
app.vehicle.sim.warm_up()
t3 = time.monotonic()
gc.collect(); gc.freeze()
t4 = time.monotonic()
app.vehicle.wall_now = time.monotonic()
app.vehicle.send_heartbeat()
t5 = time.monotonic()
app.vehicle.close()
print(t0, t1, t2, t3, t4, t5)
"""
PHASE_NAMES = ("imports (sitl.cli, sitl.app, sitl.loop)", "build (files, sockets, recorder, "
               "simulation)", "kernel load (numba first dispatch)", "gc.collect + gc.freeze",
               "first HEARTBEAT sent")  # fmt: skip


def phases(source: Path, record: Path) -> tuple[float, list[float]]:
    """(Popen -> interpreter running s, each phase's duration s) of one child run."""
    start = time.monotonic()
    out = subprocess.run(
        [sys.executable, "-c", PHASES, "--record", str(record), "--no-params", "--out",
         "udpout:127.0.0.1:9"],
        cwd=source, env=dict(os.environ, PYTHONPATH=str(source)), capture_output=True, text=True,
        check=True,
    )  # fmt: skip
    ends = [float(v) for v in out.stdout.split()]
    return ends[0] - start, [b - a for a, b in itertools.pairwise(ends)]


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


def main() -> int:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=7)
    ap.add_argument("--importtime", action="store_true", help="one -X importtime run as well")
    ap.add_argument("--source", type=Path, default=REPO, help="checkout to run (default: this)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="startup-") as d:
        path = Path(d) / "run.rrd"
        src = args.source.resolve()
        once(src, path)  # fills the numba cache if it is cold
        times: dict[str, list[float]] = {"recording on": [], "--no-record": []}
        for _ in range(args.runs):
            times["recording on"].append(once(src, path)[0])
            times["--no-record"].append(once(src, None)[0])
        parts = [phases(src, path) for _ in range(args.runs)]
        stalls = [import_stall(src) for _ in range(3)]
        imports = {}
        if args.importtime:
            log = once(src, path, extra_env={"PYTHONPROFILEIMPORTTIME": "1"})[1]
            imports = import_times(log)
    print(f"source: {args.source}")
    print(f"machine: {machine_figure()}")
    print(f"process start -> first HEARTBEAT, warm numba cache, {args.runs} runs each:")
    for name, runs in times.items():
        med, best = statistics.median(runs), min(runs)
        verdict = "ok" if med <= TARGET_S else f"OVER the {TARGET_S:g} s target"
        print(f"  {name:13s} median {med:5.2f} s, min {best:5.2f} s ({verdict})")
    print("where it goes (median of the child runs; monotonic clock, s):")
    print(f"  {'interpreter start (Popen -> first line)':45s} "
          f"{statistics.median(p[0] for p in parts):5.3f}")  # fmt: skip
    for i, name in enumerate(PHASE_NAMES):
        print(f"  {name:45s} {statistics.median(p[1][i] for p in parts):5.3f}")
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
