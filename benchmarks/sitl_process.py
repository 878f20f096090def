"""The whole SITL process: real-time factor at max speed, CPU at --speedup 1, start-up time.

    python benchmarks/sitl_process.py [--sim-s 300] [--window-s 10] [--ratio-only]
                                      [--environment NAME]

A loopback client drains the telemetry (default ArduSub rates), so the vehicle really encodes
and sends it. "flying" runs a script that arms, enters GUIDED and holds 5 m depth, heading 90
deg at 1500 rpm, so the autopilot runs every step; "idle" is the boot state (disarmed MANUAL,
no autopilot). CPU at speed-up 1 is utime + stime from /proc/<pid>/stat over a window that
starts after start-up. Best of N everywhere (the machine is shared).

Targets (issue 10): flying + recording at max >= 150x real time; at --speedup 1 <= 10 % of
one core; process start -> first HEARTBEAT <= 2 s. Issue 17: flying + recording at max >= 60 %
of the bare core loop's real-time factor (``Simulation.step`` flying the same way in a fresh
Python, no MAVLink, no recording, with the kernels ``remus-sitl`` loads: compiled ahead of time
when ``--build-kernels`` built them, else numba), the two run alternately; also per CPU second,
every thread of the SITL counted from its first HEARTBEAT (load on a shared machine then
counts less). ``--environment`` measures the ratio in an ocean (the SITL and the bare loop
both in it, seed 0).
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import statistics
import subprocess
import sys
import time
from typing import Any

from _harness import REPO, Client, cpu_seconds, fly_script, spawn, stop, temp_dir
from _timing import machine_figure

TARGET_RTF = 150.0
#: Issue 17: flying + recording at max >= 60 % of the bare core loop's real-time factor.
TARGET_CORE_RATIO = 0.60
TARGET_CPU_PCT = 10.0
TARGET_STARTUP_S = 2.0
SETTLE_S = 3.0  # start-up excluded from the CPU window
#: One-second RTF windows left out of the steady figure (rerun imports on a thread then).
STEADY_SKIP = 2


def max_rtf(*, sim_s: float, fly: bool, record: bool, repeats: int) -> float:
    """Best real-time factor over repeats at --speedup max (as the SITL logs it)."""
    best = 0.0
    with temp_dir() as d:
        for i in range(repeats):
            client = Client()
            args = ["--out", client.url, "--speedup", "max", "--duration", str(sim_s)]
            args += ["--record", f"{d}/r{i}.rrd"] if record else ["--no-record"]
            args += ["--script", fly_script(d)] if fly else []
            proc = spawn(*args, stderr=subprocess.PIPE)
            _, err = proc.communicate(timeout=600)
            client.close()
            m = re.search(r"real-time factor ([0-9.]+)\)", err)
            best = max(best, float(m.group(1)) if m else 0.0)
    return best


_BARE = """
import math, sys, time
from sitl import aot
aot.activate()  # the kernels remus-sitl itself uses: compiled ahead of time if built, or numba
from sitl.core import simulation
sim = simulation(environment={environment!r}, seed=0)  # remus-sitl's default seed
sim.warm_up()
sim.step(10)
sim.arm(); sim.set_mode("GUIDED"); sim.set_rpm(1500); sim.set_depth(5.0)
sim.set_heading(math.radians(90))
n = round({sim_s} / sim.dt)
w, c = time.perf_counter(), time.process_time()
sim.step(n)
print(n * sim.dt / (time.perf_counter() - w), n * sim.dt / (time.process_time() - c))
"""


def bare_loop(sim_s: float, environment: str | None = None) -> tuple[float, float]:
    """(wall RTF, CPU RTF) of the core alone flying as FLY_SCRIPT does, in a fresh Python.

    In ``environment`` (an ocean, seed 0 as remus-sitl's default), else still water.
    """
    code = _BARE.format(sim_s=sim_s, environment=environment)
    out = subprocess.run([sys.executable, "-c", code], cwd=REPO,
                         env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True,
                         text=True, check=True)  # fmt: skip
    wall, cpu = out.stdout.split()
    return float(wall), float(cpu)


def sitl_run(
    *, sim_s: float, directory: str, environment: str | None = None
) -> tuple[float, float, float]:
    """(wall RTF as the SITL logs it, CPU RTF, steady wall RTF) flying with recording, at max.

    CPU RTF is simulated s per CPU s of the process, every thread counted (the recorder's
    too), from the first HEARTBEAT (start-up and compile excluded) to its exit. The steady
    RTF is the median of the SITL's own one-second windows (NAMED_VALUE_FLOAT "RTF") after
    the first ``STEADY_SKIP`` (rerun's import on its thread shares the interpreter then).
    """
    first: list[float] = []
    windows: list[float] = []
    client = Client()
    args = ["--out", client.url, "--speedup", "max", "--duration", str(sim_s),
            "--record", f"{directory}/ratio.rrd", "--script", fly_script(directory)]  # fmt: skip
    args += ["--environment", environment] if environment else []
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    proc = spawn(*args, stderr=subprocess.PIPE)

    def on_message(m: Any, t: float) -> None:
        if not first and m.get_msgId() == 0:
            first.append(cpu_seconds(proc.pid))
        elif (
            m.get_type() == "NAMED_VALUE_FLOAT"
            and m.name.rstrip("\0") == "RTF"
            and (not windows or m.value != windows[-1])  # a window's value is sent many times
        ):
            windows.append(m.value)

    client.on_message = on_message
    _, err = proc.communicate(timeout=600)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    client.close()
    m = re.search(r"real-time factor ([0-9.]+)\)", err)
    total = (after.ru_utime + after.ru_stime) - (before.ru_utime + before.ru_stime)
    running = total - (first[0] if first else 0.0)
    steady = statistics.median(windows[STEADY_SKIP:]) if len(windows) > STEADY_SKIP else 0.0
    return (float(m.group(1)) if m else 0.0), sim_s / max(running, 1e-9), steady


def core_ratio(*, sim_s: float, repeats: int, environment: str | None = None) -> tuple[float, ...]:
    """Best (SITL wall RTF, bare wall RTF, SITL CPU RTF, bare CPU RTF, SITL steady wall RTF),
    runs interleaved."""
    best = [0.0] * 5
    with temp_dir() as d:
        for _ in range(repeats):
            bw, bc = bare_loop(sim_s, environment)
            sw, sc, ss = sitl_run(sim_s=sim_s, directory=d, environment=environment)
            best = [max(a, b) for a, b in zip(best, (sw, bw, sc, bc, ss), strict=True)]
    return tuple(best)


def cpu_pct(*, fly: bool, record: bool, window_s: float, repeats: int) -> float:
    """Lowest % of one core over a steady-state window at --speedup 1."""
    best = float("inf")
    with temp_dir() as d:
        for i in range(repeats):
            client = Client()
            args = ["--out", client.url, "--speedup", "1"]
            args += ["--record", f"{d}/c{i}.rrd"] if record else ["--no-record"]
            args += ["--script", fly_script(d)] if fly else []
            proc = spawn(*args)
            try:
                time.sleep(SETTLE_S)
                t0, c0 = time.monotonic(), cpu_seconds(proc.pid)
                time.sleep(window_s)
                t1, c1 = time.monotonic(), cpu_seconds(proc.pid)
            finally:
                stop(proc)
                client.close()
            best = min(best, 100.0 * (c1 - c0) / (t1 - t0))
    return best


def startup_s(repeats: int) -> float:
    """Best wall time from process start to the first HEARTBEAT at the client."""
    best = float("inf")
    for _ in range(repeats):
        got: list[float] = []

        def on_message(m: Any, t: float, got: list[float] = got) -> None:
            if m.get_msgId() == 0:
                got.append(t)

        client = Client(on_message=on_message)
        t0 = time.time()  # the Client's time stamps are in this clock
        proc = spawn("--out", client.url, "--no-record")
        try:
            while not got and time.time() - t0 < 30.0:
                time.sleep(0.002)
        finally:
            stop(proc)
            client.close()
        best = min(best, got[0] - t0 if got else float("inf"))
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sim-s", type=float, default=300.0, help="simulated s per max-speed run")
    ap.add_argument("--window-s", type=float, default=10.0, help="CPU window at speed-up 1 (s)")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--ratio-only", action="store_true", help="only the issue-17 core ratio")
    ap.add_argument("--environment", metavar="NAME",
                    help="the ratio in an ocean (both sides), e.g. coastal_survey")  # fmt: skip
    a = ap.parse_args()
    n = a.repeats
    rows: list[tuple[str, str, str]] = []
    if a.ratio_only:
        water = f", in {a.environment}" if a.environment else ""
        _print(ratio_rows(sim_s=a.sim_s, repeats=n, environment=a.environment),
               f"SITL against its core{water}, best of {n}")  # fmt: skip
        return 0
    rtf = {}
    for fly, rec in ((False, False), (True, False), (True, True)):
        rtf[fly, rec] = max_rtf(sim_s=a.sim_s, fly=fly, record=rec, repeats=n)
        name = f"max speed, {'flying' if fly else 'idle'}, {'recording' if rec else 'no recording'}"
        target = f">= {TARGET_RTF:.0f}x" if fly and rec else ""
        rows.append((name, f"{rtf[fly, rec]:.0f}x real time", target))
    rows += ratio_rows(sim_s=a.sim_s, repeats=n, environment=a.environment)
    rows.append(("  recording cost (flying)", f"{rtf[True, False] / rtf[True, True]:.2f}x", ""))
    rows.append(("  autopilot cost (no rec.)", f"{rtf[False, False] / rtf[True, False]:.2f}x", ""))
    for fly, rec in ((False, False), (True, True)):
        pct = cpu_pct(fly=fly, record=rec, window_s=a.window_s, repeats=n)
        name = f"--speedup 1, {'flying, recording' if fly else 'idle, no recording'}"
        rows.append((name, f"{pct:.1f} % of one core", f"<= {TARGET_CPU_PCT:.0f} %" if fly else ""))
    rows.append(("start-up to first HEARTBEAT", f"{startup_s(n):.2f} s",
                 f"<= {TARGET_STARTUP_S:.0f} s"))  # fmt: skip
    _print(rows, f"SITL process, best of {n} (CPU: {a.window_s:g} s window after {SETTLE_S:g} s)")
    return 0


def ratio_rows(
    *, sim_s: float, repeats: int, environment: str | None = None
) -> list[tuple[str, str, str]]:
    """Issue 17 item 2: the SITL flying + recording against the bare core loop."""
    sw, bw, sc, bc, ss = core_ratio(sim_s=sim_s, repeats=repeats, environment=environment)
    steady = f"{ss / bw:.0%} ({ss:.0f}x)" if ss else f"(under {STEADY_SKIP + 1} s of wall)"
    return [
        ("bare core loop (Simulation.step), flying", f"{bw:.0f}x real time", ""),
        ("  SITL flying + recording / bare, wall", f"{sw / bw:.0%} ({sw:.0f}x)",
         f">= {TARGET_CORE_RATIO:.0%}"),
        ("  the same, steady (1 s windows)", steady, ""),
        ("  the same per CPU s (every thread)", f"{sc / bc:.0%} ({sc:.0f}x / {bc:.0f}x)", ""),
    ]  # fmt: skip


def _print(rows: list[tuple[str, str, str]], title: str) -> None:
    print(title)
    print(f"{'figure':<40} {'measured':>22}  target")
    for name, value, target in rows:
        print(f"{name:<40} {value:>22}  {target}")
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')


if __name__ == "__main__":
    sys.exit(main())
