"""Side-by-side timing for the step benchmarks (not a benchmark itself).

Times are this process's CPU time (``time.process_time``), not wall time: on a shared
machine another user's load then delays our rows without being counted in them, while cache
and memory-bandwidth contention still are. The benchmarks run one thread.
"""

from __future__ import annotations

import math
import subprocess
import sys
import time
from collections.abc import Callable

#: name -> (run n steps, n)
Rows = dict[str, tuple[Callable[[int], None], int]]


def interleaved(rows: Rows, rounds: int) -> dict[str, float]:
    """Best CPU microseconds per step of each row; the rows run one after the other in every
    round, so that a load change on a shared machine hits them alike."""
    best = dict.fromkeys(rows, math.inf)
    for _ in range(rounds):
        for name, (fn, n) in rows.items():
            t0 = time.process_time()
            fn(n)
            best[name] = min(best[name], (time.process_time() - t0) / n * 1e6)
    return best


def machine_figure() -> str:
    """``python -m timeit "sum(range(1000))"`` on this interpreter, as it prints it."""
    out = subprocess.run([sys.executable, "-m", "timeit", "sum(range(1000))"],
                         capture_output=True, text=True, check=True)  # fmt: skip
    return out.stdout.strip()
