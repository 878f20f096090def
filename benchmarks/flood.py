"""Real-time factor under a flood: 5,000 datagrams per second from a second client, 10 s.

python benchmarks/flood.py            # prints the figures (target: RTF >= 0.98, idle 2 cores)

At ``--speedup 1`` the SITL parses at most 64 datagrams per peer per step and drops the rest,
so the physics keeps its rate; this measures how much of real time it keeps on this machine
(the vehicle's simulated time over the kernel's wall time, from requested SYSTEM_TIMEs) and
what the well-behaved client saw. The functional checks are a test
(``tests/sitl/test_reliability_flood.py``).
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from tests.sitl.reliability import fast_clock  # noqa: E402
from tests.sitl.sitl_client import vehicle  # noqa: E402
from tests.sitl.test_reliability_flood import run_flood  # noqa: E402

RTF_TARGET = 0.98


def main() -> int:
    timeit = subprocess.run([sys.executable, "-m", "timeit", "sum(range(1000))"],
                            capture_output=True, text=True, check=True).stdout.strip()  # fmt: skip
    with vehicle(speedup="1") as v:
        v.heartbeat()
        fast_clock(v)
        time.sleep(1.0)
        r = run_flood(v)
    print(f"machine: python -m timeit 'sum(range(1000))': {timeit}")
    print(f"flood: {r['sent']:.0f} datagrams in 10 s; dropped unparsed {r['dropped']:.0f}")
    print(f"real-time factor during the flood: {r['rtf']:.4f} (target >= {RTF_TARGET})"
          f" {'meets' if r['rtf'] >= RTF_TARGET else 'MISSES'}")  # fmt: skip
    print(f"ATTITUDE received {r['attitude']} (100 Hz simulated), steps missing {r['bad_gaps']}")
    print(f"HEARTBEAT {r['beats']}, worst wall gap {r['worst_beat_gap_s']:.2f} s; RSS growth "
          f"{r['rss_growth_kib']} KiB")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
