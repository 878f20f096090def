"""The recording written by a process of its own against one written in the SITL's process.

    python benchmarks/recording_process.py [--rounds 11] [--steps 30000]

``remus-sitl --record-process`` hands its rows to a recording process
(``sitl.recording.process``); by default it records inline. Three figures, side by side in
one run:

* the SITL's loop at ``--speedup max`` (the vehicle built and flown as ``sitl_budget.py``
  does, default streams to a loopback port nobody reads): not recording, recording inline,
  recording through the process; rounds interleaved, wall and the loop thread's CPU per step
  (median and best of ``--rounds``), and the recording process's CPU per row;
* the longest pauses of the loop: ``Recorder.record`` timed call by call over 600 s of
  simulation (60 000 steps, 6 file chunks) with each back end; an inline recording sends each
  file chunk from the loop's thread;
* the recording process's own cost: wall time from ``Recorder.open`` to a finished
  ``close`` of an empty recording, its CPU and its peak memory (RSS).
"""

from __future__ import annotations

import argparse
import os
import resource
import socket
import statistics
import sys
import tempfile
import time
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import _harness  # noqa: F401 (puts this checkout first on sys.path)
import numpy as np
import sitl_budget as budget
from _timing import machine_figure

from sitl.recording import Recorder, RecorderConfig


def _cpu_s(pid: int) -> float:
    """User + system CPU seconds of a process so far."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().split(")")[-1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _loop(rounds: int, steps: int) -> None:
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    port = rx.getsockname()[1]
    with tempfile.TemporaryDirectory() as d:
        vehicles = {"no recording": budget._vehicle(None, port)}
        for name, process in (("inline", False), ("recording process", True)):
            v = budget._vehicle(None, port)
            v.sim.recorder = Recorder.open(Path(d, f"{process}.rrd"), metadata={},
                                           config=RecorderConfig(process=process))  # fmt: skip
            vehicles[name] = v
        child = vehicles["recording process"].sim.recorder._back._proc.pid  # type: ignore[attr-defined]
        for v in vehicles.values():
            budget._run_vehicle(v, steps, silent=False)  # rerun open, the child started
        wall: dict[str, list[float]] = {k: [] for k in vehicles}
        cpu: dict[str, list[float]] = {k: [] for k in vehicles}
        child_cpu = 0.0
        for _ in range(rounds):
            for name, v in vehicles.items():
                c0, k0 = _cpu_s(child), time.thread_time()
                us = budget._run_vehicle(v, steps, silent=False)[0]
                cpu[name].append((time.thread_time() - k0) / steps * 1e6)
                wall[name].append(us)
                if name == "recording process":
                    child_cpu += _cpu_s(child) - c0
        for v in vehicles.values():
            v.close()
    rx.close()
    base = statistics.median(wall["no recording"])
    print(f"the SITL's loop at --speedup max, {rounds} interleaved rounds x {steps} steps")
    print(f"{'recording':<20} {'wall us/step':>22} {'loop thread CPU':>22} {'over none':>10}")
    for name in vehicles:
        w, c = wall[name], cpu[name]
        print(f"{name:<20} {statistics.median(w):9.2f} (best {min(w):5.2f}) "
              f"{statistics.median(c):9.2f} (best {min(c):5.2f}) "
              f"{statistics.median(w) - base:+9.2f}")  # fmt: skip
    paired = sorted(a - b for a, b in zip(wall["recording process"], wall["inline"], strict=True))
    print(f"recording process - inline, round by round: median {statistics.median(paired):+.2f}"
          f" us/step ({paired[0]:+.2f} .. {paired[-1]:+.2f})")  # fmt: skip
    print(f"the recording process's CPU: {child_cpu / (rounds * steps) * 1e6:.2f} us a row")


def _pauses(steps: int = 60_000) -> None:
    print(f"the loop's longest pauses: Recorder.record call by call, {steps} steps")
    cmd = SimpleNamespace(delta_s=0.0, delta_r=0.0, n=0.0)
    ap = SimpleNamespace(z_d=0.0, theta_d=0.0, psi_d=0.0, r_d=0.0)
    for process in (False, True):
        with tempfile.TemporaryDirectory() as d:
            rec = Recorder.open(Path(d, "p.rrd"), metadata={},
                                config=RecorderConfig(process=process))  # fmt: skip
            s, took = np.zeros(15), np.empty(steps)
            for k in range(steps):
                s[8] = 0.001 * k
                t0 = time.perf_counter()
                rec.record(k * 0.01, state=s, command=cmd, setpoint=None, ap_state=ap,
                           mode="MANUAL")  # fmt: skip
                took[k] = time.perf_counter() - t0
            rec.close()
        ms = np.sort(took[2000:]) * 1e3  # after the first file chunk's open
        name = "recording process" if process else "inline"
        print(f"  {name:<18} median {np.median(ms) * 1e3:5.1f} us; longest five "
              f"{', '.join(f'{x:.2f}' for x in ms[-5:])} ms")  # fmt: skip


def _own_cost() -> None:
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        Recorder.open(Path(d, "e.rrd"), metadata={}, config=RecorderConfig(process=True)).close()
        took = time.perf_counter() - t0
    ru: Any = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(
        f"the recording process: open to a finished close {took:.2f} s, CPU "
        f"{ru.ru_utime + ru.ru_stime:.2f} s, peak RSS {ru.ru_maxrss / 1024:.0f} MiB"
    )


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=11)
    ap.add_argument("--steps", type=int, default=30_000)
    a = ap.parse_args()
    if not sys.platform.startswith("linux"):
        print("recording_process.py: reads /proc (Linux)", file=sys.stderr)
        return 2
    _own_cost()  # first: the children's figures are this one's alone
    _loop(a.rounds, a.steps)
    _pauses()
    print(f"machine: {machine_figure()}; {os.cpu_count()} CPUs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
