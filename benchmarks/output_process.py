"""What a process of its own for the SITL's output would leave its loop (issue 17 item 2).

    python benchmarks/output_process.py [--rounds 3] [--steps 20000]

60 % of the bare core loop needs the telemetry and the recording close to free for the
loop (``sitl_budget.py``). One design gives them a process of their own on another core, the
loop handing it each step's row and each telemetry instant's values. Before building it this
asks whether the two would get in each other's way on a machine's shared caches and memory:
the vehicle flying with no message encoded and no recording (the loop's own work: blocks,
socket polls, stream scheduling, the core), best of 5 x ``--steps``, alone and while another
process flies the recorded vehicle as ``remus-sitl`` runs it (more work than an output
process would do) on the other core, rounds alternating. The ratio to the bare core loop
(same process, same rounds) is the most such a design could reach before the cost of the
hand-over. Needs two cores; on one the figure beside the load means nothing.
"""

from __future__ import annotations

import argparse
import math
import os
import select
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable

import _harness  # noqa: F401 (puts this checkout first on sys.path)
import sitl_budget as budget
from _timing import machine_figure

from sitl.core import simulation


def _load() -> None:
    """The background: says "ready", then flies the recorded vehicle until its stdin ends."""
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    with tempfile.TemporaryDirectory() as d:
        v = budget._vehicle(d, rx.getsockname()[1])
        budget._run_vehicle(v, 2000, silent=False)  # rerun open, kernels loaded
        print("ready", flush=True)
        while not select.select([sys.stdin], [], [], 0.0)[0]:  # readable: the parent is done
            budget._run_vehicle(v, 5000, silent=False)
        v.close()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--steps", type=int, default=20_000)
    ap.add_argument("--load", action="store_true", help=argparse.SUPPRESS)  # the background
    a = ap.parse_args()
    if a.load:
        _load()
        return 0
    if (os.cpu_count() or 1) < 2:
        print("output_process.py: needs two cores (this machine has one)", file=sys.stderr)
        return 2
    rx = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rx.bind(("127.0.0.1", 0))
    bare = simulation()
    budget._fly(bare)
    v = budget._vehicle(None, rx.getsockname()[1])
    budget._run_vehicle(v, 2000, silent=True)

    def best_us(run: Callable[[], float]) -> float:
        return min(run() for _ in range(5))

    def bare_us() -> float:
        t0 = time.perf_counter()
        bare.step(a.steps)
        return (time.perf_counter() - t0) / a.steps * 1e6

    def loop_us() -> float:
        return budget._run_vehicle(v, a.steps, silent=True)[0]

    b = alone = beside = math.inf
    for i in range(a.rounds):
        b = min(b, best_us(bare_us))
        alone = min(alone, best_us(loop_us))
        load = subprocess.Popen([sys.executable, __file__, "--load"], stdin=subprocess.PIPE,
                                stdout=subprocess.PIPE, text=True)  # fmt: skip
        assert load.stdin is not None
        assert load.stdout is not None
        if load.stdout.readline().strip() != "ready":  # waits for its start-up, however slow
            print("output_process.py: the load process did not start", file=sys.stderr)
            return 1
        beside = min(beside, best_us(loop_us))
        load.stdin.close()  # the load stops at its next block and cleans up
        load.wait()
        print(f"round {i + 1}/{a.rounds}: bare {b:.2f}, alone {alone:.2f}, beside the load "
              f"{beside:.2f} us/step (best so far)", flush=True)  # fmt: skip
    print(f"bare core loop                                   {b:6.2f} us/step")
    print(f"the loop's own work, alone                       {alone:6.2f} us/step "
          f"({b / alone:.0%} of the core)")  # fmt: skip
    print(
        f"the same beside a recorded SITL on the other core {beside:5.2f} us/step "
        f"({b / beside:.0%} of the core, +{beside - alone:.2f} us: the caches shared)"
    )
    print("(the most an output process could reach, before the cost of handing it the rows "
          "and the instants' values)")  # fmt: skip
    print(f'machine: python -m timeit "sum(range(1000))": {machine_figure()}')
    return 0


if __name__ == "__main__":
    sys.exit(main())
