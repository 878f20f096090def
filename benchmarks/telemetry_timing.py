"""Telemetry timing at --speedup 1: arrival-interval error of ATTITUDE at 50 Hz (issue 10).

    python benchmarks/telemetry_timing.py [--seconds 20]

A loopback client asks for ATTITUDE at 50 Hz (SET_MESSAGE_INTERVAL 20000 us) from a SITL
flying at real time with recording on, then time-stamps every arrival. Streams are scheduled
in simulated steps (every 2nd step for 50 Hz), so the wall-clock error of an interval is the
pacing jitter of the loop. Side by side in the same run: LOCAL_POSITION_NED at 100 Hz (every
step) and GLOBAL_POSITION_INT at its default 3 Hz (every 33rd step, 330 ms). The
simulated-time spacing (time_boot_ms) is checked too: it must be exact. Target: p99 interval
error <= 2 ms for ATTITUDE at 50 Hz.
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from collections import defaultdict
from typing import Any

from _harness import Client, fly_script, percentile, spawn, stop, temp_dir
from pymavlink.dialects.v20 import ardupilotmega as mavlink

TARGET_P99_MS = 2.0
SETTLE_S = 2.0
#: msgid -> (name, interval ms, set by SET_MESSAGE_INTERVAL)
STREAMS = {30: ("ATTITUDE", 20, True), 32: ("LOCAL_POSITION_NED", 10, True),
           33: ("GLOBAL_POSITION_INT", 330, False)}  # fmt: skip


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=20.0, help="measurement window (wall s)")
    a = ap.parse_args()
    arrivals: dict[int, list[tuple[float, int]]] = defaultdict(list)
    recording = [False]

    def on_message(m: Any, t: float) -> None:
        mid = m.get_msgId()
        if recording[0] and mid in STREAMS:
            arrivals[mid].append((t, m.time_boot_ms))

    client = Client(on_message=on_message)
    with temp_dir() as d:
        proc = spawn("--out", client.url, "--speedup", "1", "--record", f"{d}/t.rrd",
                     "--script", fly_script(d))  # fmt: skip
        try:
            client.wait_vehicle()
            for mid, (_, ms, set_it) in STREAMS.items():
                if set_it:
                    client.send(mavlink.MAVLink_command_long_message(
                        1, 1, 511, 0, mid, ms * 1000, 0, 0, 0, 0, 0))  # fmt: skip
            time.sleep(SETTLE_S)
            recording[0] = True
            time.sleep(a.seconds)
            recording[0] = False
        finally:
            stop(proc)
            client.close()
    print(f"telemetry arrival intervals at --speedup 1 over {a.seconds:g} s (flying, recording)")
    print(f"{'stream':<25} {'n':>5} {'mean ms':>8} {'err p50':>8} {'err p99':>8} {'err max':>8}"
          f" {'sim dt exact':>13}")  # fmt: skip
    p99 = float("nan")
    for mid, (name, want_ms, _) in STREAMS.items():
        rows = arrivals[mid]
        pairs = list(itertools.pairwise(rows))
        dts = [1000.0 * (b[0] - a_[0]) for a_, b in pairs]
        sim_ok = all(b[1] - a_[1] == want_ms for a_, b in pairs)
        err = [abs(x - want_ms) for x in dts]
        mean = sum(dts) / len(dts) if dts else float("nan")
        if mid == 30:
            p99 = percentile(err, 0.99)
        label = f"{name} {1000 / want_ms:.3g} Hz"
        print(
            f"{label:<25} {len(rows):>5} {mean:>8.3f} {percentile(err, 0.5):>8.3f}"
            f" {percentile(err, 0.99):>8.3f} {max(err, default=float('nan')):>8.3f}"
            f" {'yes' if sim_ok else 'NO':>13}"
        )
    verdict = "meets" if p99 <= TARGET_P99_MS else "MISSES"
    print(f"target: ATTITUDE 50 Hz p99 interval error <= {TARGET_P99_MS:g} ms: {verdict}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
