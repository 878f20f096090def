"""Command latency: SET_POSITION_TARGET_GLOBAL_INT received -> applied to the autopilot.

    python benchmarks/command_latency.py [--commands 60]

A SITL flies at --speedup 1 (GUIDED, recording on) and echoes its targets every step
(POSITION_TARGET_GLOBAL_INT and ATTITUDE at 100 Hz via SET_MESSAGE_INTERVAL). The echo of a
step carries the setpoint the autopilot used in that step, so the first echo with the new
depth marks the step where the command was applied. A loopback client sends depth targets at
random phases of the step and measures, per command:

* steps: from the last step whose telemetry had reached the client's socket when it sent
  (kernel time stamps, so the client's own reading delay does not count) to the step that
  applied it (1 = applied at the very next step boundary, the best possible);
* wall ms: from the send to the kernel time stamp of that echo (up to one 10 ms step of
  waiting for the boundary, plus the step's own compute).

Target: applied within one physics step.
"""

from __future__ import annotations

import argparse
import random
import sys
import threading
import time
from typing import Any

from _harness import Client, fly_script, percentile, spawn, stop, temp_dir
from pymavlink.dialects.v20 import ardupilotmega as mavlink

STEP_MS = 10
SETTLE_S = 2.0
TIMEOUT_S = 2.0


class Echoes:
    """Latest step seen and the depth echoes, filled from the client's thread."""

    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.seen: list[tuple[float, int]] = []  # (stamp, time_boot_ms) of every ATTITUDE
        self.echo: tuple[float, int, float] | None = None  # (stamp, time_boot_ms, depth)

    def __call__(self, m: Any, stamp: float) -> None:
        mid = m.get_msgId()
        with self.cond:
            if mid == 30:
                self.seen.append((stamp, m.time_boot_ms))
            if mid == 87:
                self.echo = (stamp, m.time_boot_ms, -m.alt)
                self.cond.notify_all()


def _measure(client: Client, echoes: Echoes, depth: float) -> tuple[int, float] | None:
    t_send = time.time()
    client.send(mavlink.MAVLink_set_position_target_global_int_message(
        0, 1, 1, 6, 0x0DFB, 0, 0, -depth, 0, 0, 0, 0, 0, 0, 0, 0))  # fmt: skip
    end = t_send + TIMEOUT_S
    with echoes.cond:
        while time.time() < end:
            e = echoes.echo
            if e is not None and abs(e[2] - depth) < 1e-3:
                k_seen = max(ms for stamp, ms in echoes.seen if stamp < t_send)
                return (e[1] - k_seen) // STEP_MS, 1000.0 * (e[0] - t_send)
            echoes.cond.wait(0.05)
    return None


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--commands", type=int, default=60)
    a = ap.parse_args()
    echoes = Echoes()
    client = Client(on_message=echoes)
    rng = random.Random(1)
    results: list[tuple[int, float]] = []
    with temp_dir() as d:
        proc = spawn("--out", client.url, "--speedup", "1", "--record", f"{d}/l.rrd",
                     "--script", fly_script(d))  # fmt: skip
        try:
            client.wait_vehicle()
            for mid in (30, 87):
                client.send(mavlink.MAVLink_command_long_message(
                    1, 1, 511, 0, mid, STEP_MS * 1000, 0, 0, 0, 0, 0))  # fmt: skip
            time.sleep(SETTLE_S)
            for i in range(a.commands):
                time.sleep(rng.uniform(0.02, 0.05))  # a random phase within the step
                r = _measure(client, echoes, 6.0 + 0.5 * (i % 4))
                if r is not None:
                    results.append(r)
        finally:
            stop(proc)
            client.close()
    steps = [r[0] for r in results]
    wall = [r[1] for r in results]
    print(f"SET_POSITION_TARGET_GLOBAL_INT -> applied, --speedup 1, {len(results)} of "
          f"{a.commands} commands echoed")  # fmt: skip
    print(f"{'':28} {'p50':>7} {'p99':>7} {'max':>7}")
    print(f"{'steps (1 = next boundary)':28} {percentile(steps, 0.5):>7.0f} "
          f"{percentile(steps, 0.99):>7.0f} {max(steps, default=-1):>7.0f}")  # fmt: skip
    print(f"{'wall ms, send -> echo':28} {percentile(wall, 0.5):>7.2f} "
          f"{percentile(wall, 0.99):>7.2f} {max(wall, default=float('nan')):>7.2f}")  # fmt: skip
    hist = {s: steps.count(s) for s in sorted(set(steps))}
    print(f"steps histogram: {hist}")
    ok = len(results) == a.commands and max(steps, default=99) <= 1
    print(f"target: applied within one physics step: {'meets' if ok else 'MISSES'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
