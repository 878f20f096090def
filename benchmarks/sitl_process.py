"""The whole SITL process: real-time factor at max speed, CPU at --speedup 1, start-up time.

    python benchmarks/sitl_process.py [--sim-s 300] [--window-s 10]

A loopback client drains the telemetry (default ArduSub rates), so the vehicle really encodes
and sends it. "flying" runs a script that arms, enters GUIDED and holds 5 m depth, heading 90
deg at 1500 rpm, so the autopilot runs every step; "idle" is the boot state (disarmed MANUAL,
no autopilot). CPU at speed-up 1 is utime + stime from /proc/<pid>/stat over a window that
starts after start-up. Best of N everywhere (the machine is shared).

Targets (issue 10): flying + recording at max >= 150x real time; at --speedup 1 <= 10 % of
one core; process start -> first HEARTBEAT <= 2 s.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import time
from typing import Any

from _harness import Client, cpu_seconds, fly_script, spawn, stop, temp_dir

TARGET_RTF = 150.0
TARGET_CPU_PCT = 10.0
TARGET_STARTUP_S = 2.0
SETTLE_S = 3.0  # start-up excluded from the CPU window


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
    a = ap.parse_args()
    n = a.repeats
    rows: list[tuple[str, str, str]] = []
    rtf = {}
    for fly, rec in ((False, False), (True, False), (True, True)):
        rtf[fly, rec] = max_rtf(sim_s=a.sim_s, fly=fly, record=rec, repeats=n)
        name = f"max speed, {'flying' if fly else 'idle'}, {'recording' if rec else 'no recording'}"
        target = f">= {TARGET_RTF:.0f}x" if fly and rec else ""
        rows.append((name, f"{rtf[fly, rec]:.0f}x real time", target))
    rows.append(("  recording cost (flying)", f"{rtf[True, False] / rtf[True, True]:.2f}x", ""))
    rows.append(("  autopilot cost (no rec.)", f"{rtf[False, False] / rtf[True, False]:.2f}x", ""))
    for fly, rec in ((False, False), (True, True)):
        pct = cpu_pct(fly=fly, record=rec, window_s=a.window_s, repeats=n)
        name = f"--speedup 1, {'flying, recording' if fly else 'idle, no recording'}"
        rows.append((name, f"{pct:.1f} % of one core", f"<= {TARGET_CPU_PCT:.0f} %" if fly else ""))
    rows.append(("start-up to first HEARTBEAT", f"{startup_s(n):.2f} s",
                 f"<= {TARGET_STARTUP_S:.0f} s"))  # fmt: skip
    print(f"SITL process, best of {n} (CPU: {a.window_s:g} s window after {SETTLE_S:g} s)")
    print(f"{'figure':<40} {'measured':>22}  target")
    for name, value, target in rows:
        print(f"{name:<40} {value:>22}  {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
