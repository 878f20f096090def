"""Cold start: process start -> first HEARTBEAT -> COMMAND_ACK of the first command.

    python benchmarks/cold_start.py [--repeats 2] [--source DIR]

"cold" points NUMBA_CACHE_DIR at an empty directory, so every kernel compiles, as on the
first run after an install; "warm" runs again on the cache that run filled. The first
command (arm) is sent the moment the first HEARTBEAT arrives, as a client does (re-sent
every second until answered); its ACK time shows whether anything still compiles after the
vehicle spoke. The SITL starts ``--paused``, as ``remus-ground run --spawn`` starts it: at
``--speedup max`` a free-running SITL floods a plain pymavlink client, whose receive buffer
then drops messages (the ACK among them), which would measure the client instead.
``--source`` measures another checkout of the repository (e.g. one from before the SITL
compiled ahead of its first HEARTBEAT) with this interpreter. Best of N (the machine is
shared); print ``python -m timeit "sum(range(1000))"`` beside the figures.

Target (issue 13): the first command ACKed within the client's 3 s ACK timeout of the first
HEARTBEAT, cold or warm.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _harness import REPO
from pymavlink import mavutil

ACK_TIMEOUT_S = 3.0
FIRST_HEARTBEAT_BOUND_S = 600.0  # wall: a cold compile on a slow machine
RESEND_S = 1.0  # wall: the first command is re-sent this often until it is answered


def once(source: Path, cache: Path) -> tuple[float, float]:
    """(start -> first HEARTBEAT, first HEARTBEAT -> arm ACK) in wall seconds."""
    conn = mavutil.mavlink_connection("udpin:127.0.0.1:0", source_system=255,
                                      source_component=190)  # fmt: skip
    port = conn.port.getsockname()[1]
    # cold: an empty numba cache and no kernels compiled ahead of time
    env = dict(os.environ, PYTHONPATH=str(source), NUMBA_CACHE_DIR=str(cache),
               REMUS_KERNEL_DIR=str(cache / "no-kernels"))  # fmt: skip
    start = time.monotonic()
    proc = subprocess.Popen(
        [sys.executable, "-m", "sitl", "--no-record", "--speedup", "max", "--paused",
         "--out", f"udpout:127.0.0.1:{port}"],
        cwd=source, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        hb = conn.wait_heartbeat(timeout=FIRST_HEARTBEAT_BOUND_S)
        if hb is None:
            raise SystemExit(f"no HEARTBEAT within {FIRST_HEARTBEAT_BOUND_S:g} s")
        t_hb = time.monotonic()
        while time.monotonic() - t_hb < FIRST_HEARTBEAT_BOUND_S:
            conn.mav.command_long_send(hb.get_srcSystem(), 0, 400, 0, 1, 0, 0, 0, 0, 0, 0)
            if conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=RESEND_S) is not None:
                return t_hb - start, time.monotonic() - t_hb
        raise SystemExit("no COMMAND_ACK for the first command")
    finally:
        proc.terminate()
        proc.wait(timeout=30)
        conn.close()


def main() -> int:
    """Print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--source", type=Path, default=REPO, help="checkout to run (default: this)")
    args = ap.parse_args()
    cold, warm = [], []
    for _ in range(args.repeats):
        with tempfile.TemporaryDirectory(prefix="numba-cold-") as d:
            cold.append(once(args.source, Path(d)))
            warm.append(once(args.source, Path(d)))
    print(f"source: {args.source}")
    for name, runs in (("cold cache", cold), ("warm cache", warm)):
        hb = min(r[0] for r in runs)
        ack = min(r[1] for r in runs)
        worst_ack = max(r[1] for r in runs)
        late = f"OVER the {ACK_TIMEOUT_S:g} s ACK timeout"
        verdict = "ok" if worst_ack <= ACK_TIMEOUT_S else late
        print(f"{name}: start -> first HEARTBEAT {hb:6.2f} s (best of {len(runs)}), "
              f"HEARTBEAT -> first ACK {ack:5.2f} s (worst {worst_ack:.2f} s: {verdict}), "
              f"start -> first ACK {min(r[0] + r[1] for r in runs):6.2f} s")  # fmt: skip
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
