"""Benchmark the SITL process: real-time factor at max speed, start-up time, CPU at speedup 1.

    python benchmarks/sitl_process.py

A raw UDP socket drains the telemetry (default ArduSub rates) so the vehicle really sends it.
"""

from __future__ import annotations

import os
import re
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def _drain(sock: socket.socket, stop: threading.Event, counter: list[int]) -> None:
    sock.settimeout(0.2)
    while not stop.is_set():
        try:
            sock.recv(65535)
            counter[0] += 1
        except TimeoutError:
            pass


def run(*extra: str) -> tuple[subprocess.CompletedProcess[str], int, float]:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4 << 20)
    port = sock.getsockname()[1]
    stop, counter = threading.Event(), [0]
    th = threading.Thread(target=_drain, args=(sock, stop, counter), daemon=True)
    th.start()
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "sitl", "--out", f"udpout:127.0.0.1:{port}", *extra],
                       cwd=REPO, env=dict(os.environ, PYTHONPATH=str(REPO)), capture_output=True,
                       text=True, timeout=600)  # fmt: skip
    wall = time.monotonic() - t0
    stop.set()
    th.join()
    sock.close()
    return p, counter[0], wall


def rtf_of(p: subprocess.CompletedProcess[str]) -> float:
    m = re.search(r"real-time factor ([0-9.]+)\)", p.stderr)
    return float(m.group(1)) if m else float("nan")


def startup() -> float:
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", 0))
    sock.settimeout(10)
    port = sock.getsockname()[1]
    t0 = time.monotonic()
    proc = subprocess.Popen([sys.executable, "-m", "sitl", "--no-record", "--out",
                             f"udpout:127.0.0.1:{port}"], cwd=REPO,
                            env=dict(os.environ, PYTHONPATH=str(REPO)),
                            stderr=subprocess.DEVNULL)  # fmt: skip
    sock.recv(65535)
    took = time.monotonic() - t0
    proc.terminate()
    proc.wait()
    sock.close()
    return took


def cpu_at_speedup_1(seconds: float = 10.0) -> float:
    t0 = os.times()
    _p, _, wall = run("--no-record", "--duration", str(seconds))
    t1 = os.times()
    cpu = (t1.children_user - t0.children_user) + (t1.children_system - t0.children_system)
    return 100.0 * cpu / wall


def main() -> int:
    duration = "300"
    rows = []
    p, n, _wall = run("--speedup", "max", "--duration", duration, "--no-record")
    rows.append(("max speed, telemetry, no recording", f"{rtf_of(p):.0f}x", f"{n} datagrams"))
    with tempfile.TemporaryDirectory() as d:
        p, n, _wall = run("--speedup", "max", "--duration", duration, "--record", f"{d}/b.rrd")
        rows.append(("max speed, telemetry + recording", f"{rtf_of(p):.0f}x", f"{n} datagrams"))
    rows.append(("start-up to first HEARTBEAT", f"{min(startup() for _ in range(3)):.2f} s", ""))
    rows.append(
        (
            "CPU at --speedup 1 (10 s)",
            f"{cpu_at_speedup_1():.1f} % of a core",
            "incl. ~1 s start-up",
        )
    )
    for name, value, note in rows:
        print(f"{name:<40} {value:>18}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
