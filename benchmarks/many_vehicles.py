"""N vehicles (``-I 0..N-1``) on one machine at real time: real-time factor and CPU.

    python benchmarks/many_vehicles.py [--counts 1,4,8,12] [--window-s 20]

Each vehicle is its own ``remus-sitl --speedup 1`` process, flying (armed, GUIDED, 5 m depth,
autopilot every step) with recording on and default telemetry to its own loopback client.
After start-up, each vehicle's real-time factor is measured from its telemetry: simulated
time (ATTITUDE time_boot_ms) over the kernel arrival time stamps, over the whole window and
over its worst 1 s. CPU is utime + stime of all the processes over the window. Side by side
for several N in one run. Target: N >= 8 holding real-time factor >= 0.99.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

from _harness import Client, cpu_seconds, fly_script, spawn, stop, temp_dir

TARGET_N = 8
TARGET_RTF = 0.99
SETTLE_S = 4.0


class Clock:
    """(stamp, sim s) of every ATTITUDE of one vehicle, while ``on``."""

    def __init__(self) -> None:
        self.on = False
        self.samples: list[tuple[float, float]] = []

    def __call__(self, m: Any, stamp: float) -> None:
        if self.on and m.get_msgId() == 30:
            self.samples.append((stamp, m.time_boot_ms * 1e-3))

    def rtf(self) -> float:
        s = self.samples
        return (s[-1][1] - s[0][1]) / (s[-1][0] - s[0][0]) if len(s) > 1 else 0.0

    def worst_second(self) -> float:
        s, step = self.samples, 10  # ATTITUDE at 10 Hz: 10 samples ~ 1 s
        return min(((s[i + step][1] - s[i][1]) / (s[i + step][0] - s[i][0])
                    for i in range(len(s) - step)), default=0.0)  # fmt: skip


def run_fleet(n: int, window_s: float) -> tuple[float, float, float]:
    """(min whole-window RTF, min worst-second RTF, total % of one core) for n vehicles."""
    clocks = [Clock() for _ in range(n)]
    clients = [Client(on_message=c) for c in clocks]
    with temp_dir() as d:
        script = fly_script(d)
        procs = [spawn("-I", str(i), "--out", clients[i].url, "--speedup", "1",
                       "--record", f"{d}/v{i}.rrd", "--script", script)
                 for i in range(n)]  # fmt: skip
        try:
            time.sleep(SETTLE_S + 0.5 * n)  # start-ups overlap on 2 cores
            for c in clocks:
                c.on = True
            t0, c0 = time.monotonic(), sum(cpu_seconds(p.pid) for p in procs)
            time.sleep(window_s)
            t1, c1 = time.monotonic(), sum(cpu_seconds(p.pid) for p in procs)
            for c in clocks:
                c.on = False
        finally:
            for p in procs:
                stop(p)
            for cl in clients:
                cl.close()
    return (min(c.rtf() for c in clocks), min(c.worst_second() for c in clocks),
            100.0 * (c1 - c0) / (t1 - t0))  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--counts", default="1,4,8,12", help="comma-separated N to run")
    ap.add_argument("--window-s", type=float, default=20.0)
    a = ap.parse_args()
    counts = [int(x) for x in a.counts.split(",")]
    print(f"N vehicles at --speedup 1 (flying, recording, telemetry), {a.window_s:g} s window")
    print(f"{'N':>3} {'min RTF':>8} {'worst 1 s':>10} {'CPU total':>10} {'CPU/vehicle':>12}")
    ok_n = 0
    for n in counts:
        rtf, worst, cpu = run_fleet(n, a.window_s)
        print(f"{n:>3} {rtf:>8.4f} {worst:>10.4f} {cpu:>9.1f}% {cpu / n:>11.1f}%")
        if rtf >= TARGET_RTF:
            ok_n = max(ok_n, n)
    verdict = "meets" if ok_n >= TARGET_N else "MISSES"
    print(
        f"target: N >= {TARGET_N} at real-time factor >= {TARGET_RTF}: {verdict} "
        f"(largest N measured holding it: {ok_n})"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
