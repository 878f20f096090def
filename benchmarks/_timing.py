"""Side-by-side timing for the step benchmarks (not a benchmark itself).

Times are this process's CPU time (``time.process_time``), not wall time: on a shared
machine another user's load then delays our rows without being counted in them, while cache
and memory-bandwidth contention still are. Rows on several threads are timed in wall time
(their CPU time is the sum over the threads).
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Callable

#: name -> (run n steps, n)
Rows = dict[str, tuple[Callable[[int], None], int]]


def interleaved(
    rows: Rows, rounds: int, clock: Callable[[], float] = time.process_time
) -> dict[str, float]:
    """Best microseconds per step of each row; the rows run one after the other in every
    round, so that a load change on a shared machine hits them alike. ``clock``: CPU time of
    the process (default), or ``time.perf_counter`` for rows that use several threads."""
    best = dict.fromkeys(rows, math.inf)
    for _ in range(rounds):
        for name, (fn, n) in rows.items():
            t0 = clock()
            fn(n)
            best[name] = min(best[name], (clock() - t0) / n * 1e6)
    return best


def machine_figure() -> str:
    """``python -m timeit "sum(range(1000))"`` on this interpreter, as it prints it."""
    out = subprocess.run([sys.executable, "-m", "timeit", "sum(range(1000))"],
                         capture_output=True, text=True, check=True)  # fmt: skip
    return out.stdout.strip()
